"""The tuning objective: how well one parameter set does on one target set.

:func:`evaluate` solves every target once from the mid-range start and returns a
:class:`Score` (successes, iteration statistics and :func:`objective_value`, success
first and speed second), abandoning a hopeless candidate early and stopping at a
wall-clock deadline.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from hydrolek_ik.model import FloatArray
from hydrolek_ik.results import Status
from hydrolek_ik.solvers.base import SolveOptions, Solver
from hydrolek_ik.targets import Target, TargetSet

#: Targets per chunk of the early-abandoning objective.
CHUNK = 50


@dataclass
class Score:
    """Success and speed of one parameter set on one target set.

    Attributes:
        count: Targets evaluated.
        successes: Targets reached within tolerance (re-checked by FK).
        median_iterations: Median iterations of the successes (NaN if none).
        p95_iterations: 95th percentile of the successes' iterations (NaN if none).
        mean_iterations: Mean iterations of the successes (NaN if none).
        mean_time_ms: Mean wall time per solve [ms].
        score: The objective (lower is better), see :func:`objective_value`.
        complete: False when the evaluation was abandoned early (counts extrapolated)
            or cut short by a deadline.
        cut_short: True when a deadline stopped the evaluation: ``count`` and
            ``successes`` are then those of the targets actually scored (``score`` is
            extrapolated to the whole set; infinite when none was scored).
        elapsed_s: Wall time of the evaluation [s].
    """

    count: int
    successes: int
    median_iterations: float
    p95_iterations: float
    mean_iterations: float
    mean_time_ms: float
    score: float
    complete: bool = True
    cut_short: bool = False
    elapsed_s: float = 0.0

    @property
    def failures(self) -> int:
        """Targets not reached."""
        return self.count - self.successes

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary."""

        def num(v: float) -> float | None:
            return None if not math.isfinite(v) else round(float(v), 4)

        return {
            "count": self.count,
            "successes": self.successes,
            "failures": self.failures,
            "median_iterations": num(self.median_iterations),
            "p95_iterations": num(self.p95_iterations),
            "mean_iterations": num(self.mean_iterations),
            "mean_time_ms": num(self.mean_time_ms),
            "cut_short": self.cut_short,
        }


def objective_value(failures: float, mean_iterations: float, cap: int) -> float:
    """``failures * cap + mean iterations of the successes`` (``cap`` when none succeed)."""
    mean = mean_iterations if math.isfinite(mean_iterations) else float(cap)
    return float(failures) * cap + mean


def evaluate(
    solver: Solver,
    targets: TargetSet,
    tol: float = 1e-3,
    cap: int | None = None,
    timeout: float = 1.0,
    abandon_above: float = math.inf,
    deadline: float | None = None,
) -> Score:
    """Run ``solver`` once per target from the mid-range start and score it.

    Args:
        solver: The solver (its parameters are what is scored).
        targets: Targets to solve.
        tol: Position tolerance [m].
        cap: Iteration limit per target (None = the solver's default); also the weight
            of one failure in the score.
        timeout: Wall-clock limit per solve [s].
        abandon_above: Stop after any chunk of :data:`CHUNK` targets once the failures so
            far alone give a score above this (the result is then marked incomplete and
            its counts extrapolated to the whole set).
        deadline: ``time.perf_counter()`` value by which to stop, or None. No solve
            starts after it and each solve's ``timeout`` is cut to the time left; a solve
            that times out because of that cut is not counted. When the deadline stops
            the evaluation, the score is marked ``cut_short`` (see :class:`Score`).
    """
    opts = SolveOptions(
        position_tolerance=tol, max_iterations=cap, attempts=1, timeout=timeout, seed=0
    )
    weight = cap if cap is not None else solver.default_max_iterations
    solved = _solve_chunks(solver, targets, opts, weight, abandon_above, deadline)
    return _score(solved, len(targets), weight)


@dataclass
class _Solved:
    """What :func:`_solve_chunks` solved: one entry per target scored, in order."""

    success: np.ndarray
    iterations: np.ndarray
    elapsed_s: float
    complete: bool
    cut_short: bool


def _solve_chunks(
    solver: Solver,
    targets: TargetSet,
    opts: SolveOptions,
    weight: int,
    abandon_above: float,
    deadline: float | None,
) -> _Solved:
    """Solve ``targets`` in chunks of :data:`CHUNK` until done, abandoned or cut short.

    Abandoned: after a chunk (not the last), ``failures so far * weight`` is above
    ``abandon_above``. Cut short: the ``deadline`` stopped a chunk.
    """
    total = len(targets)
    success_parts: list[np.ndarray] = []
    iteration_parts: list[np.ndarray] = []
    elapsed = 0.0
    failures = 0
    complete = True
    cut_short = False
    for start in range(0, total, CHUNK):
        stop = min(start + CHUNK, total)
        t0 = time.perf_counter()
        ok_part, it_part, cut_short = _solve_chunk(
            solver, targets.positions[start:stop], opts, deadline
        )
        elapsed += time.perf_counter() - t0
        success_parts.append(ok_part)
        iteration_parts.append(it_part)
        if cut_short:
            complete = False
            break
        failures += ok_part.size - int(ok_part.sum())
        if stop < total and failures * weight > abandon_above:
            complete = False
            break
    return _Solved(
        success=np.concatenate(success_parts) if success_parts else np.zeros(0, dtype=bool),
        iterations=np.concatenate(iteration_parts) if iteration_parts else np.zeros(0),
        elapsed_s=elapsed,
        complete=complete,
        cut_short=cut_short,
    )


def _solve_chunk(
    solver: Solver, positions: FloatArray, opts: SolveOptions, deadline: float | None
) -> tuple[np.ndarray, np.ndarray, bool]:
    """Successes and iterations of one chunk, and whether the deadline cut it short.

    Without a deadline the chunk is one batch solve; with one, :func:`_solve_until`.
    """
    if deadline is not None:
        return _solve_until(solver, positions, opts, deadline)
    batch = solver.solve_batch(TargetSet(positions), options=opts)
    return np.asarray(batch.success, dtype=bool), np.asarray(batch.iterations, dtype=float), False


def _score(solved: _Solved, total: int, weight: int) -> Score:
    """The :class:`Score` of ``solved`` out of ``total`` targets (failure weight ``weight``).

    An abandoned evaluation extrapolates its failures to ``total``; one cut short keeps
    the counts of the targets scored and extrapolates only the objective.
    """
    success = solved.success
    done = success.size
    median, p95, mean = _iteration_stats(solved.iterations[success])
    successes = int(success.sum())
    failures = float(done - successes)
    if solved.cut_short:
        value = objective_value(failures * total / done, mean, weight) if done else math.inf
        count = done
    else:
        if not solved.complete:
            failures = failures * total / done
            successes = round(total - failures)
        value = objective_value(failures, mean, weight)
        count = total
    return Score(
        count=count,
        successes=successes,
        median_iterations=median,
        p95_iterations=p95,
        mean_iterations=mean,
        mean_time_ms=1000.0 * solved.elapsed_s / max(done, 1),
        score=value,
        complete=solved.complete,
        cut_short=solved.cut_short,
        elapsed_s=solved.elapsed_s,
    )


def _iteration_stats(iterations: np.ndarray) -> tuple[float, float, float]:
    """Median, 95th percentile and mean of ``iterations`` (NaN each when empty)."""
    if not iterations.size:
        return math.nan, math.nan, math.nan
    return (
        float(np.median(iterations)),
        float(np.percentile(iterations, 95)),
        float(iterations.mean()),
    )


def _solve_until(
    solver: Solver, positions: FloatArray, opts: SolveOptions, deadline: float
) -> tuple[np.ndarray, np.ndarray, bool]:
    """Solve ``positions`` one by one until ``deadline``.

    Returns:
        Successes and iterations of the targets scored, and whether the deadline cut
        the run short (a solve whose timeout the deadline shortened and that timed out
        is dropped, not counted as a failure).
    """
    ok: list[bool] = []
    its: list[float] = []
    for position in positions:
        left = deadline - time.perf_counter()
        if left <= 0.0:
            return np.array(ok, dtype=bool), np.array(its, dtype=float), True
        shortened = left < opts.timeout
        o = dataclasses.replace(opts, timeout=left) if shortened else opts
        result = solver.solve(Target(position), options=o)
        if shortened and result.status is Status.TIMEOUT:
            return np.array(ok, dtype=bool), np.array(its, dtype=float), True
        ok.append(bool(result.success))
        its.append(float(result.iterations))
    return np.array(ok, dtype=bool), np.array(its, dtype=float), False
