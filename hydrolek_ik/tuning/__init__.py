"""Numerical tuning of the feedback-control solvers (``ik-pid``, ``state-space``).

Derivative-free optimisers (nevergrad) search a solver's parameters on sampled training
targets (success first, iterations second) and the winner is scored on a disjoint
held-out set; :func:`tune` runs the whole search under one wall-clock deadline. The
objective, the search spaces and the measurements behind them are described in
``docs/tuning.md``.
"""

from __future__ import annotations

import dataclasses
import math
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hydrolek_ik.exceptions import InvalidOption, UsageError
from hydrolek_ik.model import Chain, FloatArray
from hydrolek_ik.parameters import ParameterFile, chain_signature
from hydrolek_ik.results import Status
from hydrolek_ik.solvers.base import SolveOptions, Solver
from hydrolek_ik.solvers.registry import get_solver_class
from hydrolek_ik.solvers.state_space import model_gain_params
from hydrolek_ik.targets import Target, TargetSet, sample_targets

#: Solvers this module knows how to tune.
TUNABLE_SOLVERS = ("ik-pid", "state-space")

#: Strategies per solver (the first is the default).
STRATEGIES: dict[str, tuple[str, ...]] = {
    "ik-pid": ("plain",),
    "state-space": ("scheduled", "scheduled-limits", "jacobian", "plain"),
}

#: Parameterisations of the ``plain`` state-space strategy.
PARAMETERISATIONS = ("diag", "scalar", "full")

#: Optimiser names accepted by :func:`tune` -> nevergrad registry names.
OPTIMIZERS: dict[str, str] = {
    "pso": "PSO",
    "cma": "CMA",
    "de": "TwoPointsDE",
    "ngopt": "NGOpt",
    "oneplusone": "OnePlusOne",
}

#: Held-out seed = training seed + this offset (a large prime).
HOLDOUT_SEED_OFFSET = 1000003

#: Targets per chunk of the early-abandoning objective.
CHUNK = 50


# ----------------------------------------------------------------------------- scores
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
    total = len(targets)
    success_parts: list[np.ndarray] = []
    iteration_parts: list[np.ndarray] = []
    elapsed = 0.0
    done = 0
    complete = True
    cut_short = False
    for start in range(0, total, CHUNK):
        stop = min(start + CHUNK, total)
        t0 = time.perf_counter()
        if deadline is None:
            batch = solver.solve_batch(TargetSet(targets.positions[start:stop]), options=opts)
            ok_part = np.asarray(batch.success, dtype=bool)
            it_part = np.asarray(batch.iterations, dtype=float)
        else:
            ok_part, it_part, cut_short = _solve_until(
                solver, targets.positions[start:stop], opts, deadline
            )
        elapsed += time.perf_counter() - t0
        success_parts.append(ok_part)
        iteration_parts.append(it_part)
        done = start + ok_part.size
        if cut_short:
            complete = False
            break
        failures_so_far = int(done - sum(int(s.sum()) for s in success_parts))
        if stop < total and failures_so_far * weight > abandon_above:
            complete = False
            break
    success = np.concatenate(success_parts) if success_parts else np.zeros(0, dtype=bool)
    iterations = np.concatenate(iteration_parts) if iteration_parts else np.zeros(0)
    ok_iters = iterations[success]
    if ok_iters.size:
        median = float(np.median(ok_iters))
        p95 = float(np.percentile(ok_iters, 95))
        mean = float(ok_iters.mean())
    else:
        median = p95 = mean = math.nan
    failures = float(done - int(success.sum()))
    if cut_short:
        value = objective_value(failures * total / done, mean, weight) if done else math.inf
        count, successes = done, int(success.sum())
    else:
        if not complete:
            failures = failures * total / done
        value = objective_value(failures, mean, weight)
        count = total
        successes = int(success.sum()) if complete else round(total - failures)
    return Score(
        count=count,
        successes=successes,
        median_iterations=median,
        p95_iterations=p95,
        mean_iterations=mean,
        mean_time_ms=1000.0 * elapsed / max(done, 1),
        score=value,
        complete=complete,
        cut_short=cut_short,
        elapsed_s=elapsed,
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


# ----------------------------------------------------------------------------- targets
def split_targets(
    chain: Chain, train: int, holdout: int, seed: int, boundary: int = 0
) -> tuple[TargetSet, TargetSet]:
    """Training targets (stream ``(seed, TRAIN_STREAM)``), held-out (``seed + HOLDOUT_SEED_OFFSET``).

    With ``boundary > 0``, that many :func:`sample_boundary_targets` (seeded from
    ``seed``, an independent stream) are appended to the ``train`` uniform ones; the
    held-out set is never changed by it.

    Raises:
        InvalidOption: Non-positive counts, negative ``boundary`` or negative seed.
        RuntimeError: The two sets share a target (never expected; checked anyway).
    """
    for name, value in (("train", train), ("holdout", holdout)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
            raise InvalidOption(f"{name} must be a positive integer; got {value!r}")
    if isinstance(boundary, bool) or not isinstance(boundary, (int, np.integer)) or boundary < 0:
        raise InvalidOption(f"boundary must be an integer >= 0; got {boundary!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InvalidOption(f"seed must be an integer >= 0; got {seed!r}")
    training = sample_targets(chain, int(train), int(seed), stream=TRAIN_STREAM)
    if boundary:
        extra = sample_boundary_targets(chain, int(boundary), int(seed))
        sampled = [t.configurations for t in (training, extra)]
        training = TargetSet(
            np.vstack([training.positions, extra.positions]),
            configurations=np.vstack([q for q in sampled if q is not None]),
            seed=int(seed),
        )
    held_out = sample_targets(chain, int(holdout), int(seed) + HOLDOUT_SEED_OFFSET)
    assert_disjoint(training, held_out)
    return training, held_out


#: Width of the band next to a limit that :func:`sample_boundary_targets` samples in,
#: as a fraction of the joint's range.
BOUNDARY_BAND = 0.05

#: Second word of the seed of :func:`sample_boundary_targets` (an independent stream).
BOUNDARY_STREAM = 1
#: Second word of the seed of the uniform training targets: ``default_rng((seed, 2))`` is
#: independent of ``default_rng(seed)``, so training never contains the standard
#: ``sample_targets(chain, n, seed=0)`` workload that sweeps and reports are measured on.
TRAIN_STREAM = 2


def sample_boundary_targets(chain: Chain, count: int, seed: int) -> TargetSet:
    """Targets near the workspace boundary: one joint next to one of its limits.

    Uniform joint samples, then one joint per sample (drawn among the joints that move
    the tip, :func:`schedule_layout`) is moved into the outer :data:`BOUNDARY_BAND` of
    its range at its lower or upper end (equally likely). These are the configurations
    a constant or scheduled gain fails on (its failures end with joints pinned at
    limits), far rarer among uniform samples; the rng is
    ``numpy.random.default_rng((seed, BOUNDARY_STREAM))``.
    """
    rng = np.random.default_rng((int(seed), BOUNDARY_STREAM))
    joints, _ = schedule_layout(chain)
    qs = chain.random_configurations(int(count), rng)
    pick = np.asarray(joints)[rng.integers(0, len(joints), int(count))]
    at_upper = rng.random(int(count)) < 0.5
    depth = BOUNDARY_BAND * rng.random(int(count))
    lower, span = chain.lower[pick], (chain.upper - chain.lower)[pick]
    rows = np.arange(int(count))
    qs[rows, pick] = np.where(at_upper, lower + (1.0 - depth) * span, lower + depth * span)
    poses = chain.fk_batch(qs)
    return TargetSet(poses[:, :3, 3].copy(), None, qs, int(seed))


def assert_disjoint(a: TargetSet, b: TargetSet, atol: float = 1e-9) -> None:
    """Raise ``RuntimeError`` when a target of ``a`` is also in ``b`` (within ``atol`` m)."""
    pa, pb = a.positions, b.positions
    for start in range(0, len(pa), 256):
        d = np.abs(pa[start : start + 256, None, :] - pb[None, :, :]).max(axis=2)
        if np.any(d <= atol):
            raise RuntimeError("training and held-out targets overlap")


# ----------------------------------------------------------------------------- spaces
@dataclass
class SearchSpace:
    """A box ``u in [-1, 1]^d`` and its map to solver parameters.

    Attributes:
        solver: Solver name.
        strategy: Strategy name.
        base_preset: Preset the candidates are built on (overrides on top of it).
        names: One label per coordinate.
        decode: ``u -> parameter overrides``.
        description: One line for reports.
        parameterisation: ``plain`` state-space parameterisation, else None.
        stage_dimension: Coordinates searched in a first stage (None = one stage).
    """

    solver: str
    strategy: str
    base_preset: str
    names: list[str]
    decode: Callable[[FloatArray], dict[str, Any]]
    description: str
    parameterisation: str | None = None
    #: When set, each optimiser first searches only the first ``stage_dimension``
    #: coordinates (the others held at 0, the start point's values) with
    #: :data:`FIRST_STAGE_SHARE` of its budget, then all of them from that stage's best.
    stage_dimension: int | None = None

    @property
    def dimension(self) -> int:
        """Number of searched numbers."""
        return len(self.names)


def _ikpid_space(solver_cls: type[Solver], chain: Chain) -> SearchSpace:
    probe = solver_cls(chain, "paper")
    start = probe.parameters_dict()
    floor = {"kp": 1e-6, "ki": 1e-10, "kd": 1e-6}
    logs = np.array([math.log10(max(float(start[k]), floor[k])) for k in ("kp", "ki", "kd")])
    span = 1.5

    def decode(u: FloatArray) -> dict[str, Any]:
        v = logs + span * np.clip(u, -1.0, 1.0)
        return {"kp": 10.0 ** v[0], "ki": 10.0 ** v[1], "kd": 10.0 ** v[2]}

    return SearchSpace(
        "ik-pid",
        "plain",
        "paper",
        ["log10 kp", "log10 ki", "log10 kd"],
        decode,
        "log10 Kp, Ki, Kd within +-1.5 decades of the paper's gains (mm/deg)",
    )


def _plain_state_space(solver_cls: type[Solver], chain: Chain, param: str) -> SearchSpace:
    # Start from the method's own default preset, never from a shipped `tuned` file, so
    # that re-tuning is reproducible.
    base = solver_cls(chain).default_preset()
    probe = solver_cls(chain, base)
    a0 = np.asarray(probe.params.A, dtype=float)
    b0 = np.asarray(probe.params.B, dtype=float)
    c0 = np.asarray(probe.params.C, dtype=float)
    n = chain.n
    b_span = 1.5 * max(float(np.abs(b0).max()), 1e-9)
    c_span = 1.5 * max(float(np.abs(np.diag(c0)).max()), 1e-9)
    names: list[str] = []
    if param == "full":
        names += [f"A[{i},{j}]" for i in range(n) for j in range(n)]
    elif param == "diag":
        names += [f"A[{i},{i}]" for i in range(n)]
    else:
        names += ["a"]
    names += [f"B[{i},{j}]" for i in range(b0.shape[0]) for j in range(b0.shape[1])]
    if param == "full":
        names += [f"C[{i},{j}]" for i in range(n) for j in range(n)]
    elif param == "diag":
        names += [f"C[{i},{i}]" for i in range(n)]
    else:
        names += ["c"]
    nb = b0.size

    def decode(u: FloatArray) -> dict[str, Any]:
        u = np.clip(u, -1.0, 1.0)
        k = 0
        if param == "full":
            off = np.where(np.eye(n, dtype=bool), 0.9, 0.3)
            a = a0 + off * u[: n * n].reshape(n, n)
            k = n * n
        elif param == "diag":
            a = np.diag(np.clip(np.diag(a0) + 0.9 * u[:n], -0.99, 0.99))
            k = n
        else:
            a = float(np.clip(np.mean(np.diag(a0)) + 0.9 * u[0], -0.99, 0.99)) * np.eye(n)
            k = 1
        b = b0 + b_span * u[k : k + nb].reshape(b0.shape)
        k += nb
        if param == "full":
            off = np.where(np.eye(n, dtype=bool), 1.0, 0.3)
            c = c0 + c_span * off * u[k : k + n * n].reshape(n, n)
        elif param == "diag":
            c = np.diag(np.diag(c0) + c_span * u[k : k + n])
        else:
            c = (float(np.mean(np.diag(c0))) + c_span * float(u[k])) * np.eye(n)
        return {"A": a.tolist(), "B": b.tolist(), "C": c.tolist()}

    return SearchSpace(
        "state-space",
        "plain",
        base,
        names,
        decode,
        f"elements of A, B, C ({param}: {len(names)} numbers) around the {base!r} preset",
        parameterisation=param,
    )


def weighted_pinv_matrix(
    chain: Chain,
    q_ref: FloatArray,
    weights: FloatArray,
    damping: float,
) -> FloatArray:
    """``W J^T (J W J^T + damping s^2 I)^-1`` for the position Jacobian ``J`` at ``q_ref``.

    ``s`` is the largest singular value of ``J W^1/2`` (so ``damping`` is relative).
    Shape ``(n, 3)``, SI units (rad or m per m).
    """
    jac = chain.jacobian(np.asarray(q_ref, dtype=float))[:3].copy()
    w = np.asarray(weights, dtype=float)
    jw = jac * w[None, :]
    s = float(np.linalg.norm(jac * np.sqrt(w)[None, :], 2))
    m = jw @ jac.T + damping * max(s * s, 1e-12) * np.eye(3)
    return np.asarray(jw.T @ np.linalg.inv(m), dtype=float)


def _jacobian_state_space(chain: Chain) -> SearchSpace:
    n = chain.n
    lower, upper = chain.lower, chain.upper
    names = (
        ["log10 gain", "a"]
        + [f"log10 w[{i}]" for i in range(n)]
        + ["log10 damping"]
        + [f"q_ref[{i}] (fraction of range)" for i in range(n)]
    )

    def decode(u: FloatArray) -> dict[str, Any]:
        u = np.clip(u, -1.0, 1.0)
        gain = 10.0 ** (math.log10(0.5) + 0.6 * float(u[0]))
        a = 0.9 * float(u[1])
        weights = 10.0 ** (1.5 * u[2 : 2 + n])
        damping = 10.0 ** (-3.0 + 2.0 * float(u[2 + n]))
        frac = 0.5 + 0.5 * u[3 + n : 3 + 2 * n]
        q_ref = lower + frac * (upper - lower)
        b = gain * (1.0 - a) * weighted_pinv_matrix(chain, q_ref, weights, damping)
        return model_gain_params(b, leak=a)

    return SearchSpace(
        "state-space",
        "jacobian",
        "jacobian",
        names,
        decode,
        f"B = g(1-a) W J(q_ref)^T (J W J^T + lambda)^-1, A = aI, C = I; searched: gain, a, "
        f"joint weights, damping, q_ref ({len(names)} numbers)",
    )


#: Upper bound on the number of cells of a gain schedule.
MAX_CELLS = 1024


def schedule_layout(chain: Chain, max_cells: int = MAX_CELLS) -> tuple[list[int], int]:
    """Joints to schedule on and bins per joint.

    The scheduled joints are those whose position-Jacobian column is not negligible
    (some joint, e.g. a final roll about the tool axis, may not move the tip at all);
    the bins per joint are the largest ``b <= 4`` with ``b^k <= max_cells``.
    """
    qs = chain.random_configurations(64, np.random.default_rng(0))
    cols = np.linalg.norm(chain.jacobian_batch(qs)[:, :3, :], axis=1).max(axis=0)
    joints = [int(j) for j in np.flatnonzero(cols > 1e-6 * max(float(cols.max()), 1e-12))]
    bins = 4
    while bins > 2 and bins ** len(joints) > max_cells:
        bins -= 1
    while len(joints) > 1 and bins ** len(joints) > max_cells:
        joints = joints[:-1]  # drop the joint nearest the tip
    return joints, bins


def weighted_pinv_batch(
    chain: Chain, qs: FloatArray, weights: FloatArray, damping: float
) -> FloatArray:
    """:func:`weighted_pinv_matrix` at many configurations ``(K, n)`` -> ``(K, n, 3)``.

    ``weights`` is one weight vector ``(n,)`` for every configuration, or one per
    configuration ``(K, n)``.
    """
    jac = chain.jacobian_batch(qs)[:, :3, :]
    w = np.asarray(weights, dtype=float)
    w = np.broadcast_to(w[None, :] if w.ndim == 1 else w, (jac.shape[0], jac.shape[2]))
    jw = jac * w[:, None, :]
    s = np.linalg.norm(jac * np.sqrt(w)[:, None, :], ord=2, axis=(1, 2))
    m = jw @ np.swapaxes(jac, 1, 2) + (damping * np.maximum(s * s, 1e-12))[:, None, None] * np.eye(
        3
    )
    return np.asarray(np.swapaxes(jw, 1, 2) @ np.linalg.inv(m), dtype=float)


#: Largest shift of a schedule edge in the ``scheduled-limits`` strategy, as a fraction
#: of the uniform bin width (0.8: neighbouring bins may shrink to 0.2 of the width).
EDGE_SHIFT = 0.8

#: Decades by which the ``scheduled-limits`` strategy may scale a joint's weight in its
#: lowest and in its highest bin.
LIMIT_WEIGHT_DECADES = 1.0

#: ``stall_iterations`` of the ``scheduled-limits`` tables (the solver's default is 25).
LIMIT_STALL_ITERATIONS = 200


def _bin_fractions(bins: int, shifts: FloatArray | None) -> FloatArray:
    """Inner edges of ``bins`` bins as fractions of the range, optionally shifted.

    ``shifts`` in ``[-1, 1]`` moves edge ``k`` (uniformly at ``k / bins``) by up to
    :data:`EDGE_SHIFT` bin widths; the edges are then sorted and kept strictly increasing.
    """
    frac = np.arange(1, bins) / bins
    if shifts is None:
        return frac
    frac = np.sort(frac + EDGE_SHIFT / bins * np.clip(shifts, -1.0, 1.0))
    for i in range(1, frac.size):
        frac[i] = max(frac[i], frac[i - 1] + 1e-3)
    return frac


def _scheduled_state_space(chain: Chain, limits: bool = False) -> SearchSpace:
    n = chain.n
    lower, upper = chain.lower, chain.upper
    span = upper - lower
    joints, bins = schedule_layout(chain)
    k = len(joints)
    free = [j for j in range(n) if j not in joints]
    names = (
        ["log10 gain", "a"]
        + [f"log10 w[{i}]" for i in range(n)]
        + ["log10 damping"]
        + [f"q_ref[{j}] (fraction of range)" for j in free]
    )
    head = len(names)
    if limits:
        names += [f"edge[{j},{e}] shift" for j in joints for e in range(1, bins)]
        names += [f"log10 w_{side}[{j}]" for j in joints for side in ("low", "high")]
    bin_index = np.array(np.meshgrid(*[np.arange(bins)] * k, indexing="ij")).reshape(k, -1).T
    # (cells, k), C order: the last scheduled joint varies fastest

    def decode(u: FloatArray) -> dict[str, Any]:
        u = np.clip(u, -1.0, 1.0)
        gain = 10.0 ** (math.log10(0.5) + 0.6 * float(u[0]))
        a = 0.9 * float(u[1])
        weights = 10.0 ** (1.5 * u[2 : 2 + n])
        damping = 10.0 ** (-3.0 + 2.0 * float(u[2 + n]))
        q_ref = chain.mid_configuration.copy()
        for i, j in enumerate(free):
            q_ref[j] = lower[j] + (0.5 + 0.5 * float(u[3 + n + i])) * span[j]
        m = bins - 1
        fracs = [
            _bin_fractions(bins, u[head + i * m : head + (i + 1) * m] if limits else None)
            for i in range(k)
        ]
        edges = [lower[j] + f * span[j] for j, f in zip(joints, fracs, strict=True)]
        mids = []
        for j, f in zip(joints, fracs, strict=True):
            b = np.concatenate([[0.0], f, [1.0]])
            mids.append(lower[j] + 0.5 * (b[1:] + b[:-1]) * span[j])
        qs = np.tile(q_ref, (bin_index.shape[0], 1))
        for i, j in enumerate(joints):
            qs[:, j] = mids[i][bin_index[:, i]]
        if limits:
            # Weighted least norm by cell: each joint's weight scaled in its own lowest
            # and highest bin (the cells where it sits next to a limit).
            lw = u[head + k * m : head + k * m + 2 * k].reshape(k, 2)
            cell_w = np.tile(weights, (bin_index.shape[0], 1))
            for i, j in enumerate(joints):
                scale = np.ones(bins)
                scale[0] *= 10.0 ** (LIMIT_WEIGHT_DECADES * lw[i, 0])
                scale[-1] *= 10.0 ** (LIMIT_WEIGHT_DECADES * lw[i, 1])
                cell_w[:, j] *= scale[bin_index[:, i]]
            table = weighted_pinv_batch(chain, qs, cell_w, damping)
        else:
            table = weighted_pinv_batch(chain, qs, weights, damping)
        table = np.round(gain * (1.0 - a) * table, 6)  # keeps the parameter file compact
        mid = chain.mid_configuration
        mid_cell = 0
        for i, j in enumerate(joints):
            mid_cell = mid_cell * bins + int(np.searchsorted(edges[i], mid[j], side="right"))
        out = model_gain_params(table[mid_cell], leak=a)
        out["schedule"] = {"joints": joints, "edges": [e.tolist() for e in edges], "B": table}
        if limits:
            out["stall_iterations"] = LIMIT_STALL_ITERATIONS
        return out

    cells = bin_index.shape[0]
    if limits:
        description = (
            f"B table over joints {joints} ({bins} bins each, {cells} cells, edges searched) "
            f"from g(1-a) W_cell J^T (J W_cell J^T + lambda)^-1 at the cell centres, W_cell = "
            f"W scaled per joint in its lowest/highest bin, A = aI, C = I, stall_iterations "
            f"{LIMIT_STALL_ITERATIONS}; searched: gain, a, joint weights, damping, reference "
            f"of the other joints, edge shifts, limit-bin weight scales ({len(names)} numbers)"
        )
    else:
        description = (
            f"B table over joints {joints} ({bins} bins each, {cells} cells) from "
            f"g(1-a) W J^T (J W J^T + lambda)^-1 at the cell centres, A = aI, C = I; searched: "
            f"gain, a, joint weights, damping, reference of the other joints ({len(names)} "
            f"numbers)"
        )
    return SearchSpace(
        "state-space",
        "scheduled-limits" if limits else "scheduled",
        "jacobian",
        names,
        decode,
        description,
        stage_dimension=head if limits else None,
    )


def search_space(
    solver: str, chain: Chain, strategy: str | None = None, parameterisation: str = "diag"
) -> SearchSpace:
    """The search space of ``solver`` with ``strategy`` on ``chain``.

    Raises:
        UsageError: Unknown solver, strategy or parameterisation.
    """
    if solver not in TUNABLE_SOLVERS:
        raise UsageError(
            f"cannot tune solver {solver!r}; tunable solvers: {', '.join(TUNABLE_SOLVERS)}"
        )
    strategies = STRATEGIES[solver]
    strategy = strategy or strategies[0]
    if strategy not in strategies:
        raise UsageError(
            f"unknown strategy {strategy!r} for {solver}; choose one of {', '.join(strategies)}"
        )
    if parameterisation not in PARAMETERISATIONS:
        raise UsageError(
            f"unknown parameterisation {parameterisation!r}; choose one of "
            f"{', '.join(PARAMETERISATIONS)}"
        )
    cls = get_solver_class(solver)
    if solver == "ik-pid":
        return _ikpid_space(cls, chain)
    if strategy == "plain":
        return _plain_state_space(cls, chain, parameterisation)
    if strategy == "scheduled":
        return _scheduled_state_space(chain)
    if strategy == "scheduled-limits":
        return _scheduled_state_space(chain, limits=True)
    return _jacobian_state_space(chain)


# ----------------------------------------------------------------------------- tuning
@dataclass
class TuneConfig:
    """Settings of one tuning run.

    Attributes:
        solver: ``ik-pid`` or ``state-space``.
        strategy: See :data:`STRATEGIES` (None = the solver's first).
        optimizers: Optimiser names (:data:`OPTIMIZERS`); each gets the full budget and
            the best on the *training* score wins.
        budget: Objective evaluations per optimiser, >= 1.
        time_limit: Wall-clock deadline of the whole :func:`tune` run [s], from its
            start: set-up, the start point's training evaluation, the searches (which
            stop early to leave time for the held-out scoring) and the held-out scoring
            all stop at it; see ``docs/tuning.md``.
        seed: Training seed (held-out: ``seed + HOLDOUT_SEED_OFFSET``); also seeds the
            optimisers.
        train: Number of (uniformly sampled) training targets.
        boundary_train: Extra training targets near the workspace boundary
            (:func:`sample_boundary_targets`), appended to the ``train`` uniform ones
            (0 = none); the held-out set stays uniform.
        holdout: Number of held-out targets.
        tol: Position tolerance [m].
        cap: Iteration limit per training solve (and the failure weight).
        holdout_cap: Iteration limit per held-out solve (None = the solver's default).
        parameterisation: For ``state-space``/``plain``: ``diag``, ``scalar`` or ``full``.
    """

    solver: str
    strategy: str | None = None
    optimizers: tuple[str, ...] = ("pso",)
    budget: int = 300
    time_limit: float = 600.0
    seed: int = 0
    train: int = 500
    boundary_train: int = 0
    holdout: int = 1000
    tol: float = 1e-3
    cap: int = 300
    holdout_cap: int | None = None
    parameterisation: str = "diag"

    def validate(self) -> None:
        """Raise :class:`UsageError` for invalid settings."""
        if self.solver not in TUNABLE_SOLVERS:
            raise UsageError(
                f"cannot tune solver {self.solver!r}; tunable solvers: {', '.join(TUNABLE_SOLVERS)}"
            )
        if not self.optimizers:
            raise UsageError("give at least one optimizer")
        for name in self.optimizers:
            if name not in OPTIMIZERS:
                raise UsageError(f"unknown optimizer {name!r}; choose from {', '.join(OPTIMIZERS)}")
        for name in ("budget", "train", "holdout", "cap"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise UsageError(f"{name} must be an integer >= 1; got {value!r}")
        b = self.boundary_train
        if isinstance(b, bool) or not isinstance(b, (int, np.integer)) or b < 0:
            raise UsageError(f"boundary_train must be an integer >= 0; got {b!r}")
        if self.holdout_cap is not None and self.holdout_cap < 1:
            raise UsageError(f"holdout_cap must be >= 1; got {self.holdout_cap!r}")
        if not (isinstance(self.seed, (int, np.integer)) and self.seed >= 0):
            raise UsageError(f"seed must be an integer >= 0; got {self.seed!r}")
        for name in ("time_limit", "tol"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
                raise UsageError(f"{name} must be a finite number > 0; got {value!r}")


@dataclass
class OptimizerRun:
    """One optimiser's search.

    Attributes:
        optimizer: Name (:data:`OPTIMIZERS` key).
        evaluations: Objective evaluations made.
        wall_time_s: Search time [s].
        best_u: Best point in ``[-1, 1]^d``.
        train: Training score of the best point (complete evaluation); None when the
            time limit let no evaluation complete.
        history: ``(evaluation, best score so far)`` at each improvement.
        stopped: ``"budget"`` or ``"time-limit"``.
    """

    optimizer: str
    evaluations: int
    wall_time_s: float
    best_u: FloatArray
    train: Score | None
    history: list[tuple[int, float]] = field(default_factory=list)
    stopped: str = "budget"
    holdout: Score | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary."""
        return {
            "optimizer": self.optimizer,
            "nevergrad_name": OPTIMIZERS[self.optimizer],
            "evaluations": self.evaluations,
            "wall_time_s": round(self.wall_time_s, 2),
            "stopped": self.stopped,
            "train": None if self.train is None else self.train.to_dict(),
            "holdout": None if self.holdout is None else self.holdout.to_dict(),
        }


@dataclass
class TuneResult:
    """Outcome of :func:`tune`.

    Attributes:
        config: The settings.
        space: The search space.
        params: Full parameter set of the winner (JSON values).
        winner: Name of the winning optimiser (best training score).
        runs: One entry per optimiser.
        baseline_train: Score of the start point on the training set.
        baseline_holdout: Score of the start point on the held-out set.
        holdout: Score of the winner on the held-out set.
        wall_time_s: Whole run [s].
    """

    config: TuneConfig
    space: SearchSpace
    params: dict[str, Any]
    winner: str
    runs: list[OptimizerRun]
    baseline_train: Score
    baseline_holdout: Score
    holdout: Score
    wall_time_s: float
    train_seed: int = 0
    holdout_seed: int = 0

    def tuning_section(self, command: str | None = None) -> dict[str, Any]:
        """The ``tuning`` section of the parameter file."""
        import nevergrad

        c = self.config
        return {
            "command": command,
            "solver": c.solver,
            "strategy": self.space.strategy,
            "parameterisation": self.space.parameterisation,
            "search_space": self.space.description,
            "dimension": self.space.dimension,
            "start_preset": self.space.base_preset,
            "optimizer": self.winner,
            "optimizers_compared": [r.to_dict() for r in self.runs],
            "nevergrad": nevergrad.__version__,
            "budget": c.budget,
            "time_limit_s": c.time_limit,
            "objective": f"failures * {c.cap} + mean iterations of successes (training set)",
            "tolerance_m": c.tol,
            "start": "mid-range of the joint limits, one attempt",
            "iteration_cap_train": c.cap,
            "iteration_cap_holdout": c.holdout_cap,
            "train": {
                "count": c.train,
                "seed": self.train_seed,
                "stream": TRAIN_STREAM,
                "boundary": c.boundary_train,
            },
            "holdout_targets": {"count": c.holdout, "seed": self.holdout_seed},
            "baseline_train": self.baseline_train.to_dict(),
            "baseline_holdout": self.baseline_holdout.to_dict(),
            "holdout": self.holdout.to_dict(),
            "wall_time_s": round(self.wall_time_s, 1),
            "date": time.strftime("%Y-%m-%d"),
        }

    def parameter_file(
        self, chain: Chain, preset_name: str | None = "tuned", command: str | None = None
    ) -> ParameterFile:
        """A :class:`ParameterFile` ready for :func:`~hydrolek_ik.parameters.save_parameter_file`."""
        return ParameterFile(
            solver=self.config.solver,
            chain=chain_signature(chain),
            params=self.params,
            tuning=self.tuning_section(command),
            preset=preset_name,
        )


Progress = Callable[[str], None]


def _build(solver_cls: type[Solver], chain: Chain, space: SearchSpace, u: FloatArray) -> Solver:
    return solver_cls(chain, space.base_preset, **space.decode(np.asarray(u, dtype=float)))


#: Share of an optimiser's budget (and of its time) spent on the first stage of a
#: two-stage search space (:attr:`SearchSpace.stage_dimension`).
FIRST_STAGE_SHARE = 0.5


def _run_optimizer(
    name: str,
    solver_cls: type[Solver],
    chain: Chain,
    space: SearchSpace,
    training: TargetSet,
    config: TuneConfig,
    deadline: float,
    seed: int,
    progress: Progress | None,
    first_stage_training: TargetSet | None = None,
) -> OptimizerRun:
    """One optimiser's search (two stages when the space has a ``stage_dimension``).

    ``first_stage_training`` (default: ``training``) is what the first stage is scored
    on: :func:`tune` passes the uniform training targets alone.
    """
    import nevergrad as ng

    d = space.dimension

    def make(dim: int, init: FloatArray, budget: int, stage_seed: int) -> Any:
        param = ng.p.Array(init=init, lower=-1.0, upper=1.0)
        param.set_mutation(sigma=0.3)
        param.random_state = np.random.RandomState(stage_seed)
        opt = ng.optimizers.registry[OPTIMIZERS[name]](parametrization=param, budget=budget)
        opt.suggest(init)  # the start point is the first candidate
        return opt

    staged = space.stage_dimension is not None and 0 < space.stage_dimension < d
    with warnings.catch_warnings():
        # cma warns when a suggested point (our start point) is told out of order.
        warnings.filterwarnings("ignore", message=".*orphanated injected solution")
        if not staged or config.budget < 2:
            opt = make(d, np.zeros(d), config.budget, seed)
            return _search(
                opt, name, solver_cls, chain, space, training, config, deadline, progress
            )
        d1 = int(space.stage_dimension or 0)
        b1 = max(1, round(FIRST_STAGE_SHARE * config.budget))
        now = time.perf_counter()
        first = _search(
            make(d1, np.zeros(d1), b1, seed),
            name,
            solver_cls,
            chain,
            space,
            training if first_stage_training is None else first_stage_training,
            config,
            now + FIRST_STAGE_SHARE * (deadline - now),
            progress,
            budget=b1,
            embed=lambda v: np.concatenate([v, np.zeros(d - d1)]),
            label=f"{name} stage 1/2",
        )
        if first.train is None:
            return first
        second = _search(
            make(d, first.best_u.copy(), config.budget - b1, seed + 7919),
            name,
            solver_cls,
            chain,
            space,
            training,
            config,
            deadline,
            progress,
            budget=config.budget - b1,
            label=f"{name} stage 2/2",
        )
        if first_stage_training is not None and first_stage_training is not training:
            # The stages were scored on different targets: stage 2 (which starts from
            # stage 1's best, so never ends worse on the full set) decides.
            best = second if second.train is not None else first
        else:
            better = second.train is not None and second.train.score <= first.train.score
            best = second if better else first
        return OptimizerRun(
            optimizer=name,
            evaluations=first.evaluations + second.evaluations,
            wall_time_s=first.wall_time_s + second.wall_time_s,
            best_u=best.best_u,
            train=best.train,
            history=first.history + [(first.evaluations + e, v) for e, v in second.history],
            stopped="time-limit" if "time-limit" in (first.stopped, second.stopped) else "budget",
        )


def _search(
    opt: Any,
    name: str,
    solver_cls: type[Solver],
    chain: Chain,
    space: SearchSpace,
    training: TargetSet,
    config: TuneConfig,
    deadline: float,
    progress: Progress | None,
    budget: int | None = None,
    embed: Callable[[FloatArray], FloatArray] | None = None,
    label: str | None = None,
) -> OptimizerRun:
    """Ask/tell ``opt`` for ``budget`` evaluations (default ``config.budget``).

    ``embed`` maps the optimiser's point to the full ``u`` (a first stage searching a
    subspace); ``label`` names the optimiser in progress messages.
    """
    d = space.dimension
    budget = config.budget if budget is None else budget
    label = name if label is None else label
    t0 = time.perf_counter()
    best_u = np.zeros(d)
    best: Score | None = None
    history: list[tuple[int, float]] = []
    stopped = "budget"
    last_report = 0.0
    evals = 0
    for evals in range(1, budget + 1):
        if time.perf_counter() > deadline:
            stopped = "time-limit"
            evals -= 1
            break
        cand = opt.ask()
        u = np.asarray(cand.value, dtype=float)
        if embed is not None:
            u = np.asarray(embed(u), dtype=float)
        try:
            solver = _build(solver_cls, chain, space, u)
            score = evaluate(
                solver,
                training,
                config.tol,
                config.cap,
                abandon_above=math.inf if best is None else best.score,
                deadline=deadline,
            )
            value = score.score
        except UsageError:
            score, value = None, math.inf
        if score is not None and score.cut_short:  # the deadline interrupted it
            stopped = "time-limit"
            evals -= 1
            break
        opt.tell(cand, value if math.isfinite(value) else 1e12)
        if score is not None and score.complete and (best is None or value < best.score):
            best, best_u = score, u.copy()
            history.append((evals, value))
        now = time.perf_counter()
        if progress is not None and (now - last_report > 2.0 or evals == budget):
            last_report = now
            b = best
            progress(
                f"[{label}] eval {evals}/{budget}  best: "
                + (
                    f"{b.successes}/{b.count} ok, median {b.median_iterations:.0f} it, "
                    f"score {b.score:.1f}"
                    if b is not None
                    else "-"
                )
                + f"  ({now - t0:.0f} s)"
            )
    # best stays None when no evaluation completed before the deadline: tune() decides.
    return OptimizerRun(
        optimizer=name,
        evaluations=evals,
        wall_time_s=time.perf_counter() - t0,
        best_u=best_u,
        train=best,
        history=history,
        stopped=stopped,
    )


def tune(chain: Chain, config: TuneConfig, progress: Progress | None = None) -> TuneResult:
    """Tune ``config.solver`` on ``chain`` (the method: ``docs/tuning.md``).

    Every phase runs against one deadline, ``config.time_limit`` seconds after the call:
    the start point's training evaluation, the searches (stopped early to leave an
    estimated reserve for the held-out scoring) and the held-out scoring (the winner's
    first); evaluations the deadline interrupts are marked ``cut_short``.

    Args:
        chain: Chain to tune for.
        config: Settings (validated here).
        progress: Called with one-line progress messages (e.g. print to stderr).

    Raises:
        UsageError: Invalid settings, unknown solver/strategy/optimiser, or a time limit
            too short for any optimiser to complete one evaluation (or for the winner's
            held-out scoring to score a single target); the message says how long one
            evaluation takes.
    """
    config.validate()
    import nevergrad  # noqa: F401  (imported before the clock starts: ~1 s, once)

    t_start = time.perf_counter()
    final = t_start + config.time_limit
    space = search_space(config.solver, chain, config.strategy, config.parameterisation)
    config.strategy = space.strategy
    solver_cls = get_solver_class(config.solver)
    training, held_out = split_targets(
        chain, config.train, config.holdout, config.seed, config.boundary_train
    )

    def say(msg: str) -> None:
        if progress is not None:
            progress(msg)

    say(
        f"tuning {config.solver} ({space.strategy}: {space.description}) on {chain.robot.name} "
        f"{chain.base_frame}->{chain.tip_frame}; train {len(training)} targets (seed "
        f"{config.seed}"
        + (f"; {config.boundary_train} near the boundary" if config.boundary_train else "")
        + f"), held-out {config.holdout} (seed {config.seed + HOLDOUT_SEED_OFFSET}); "
        f"time limit {config.time_limit:g} s"
    )
    start_solver = _build(solver_cls, chain, space, np.zeros(space.dimension))
    baseline_train = evaluate(start_solver, training, config.tol, config.cap, deadline=final)
    if baseline_train.cut_short:
        raise UsageError(_too_short(config, baseline_train, time.perf_counter() - t_start))
    say(
        f"start point: train {baseline_train.successes}/{baseline_train.count}, median "
        f"{baseline_train.median_iterations:.0f} it ({baseline_train.elapsed_s:.1f} s)"
    )
    # Leave time for the held-out evaluations (start point and every optimiser's best);
    # held-out solves may run longer than training ones (their iteration cap), hence 3x.
    per_target = max(baseline_train.mean_time_ms, 0.5) / 1000.0
    holdout_estimate = 3.0 * per_target * config.holdout * (1 + len(config.optimizers))
    reserve = min(0.3 * config.time_limit, holdout_estimate)
    deadline = final - reserve
    # A two-stage space searches its first stage on the uniform training targets alone.
    uniform = (
        TargetSet(training.positions[: config.train], seed=config.seed)
        if config.boundary_train
        else None
    )
    runs: list[OptimizerRun] = []
    for i, name in enumerate(config.optimizers):
        remaining = len(config.optimizers) - i
        share = (deadline - time.perf_counter()) / remaining
        run = _run_optimizer(
            name,
            solver_cls,
            chain,
            space,
            training,
            config,
            time.perf_counter() + share,
            config.seed + i,
            progress,
            first_stage_training=uniform,
        )
        runs.append(run)
        t = run.train
        say(
            f"[{name}] done: {run.evaluations} evaluations in {run.wall_time_s:.0f} s "
            f"({run.stopped}); "
            + (
                f"train {t.successes}/{t.count}, median {t.median_iterations:.0f} it"
                if t is not None
                else "no evaluation completed"
            )
        )
    completed = [r for r in runs if r.train is not None]
    if not completed:
        raise UsageError(
            _too_short(config, baseline_train, time.perf_counter() - t_start, reserve=reserve)
        )
    winner = min(completed, key=lambda r: _train_score(r))
    hold_cap = config.holdout_cap
    # The winner's held-out score goes into the file: score it first.
    ordered = [winner, *(r for r in completed if r is not winner)]
    winner.holdout = evaluate(
        _build(solver_cls, chain, space, winner.best_u),
        held_out,
        config.tol,
        hold_cap,
        deadline=final,
    )
    if winner.holdout.count == 0:
        raise UsageError(
            f"time limit of {config.time_limit:g} s is too short (--time-limit): the search "
            f"left no time to score the winner on a single held-out target; one training "
            f"evaluation takes about {baseline_train.elapsed_s:.1f} s and the held-out "
            f"scoring about {holdout_estimate:.1f} s"
        )
    baseline_holdout = evaluate(start_solver, held_out, config.tol, hold_cap, deadline=final)
    for run in ordered:
        if run is not winner:
            run.holdout = evaluate(
                _build(solver_cls, chain, space, run.best_u),
                held_out,
                config.tol,
                hold_cap,
                deadline=final,
            )
        ho = run.holdout
        if ho is None:  # set above; keeps mypy happy
            raise RuntimeError("run has no held-out score")
        say(
            f"[{run.optimizer}] held-out {ho.successes}/{ho.count}, median "
            f"{ho.median_iterations:.0f} it, p95 {ho.p95_iterations:.0f} it"
            + (" (cut short by the time limit)" if ho.cut_short else "")
        )
    best_solver = _build(solver_cls, chain, space, winner.best_u)
    say(
        f"winner: {winner.optimizer} (best training score); start point held-out "
        f"{baseline_holdout.successes}/{baseline_holdout.count}"
        + (" (cut short by the time limit)" if baseline_holdout.cut_short else "")
    )
    return TuneResult(
        config=config,
        space=space,
        params=best_solver.parameters_dict(),
        winner=winner.optimizer,
        runs=runs,
        baseline_train=baseline_train,
        baseline_holdout=baseline_holdout,
        holdout=winner.holdout,
        wall_time_s=time.perf_counter() - t_start,
        train_seed=config.seed,
        holdout_seed=config.seed + HOLDOUT_SEED_OFFSET,
    )


def _train_score(run: OptimizerRun) -> float:
    return math.inf if run.train is None else run.train.score


def _too_short(
    config: TuneConfig, baseline: Score, used_s: float, reserve: float | None = None
) -> str:
    """The message of a time limit that let no optimiser complete an evaluation."""
    n_train = config.train + config.boundary_train
    head = (
        f"time limit of {config.time_limit:g} s is too short (--time-limit): no optimiser "
        f"completed an evaluation"
    )
    if baseline.cut_short:
        if baseline.count:
            per_eval = baseline.elapsed_s / baseline.count * n_train
            return (
                f"{head}; the start point's evaluation was cut short after "
                f"{baseline.count} of {n_train} training targets, so one evaluation "
                f"takes about {per_eval:.1f} s; allow several times that per optimiser"
            )
        return (
            f"{head}; {used_s:.2f} s went on set-up and not one training solve finished, "
            f"so one evaluation of {n_train} targets takes longer than the whole limit"
        )
    per_eval = baseline.elapsed_s
    suggested = used_s + len(config.optimizers) * 2.0 * per_eval + (reserve or 0.0)
    return (
        f"{head}; one evaluation of the {n_train} training targets takes about "
        f"{per_eval:.1f} s and {reserve or 0.0:.1f} s are kept for the held-out scoring; "
        f"allow well over {suggested:.0f} s"
    )


__all__ = [
    "HOLDOUT_SEED_OFFSET",
    "OPTIMIZERS",
    "PARAMETERISATIONS",
    "STRATEGIES",
    "TUNABLE_SOLVERS",
    "OptimizerRun",
    "Score",
    "SearchSpace",
    "TuneConfig",
    "TuneResult",
    "assert_disjoint",
    "evaluate",
    "objective_value",
    "sample_boundary_targets",
    "schedule_layout",
    "search_space",
    "split_targets",
    "tune",
    "weighted_pinv_batch",
    "weighted_pinv_matrix",
]
