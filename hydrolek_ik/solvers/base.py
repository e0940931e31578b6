"""The solver interface every IK method implements.

A solver is bound to one :class:`~hydrolek_ik.model.Chain` and a parameter set (a named
preset, a tuned-parameter file, and/or explicit overrides). :meth:`Solver.solve` handles
what is common to all methods: input validation, the start configuration, seeded random
restarts, the wall-clock budget, and an independent re-check of the answer with the
chain's forward kinematics and joint limits. A method only implements
:meth:`Solver._solve_once`, which iterates on a joint vector in place and returns an
:class:`Attempt` (its status claim, iterations and diagnostics).

Solvers are reentrant: one solver object may serve many threads at once. Nothing that
belongs to one attempt is stored on the solver (``_solve_once`` returns it), and
Pinocchio scratch data is per thread (:attr:`hydrolek_ik.model.Chain.data`).

Writing a solver::

    @dataclass
    class MyParams:
        gain: float = 0.5

    class MySolver(Solver):
        description = "one line shown by `hydrolek-ik solvers`"
        Params = MyParams

        def _solve_once(self, problem, q):
            for k in range(problem.max_iterations):
                e, pos_err, ori_err = problem.error(q)
                if problem.converged(pos_err, ori_err):
                    return Attempt(Status.CONVERGED, k)
                ...update q in place, clip to limits...
            return Attempt(Status.ITERATION_LIMIT, problem.max_iterations)

and register it under the ``hydrolek_ik.solvers`` entry-point group.
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from hydrolek_ik.exceptions import InvalidOption, InvalidTarget, PresetNotFound, UsageError
from hydrolek_ik.model import Chain, FloatArray
from hydrolek_ik.results import STATUS_CODES, BatchResult, Result, Status
from hydrolek_ik.solvers.tip_kinematics import KernelKinematics, PinocchioKinematics
from hydrolek_ik.targets import Target, TargetSet


@dataclass(frozen=True)
class SolveOptions:
    """Options common to every solver.

    Attributes:
        position_tolerance: Success threshold on the tip position error [m].
        orientation_tolerance: Success threshold on the orientation error [rad]
            (used only for targets with an orientation).
        max_iterations: Iteration limit per attempt; None = the solver's default.
        timeout: Wall-clock budget for the whole solve, all attempts [s].
        attempts: Number of starts: the given start, then seeded uniform random
            configurations within the limits.
        seed: Seed of the random restarts.
        record_trace: Record the per-iteration error of the last attempt.
    """

    position_tolerance: float = 1e-3
    orientation_tolerance: float = 1e-3
    max_iterations: int | None = None
    timeout: float = 1.0
    attempts: int = 1
    seed: int = 0
    record_trace: bool = False

    def __post_init__(self) -> None:
        for name in ("position_tolerance", "orientation_tolerance", "timeout"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(
                value, (int, float, np.floating, np.integer)
            ):
                raise InvalidOption(f"{name} must be a number; got {value!r}")
            if not math.isfinite(value) or value <= 0:
                raise InvalidOption(f"{name} must be finite and > 0; got {value!r}")
        if self.max_iterations is not None and (
            not _is_int(self.max_iterations) or self.max_iterations < 1
        ):
            raise InvalidOption(
                f"max_iterations must be an integer >= 1; got {self.max_iterations!r}"
            )
        if not _is_int(self.attempts) or not 1 <= self.attempts <= 100_000:
            raise InvalidOption(f"attempts must be an integer in 1..100000; got {self.attempts!r}")
        if not _is_int(self.seed) or self.seed < 0:
            raise InvalidOption(f"seed must be an integer >= 0; got {self.seed!r}")


def _is_int(value: object) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool)


def check_positive(solver: str, name: str, value: Any) -> float:
    """``value`` as a float if it is a finite number > 0, else :class:`InvalidOption`."""
    return _check_number(solver, name, value, strict=True)


def check_nonnegative(solver: str, name: str, value: Any) -> float:
    """``value`` as a float if it is a finite number >= 0, else :class:`InvalidOption`."""
    return _check_number(solver, name, value, strict=False)


def _check_number(solver: str, name: str, value: Any, strict: bool) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise InvalidOption(f"{solver}: {name} must be a number; got {value!r}")
    bad = value <= 0 if strict else value < 0
    if not math.isfinite(value) or bad:
        bound = "> 0" if strict else ">= 0"
        raise InvalidOption(f"{solver}: {name} must be finite and {bound}; got {value!r}")
    return float(value)


def check_integer(solver: str, name: str, value: Any, minimum: int = 1) -> int:
    """``value`` as an int if it is an integer >= ``minimum``, else :class:`InvalidOption`."""
    if not _is_int(value) or value < minimum:
        raise InvalidOption(f"{solver}: {name} must be an integer >= {minimum}; got {value!r}")
    return int(value)


@dataclass
class EmptyParams:
    """Parameters of a solver that has none."""


#: What :attr:`Problem.kinematics` may be.
TipKinematics = PinocchioKinematics | KernelKinematics


@dataclass(frozen=True)
class Attempt:
    """What one attempt of a method produced (returned by :meth:`Solver._solve_once`).

    Attributes:
        status: The method's own claim (the base class re-checks it by FK).
        iterations: Iterations used by the attempt.
        extras: Method diagnostics attached to the result when this attempt is the best
            one (e.g. ``joint_moves`` of ``ik-pid``, ``state`` of ``state-space``).
    """

    status: Status
    iterations: int
    extras: Mapping[str, Any] = dataclasses.field(default_factory=dict)


def as_attempt(outcome: Attempt | tuple[Status, int]) -> Attempt:
    """Accept an :class:`Attempt` or a plugin's plain ``(status, iterations)`` pair."""
    if isinstance(outcome, Attempt):
        return outcome
    status, iterations = outcome
    return Attempt(status, int(iterations))


class Problem:
    """One attempt's inputs, with the error function the methods share.

    Attributes:
        chain: The chain being solved.
        position: Target position [m], shape ``(3,)``.
        rotation: Target rotation ``(3, 3)`` or None (position only).
        dim: Error dimension: 3 (position) or 6 (position and orientation).
        position_tolerance: [m].
        orientation_tolerance: [rad].
        max_iterations: Iteration limit of this attempt.
        deadline: ``time.perf_counter()`` value after which the attempt must stop.
        trace: List the attempt appends ``(position_error, orientation_error)`` to, or None.
        kinematics: Tip pose and Jacobian the attempt evaluates (``placement(q)``,
            ``jacobian(q)``): Pinocchio unless another backend was given.
    """

    __slots__ = (
        "_err",
        "chain",
        "deadline",
        "dim",
        "kinematics",
        "max_iterations",
        "orientation_tolerance",
        "position",
        "position_tolerance",
        "rotation",
        "trace",
    )

    def __init__(
        self,
        chain: Chain,
        target: Target,
        options: SolveOptions,
        max_iterations: int,
        deadline: float,
        kinematics: TipKinematics | None = None,
    ) -> None:
        self.chain = chain
        self.kinematics = kinematics if kinematics is not None else PinocchioKinematics(chain)
        self.position = target.position
        self.rotation = target.rotation
        self.dim = 3 if target.rotation is None else 6
        self.position_tolerance = float(options.position_tolerance)
        self.orientation_tolerance = float(options.orientation_tolerance)
        self.max_iterations = max_iterations
        self.deadline = deadline
        self.trace: list[tuple[float, float]] | None = None
        self._err = np.zeros(self.dim)

    def error(self, q: FloatArray) -> tuple[FloatArray, float, float]:
        """Task-space error of configuration ``q`` and its norms.

        Returns:
            ``(e, position_error, orientation_error)`` where ``e`` (shape ``(dim,)``,
            reused between calls: copy it to keep it) is the target minus the current
            position [m], followed for pose targets by the rotation vector ``log(R_t R^T)``
            [rad], both in base-frame axes; ``orientation_error`` is 0.0 for position-only.
        """
        translation, rotation = self.kinematics.placement(q)
        e = self._err
        e[:3] = self.position - translation
        pos_err = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
        ori_err = 0.0
        if self.rotation is not None:
            e[3:] = pin.log3(self.rotation @ rotation.T)
            ori_err = math.sqrt(e[3] * e[3] + e[4] * e[4] + e[5] * e[5])
        if self.trace is not None:
            self.trace.append((pos_err, ori_err if self.rotation is not None else math.nan))
        return e, pos_err, ori_err

    def converged(self, position_error: float, orientation_error: float) -> bool:
        """True when both errors are within tolerance."""
        return position_error <= self.position_tolerance and (
            self.rotation is None or orientation_error <= self.orientation_tolerance
        )

    def timed_out(self) -> bool:
        """True once the attempt's wall-clock budget is spent."""
        return time.perf_counter() > self.deadline


#: An attempt: updates ``q`` in place for a :class:`Problem`, returns its outcome.
AttemptFunction = Callable[[Problem, FloatArray], "Attempt | tuple[Status, int]"]


@dataclass(frozen=True)
class _Checked:
    """One attempt after the base class's re-check (private to :meth:`Solver.solve`)."""

    q: FloatArray
    status: Status
    ok: bool
    iterations: int
    position_error: float
    orientation_error: float
    score: float
    trace: FloatArray | None
    extras: Mapping[str, Any]


class Solver(ABC):
    """Base class of every IK solver.

    Args:
        chain: Chain to solve for.
        preset: Name of a preset (see :meth:`presets`) or path to a tuned-parameter file;
            None selects :attr:`default_preset`.
        **params: Parameter overrides (fields of :attr:`Params`).

    Raises:
        PresetNotFound: Unknown preset name (the message lists the available ones).
        InvalidOption: Unknown parameter or invalid value.
    """

    #: Registered name (the registry sets it to the entry-point name).
    name: ClassVar[str] = "unnamed"
    #: One-line description shown by ``hydrolek-ik solvers``.
    description: ClassVar[str] = ""
    #: Parameter dataclass of the method.
    Params: ClassVar[type] = EmptyParams
    #: Iteration limit when :attr:`SolveOptions.max_iterations` is None.
    default_max_iterations: ClassVar[int] = 500
    #: Whether targets with orientation are supported.
    supports_orientation: ClassVar[bool] = True

    def __init__(self, chain: Chain, preset: str | os.PathLike[str] | None = None, **params: Any):
        if not isinstance(chain, Chain):
            raise UsageError(f"a solver needs a hydrolek_ik Chain; got {type(chain).__name__}")
        self.chain = chain
        self.preset = str(preset) if preset is not None else self._initial_preset()
        values = dict(self.preset_values(self.preset))
        values.update(params)
        self.params = self._build_params(values)
        self.setup()

    # ------------------------------------------------------------------ parameters
    def presets(self) -> dict[str, dict[str, Any]]:
        """Named parameter sets available for this solver on this chain."""
        return {"default": {}}

    def default_preset(self) -> str:
        """Preset used when none is given."""
        return "default"

    def available_presets(self) -> dict[str, dict[str, Any]]:
        """The method's own :meth:`presets` plus tuned parameter files shipped for this chain."""
        from hydrolek_ik.parameters import bundled_presets

        out = dict(self.presets())
        out.update(bundled_presets(self.name, self.chain))
        return out

    def _initial_preset(self) -> str:
        # A shipped `tuned` preset for this very chain beats the method's generic default.
        from hydrolek_ik.parameters import bundled_presets

        return (
            "tuned" if "tuned" in bundled_presets(self.name, self.chain) else self.default_preset()
        )

    def preset_values(self, preset: str) -> Mapping[str, Any]:
        """Parameter values of a preset name or a tuned-parameter file path."""
        available = self.available_presets()
        if preset in available:
            return available[preset]
        path = Path(preset)
        if path.suffix.lower() in (".json", ".yaml", ".yml") or path.is_file():
            from hydrolek_ik.parameters import load_parameter_file

            return load_parameter_file(path, solver=self.name, chain=self.chain).params
        raise PresetNotFound(self.name, preset, available)

    def _build_params(self, values: Mapping[str, Any]) -> Any:
        fields = {f.name for f in dataclasses.fields(self.Params)}
        unknown = sorted(set(values) - fields)
        if unknown:
            raise InvalidOption(
                f"solver {self.name!r} has no parameter(s) {', '.join(unknown)}; "
                f"valid parameters: {', '.join(sorted(fields)) or '(none)'}"
            )
        try:
            params = self.Params(**values)
        except (TypeError, ValueError) as exc:
            raise InvalidOption(f"invalid parameters for solver {self.name!r}: {exc}") from exc
        return self.validate_params(params)

    def validate_params(self, params: Any) -> Any:
        """Check and normalise a parameter set (override to validate ranges and shapes)."""
        return params

    def setup(self) -> None:
        """Precompute whatever the method needs once per chain and parameter set."""

    def parameters_dict(self) -> dict[str, Any]:
        """The current parameters as JSON-ready values (arrays become nested lists)."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self.params):
            value = getattr(self.params, f.name)
            out[f.name] = value.tolist() if isinstance(value, np.ndarray) else value
        return out

    # ------------------------------------------------------------------ solving
    @abstractmethod
    def _solve_once(self, problem: Problem, q: FloatArray) -> Attempt | tuple[Status, int]:
        """Run one attempt, updating ``q`` (shape ``(n,)``) in place.

        Implementations must stop within ``problem.max_iterations`` iterations, return
        ``Status.TIMEOUT`` once ``problem.timed_out()``, and keep ``q`` within the limits.
        They must not store anything about the attempt on ``self``: the same solver may
        run attempts in several threads at once.

        Returns:
            An :class:`Attempt` (a plain ``(status, iterations)`` pair is accepted too).
        """

    def solve(
        self,
        target: Target | npt.ArrayLike,
        q0: npt.ArrayLike | None = None,
        options: SolveOptions | None = None,
    ) -> Result:
        """Solve one target.

        Args:
            target: A :class:`Target`, or a position ``(3,)`` [m] in the base frame.
            q0: Start configuration ``(n,)``; None = mid-range of the limits. A start
                outside the limits is clipped to them.
            options: Tolerances, limits, restarts; None = :class:`SolveOptions` defaults.

        Returns:
            A :class:`Result`; failure to converge is reported there, not raised.
        """
        return self._solve_checked(*self._solve_inputs(target, q0, options))

    def _solve_inputs(
        self, target: Target | npt.ArrayLike, q0: npt.ArrayLike | None, options: SolveOptions | None
    ) -> tuple[Target, FloatArray, SolveOptions]:
        """Validated ``(target, start, options)`` of :meth:`solve`."""
        target = as_target(target)
        opts = options if options is not None else SolveOptions()
        if not isinstance(opts, SolveOptions):
            raise InvalidOption(f"options must be SolveOptions; got {type(opts).__name__}")
        self.require_target_kind(target.has_orientation)
        start = (
            self.chain.mid_configuration
            if q0 is None
            else self.chain.clip(self.chain.check_configuration(q0, "q0"))
        )
        return target, start, opts

    def _solve_checked(
        self,
        target: Target,
        start: FloatArray,
        opts: SolveOptions,
        kinematics: TipKinematics | None = None,
        run: AttemptFunction | None = None,
    ) -> Result:
        """:meth:`solve`'s loop, attempts ``run`` (None: _solve_once) on ``kinematics``."""
        run = self._solve_once if run is None else run
        chain = self.chain
        t0 = time.perf_counter()
        deadline = t0 + opts.timeout
        max_iter = opts.max_iterations or self.default_max_iterations
        problem = Problem(chain, target, opts, max_iter, deadline, kinematics)
        rng: np.random.Generator | None = None
        best: _Checked | None = None
        total_iterations = 0
        attempt = 0
        for attempt in range(1, opts.attempts + 1):
            if attempt == 1:
                attempt_start = start
            else:
                if rng is None:
                    rng = np.random.default_rng(opts.seed)
                attempt_start = chain.random_configurations(1, rng)[0]
            checked = self._run_attempt(problem, attempt_start, opts.record_trace, run)
            total_iterations += checked.iterations
            if best is None or checked.ok or checked.score < best.score:
                best = checked
            if checked.ok or time.perf_counter() > deadline:
                if not checked.ok and attempt < opts.attempts:
                    best = dataclasses.replace(best, status=Status.TIMEOUT)
                break
        if best is None:  # unreachable: attempts >= 1
            raise RuntimeError("no attempt ran")
        return Result(
            q=best.q,
            success=best.status is Status.CONVERGED,
            status=best.status,
            iterations=total_iterations,
            attempts=attempt,
            position_error=best.position_error,
            orientation_error=best.orientation_error if target.has_orientation else None,
            time_s=time.perf_counter() - t0,
            solver=self.name,
            trace=best.trace,
            extras=dict(best.extras),
        )

    def _run_attempt(
        self, problem: Problem, start: FloatArray, record_trace: bool, run: AttemptFunction
    ) -> _Checked:
        """One attempt from ``start`` (not modified), then the independent FK re-check."""
        chain = self.chain
        q = start.copy()
        problem.trace = [] if record_trace else None
        try:
            outcome = as_attempt(run(problem, q))
        except (FloatingPointError, np.linalg.LinAlgError, ArithmeticError):
            outcome = Attempt(Status.NUMERICAL_ERROR, 0)
        status = outcome.status
        np.maximum(q, chain.lower, out=q)  # q is this attempt's own array
        np.minimum(q, chain.upper, out=q)
        trace = problem.trace
        problem.trace = None
        _, pos_err, ori_err = problem.error(q)  # independent re-check by FK
        if not (math.isfinite(pos_err) and math.isfinite(ori_err)):  # NaN in q
            status, q = Status.NUMERICAL_ERROR, start.copy()
            _, pos_err, ori_err = problem.error(q)
        ok = problem.converged(pos_err, ori_err)
        if ok:
            status = Status.CONVERGED
        elif status is Status.CONVERGED:
            status = Status.RECHECK_FAILED
        return _Checked(
            q=q,
            status=status,
            ok=ok,
            iterations=int(outcome.iterations),
            position_error=pos_err,
            orientation_error=ori_err,
            score=pos_err + (ori_err if problem.rotation is not None else 0.0),
            trace=None if trace is None else np.array(trace, dtype=float).reshape(-1, 2),
            extras=outcome.extras,
        )

    def orientation_unsupported_reason(self) -> str | None:
        """Why pose targets cannot be solved with the current parameters; None if they can.

        Solvers whose pose support depends on their parameters override this (and
        :attr:`supports_orientation`) to say what would work.
        """
        if self.supports_orientation:
            return None
        return f"solver {self.name!r} solves position-only targets"

    def require_target_kind(self, has_orientation: bool) -> None:
        """Raise :class:`InvalidOption` before any work if pose targets are unsupported."""
        if has_orientation:
            reason = self.orientation_unsupported_reason()
            if reason is not None:
                raise InvalidOption(reason)

    def solve_batch(
        self,
        targets: TargetSet | npt.ArrayLike,
        q0: npt.ArrayLike | None = None,
        options: SolveOptions | None = None,
        progress: Callable[[int], None] | None = None,
    ) -> BatchResult:
        """Solve many targets.

        The default implementation solves them one after the other; solvers with a
        vectorised method override it.

        Args:
            targets: A :class:`TargetSet`, or positions ``(N, 3)`` [m].
            q0: Start ``(n,)`` shared by all targets, or one per target ``(N, n)``;
                None = mid-range of the limits.
            options: As for :meth:`solve`.
            progress: Called with the number of targets finished after each one.
        """
        tset = as_target_set(targets)
        opts = options if options is not None else SolveOptions()
        if not isinstance(opts, SolveOptions):
            raise InvalidOption(f"options must be SolveOptions; got {type(opts).__name__}")
        self.require_target_kind(tset.has_orientation)
        starts = self._batch_starts(len(tset), q0)
        results = []
        for i in range(len(tset)):
            results.append(self._solve_checked(tset[i], starts[i], opts))
            if progress is not None:
                progress(i + 1)
        return BatchResult.from_results(results, self.chain.n, self.name)

    def _batch_starts(self, count: int, q0: npt.ArrayLike | None) -> FloatArray:
        chain = self.chain
        if q0 is None:
            return np.tile(chain.mid_configuration, (count, 1))
        arr = np.asarray(q0, dtype=float)
        if arr.ndim == 1:
            return np.tile(chain.clip(chain.check_configuration(arr, "q0")), (count, 1))
        if arr.shape != (count, chain.n) or not np.all(np.isfinite(arr)):
            raise InvalidOption(f"q0 must have shape ({chain.n},) or ({count}, {chain.n})")
        return np.clip(arr, chain.lower, chain.upper)


def as_target(target: Target | npt.ArrayLike) -> Target:
    """Accept a :class:`Target` or a position ``(3,)`` [m]."""
    if isinstance(target, Target):
        return target
    return Target(np.asarray(target, dtype=float))


def as_target_set(targets: TargetSet | npt.ArrayLike) -> TargetSet:
    """Accept a :class:`TargetSet` or positions ``(N, 3)`` [m]."""
    if isinstance(targets, TargetSet):
        return targets
    try:
        return TargetSet(np.asarray(targets, dtype=float))
    except (TypeError, ValueError) as exc:
        raise InvalidTarget(f"targets must be a TargetSet or an (N, 3) array: {exc}") from exc


__all__ = [
    "STATUS_CODES",
    "Attempt",
    "AttemptFunction",
    "EmptyParams",
    "Problem",
    "SolveOptions",
    "Solver",
    "as_attempt",
    "as_target",
    "as_target_set",
    "check_integer",
    "check_nonnegative",
    "check_positive",
]
