"""Levenberg-Marquardt IK with error-adaptive damping and early restarts: the fast default.

Each iteration takes the step ``dq = J^T (J J^T + lambda I)^-1 e`` with the damping
``lambda = w_err * E + w_bias`` growing with the squared error ``E = 1/2 |e|^2`` (the
Sugihara (2011) choice: large steps far away stay damped, the last steps are nearly
Gauss-Newton), then saturates at the joint limits; joints that a limit blocks are
dropped from the step and the step is re-solved, so the others take up the motion. An
attempt that stops making progress (error not reduced by ``progress_ratio`` within
``patience`` iterations) ends early as ``STALLED``, so the seeded random restarts of
:class:`~hydrolek_ik.solvers.base.Solver` start sooner than an iteration limit would.

The attempt runs in compiled code (Numba: :mod:`hydrolek_ik.solvers.lm_kernels` on the
shared kernel of :mod:`hydrolek_ik.solvers.kinematics`) on the chain's joint geometry; answers are re-checked with Pinocchio like every solver's.
:meth:`LMSolver.solve_batch` solves many targets in parallel threads.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from hydrolek_ik.exceptions import InvalidOption
from hydrolek_ik.model import FloatArray
from hydrolek_ik.results import STATUS_CODES, BatchResult, Status
from hydrolek_ik.solvers import kinematics, lm_kernels
from hydrolek_ik.solvers.base import (
    Attempt,
    Problem,
    SolveOptions,
    Solver,
    as_target_set,
    check_integer,
    check_positive,
)

#: Kernel status codes -> statuses.
_STATUS = {
    kinematics.CONVERGED: Status.CONVERGED,
    kinematics.ITERATION_LIMIT: Status.ITERATION_LIMIT,
    kinematics.STALLED: Status.STALLED,
    kinematics.NUMERICAL_ERROR: Status.NUMERICAL_ERROR,
}
#: Iterations per kernel call: the wall-clock budget is checked between chunks.
_CHUNK = 256
#: Targets per parallel block of one attempt round: the budget is checked between blocks.
_BLOCK = 1024


@dataclass
class LMParams:
    """Parameters of :class:`LMSolver`.

    Attributes:
        error_damping: ``w_err`` for position targets: damping per unit of squared
            error ``E`` [m^2 / m^2, dimensionless].
        pose_error_damping: ``w_err`` for pose targets (their error mixes metres and
            weighted radians, and smaller damping converges in fewer iterations).
        bias_damping: ``w_bias``: constant damping that keeps the step bounded at
            singularities [m^2].
        orientation_weight: Weight of orientation rows relative to position [m/rad].
        max_step: Largest joint change per iteration [rad or m].
        patience: Iterations allowed without enough progress before giving up.
        progress_ratio: Required error reduction factor over ``patience`` iterations.
        attempt_iterations: Iteration limit of one attempt when the options give none.
    """

    error_damping: float = 1.0
    pose_error_damping: float = 0.1
    bias_damping: float = 1e-6
    orientation_weight: float = 0.25
    max_step: float = 0.6
    patience: int = 8
    progress_ratio: float = 0.5
    attempt_iterations: int = 60


class LMSolver(Solver):
    """Levenberg-Marquardt with adaptive damping, limit-aware steps, early restarts."""

    name = "lm"
    description = (
        "Levenberg-Marquardt, adaptive damping, limit-aware steps; compiled; parallel batches"
    )
    Params = LMParams

    def validate_params(self, params: LMParams) -> LMParams:
        fields = ("error_damping", "pose_error_damping", "bias_damping", "orientation_weight")
        for field in (*fields, "max_step"):
            setattr(params, field, check_positive(self.name, field, getattr(params, field)))
        for field in ("patience", "attempt_iterations"):
            setattr(params, field, check_integer(self.name, field, getattr(params, field)))
        if not 0 < params.progress_ratio < 1:
            raise InvalidOption(
                f"lm: progress_ratio must be in (0, 1); got {params.progress_ratio!r}"
            )
        return params

    @property
    def default_max_iterations(self) -> int:  # type: ignore[override]
        return int(self.params.attempt_iterations)

    def setup(self) -> None:
        self._geom = kinematics.ChainGeometry(self.chain)
        self._no_rotation = np.eye(3)
        self._no_trace = np.empty((0, 2))
        self._args = {pose: self._build_kernel_args(pose) for pose in (False, True)}
        # Load (or compile, the first time) the kernel now, so that the first solve's
        # time_s measures the solve and not Numba.
        geometry, tuning = self._kernel_args(False)
        lm_kernels.lm_attempt(
            self.chain.mid_configuration.copy(), np.zeros(3), self._no_rotation, False,
            *geometry, 1e-3, 1e-3, 1, *tuning, self._no_trace,
        )  # fmt: skip

    def _kernel_args(self, pose: bool) -> tuple[tuple[Any, ...], tuple[Any, ...]]:
        """Geometry and tuning arguments of the kernels (built once in :meth:`setup`)."""
        return self._args[pose]

    def _build_kernel_args(self, pose: bool) -> tuple[tuple[Any, ...], tuple[Any, ...]]:
        g, p = self._geom, self.params
        w_err = p.pose_error_damping if pose else p.error_damping
        return (
            (g.rot, g.trans, g.axes, g.revolute, g.tip_rot, g.tip_trans, g.lower, g.upper),
            (p.orientation_weight, w_err, p.bias_damping, p.max_step, p.patience, p.progress_ratio),
        )

    def _solve_once(self, problem: Problem, q: FloatArray) -> Attempt:
        pose = problem.rotation is not None
        geometry, tuning = self._kernel_args(pose)
        target_rot = problem.rotation if pose else self._no_rotation
        done = 0
        while True:
            chunk = min(_CHUNK, problem.max_iterations - done)
            trace = np.empty((chunk, 2)) if problem.trace is not None else self._no_trace
            code, iterations = lm_kernels.lm_attempt(
                q, problem.position, target_rot, pose, *geometry,
                problem.position_tolerance, problem.orientation_tolerance, chunk, *tuning, trace,
            )  # fmt: skip
            if problem.trace is not None:
                rows = min(iterations + 1, chunk)
                problem.trace.extend((float(a), float(b)) for a, b in trace[:rows])
            done += iterations
            status = _STATUS[code]
            if status is not Status.ITERATION_LIMIT or done >= problem.max_iterations:
                return Attempt(status, done)
            if problem.timed_out():
                return Attempt(Status.TIMEOUT, done)

    # ------------------------------------------------------------------ batches
    def solve_batch(
        self,
        targets: object,
        q0: npt.ArrayLike | None = None,
        options: SolveOptions | None = None,
        progress: Callable[[int], None] | None = None,
    ) -> BatchResult:
        """Solve many targets in parallel threads (compiled; no Python per iteration).

        Same contract and answers as :meth:`Solver.solve_batch`: attempt ``a`` of every
        target starts from the same seeded random configuration as :meth:`solve` would
        use, each answer is re-checked with Pinocchio FK and the limits. Attempts run
        in rounds (attempt ``a`` of every unsolved target, in parallel blocks); the
        wall-clock budget (``options.timeout`` per target, summed) is checked between
        blocks, and targets whose round did not run in time end with their best answer
        so far and the status TIMEOUT. Times per target sum their share of each block's
        wall time. No traces.
        """
        tset = as_target_set(targets)  # type: ignore[arg-type]
        opts = options if options is not None else SolveOptions()
        if not isinstance(opts, SolveOptions):
            raise InvalidOption(f"options must be SolveOptions; got {type(opts).__name__}")
        self.require_target_kind(tset.has_orientation)
        chain = self.chain
        count = len(tset)
        starts = np.ascontiguousarray(self._batch_starts(count, q0))
        rng = np.random.default_rng(opts.seed)
        restarts = np.ascontiguousarray(chain.random_configurations(opts.attempts - 1, rng))
        pose = tset.rotations is not None
        rotations = (
            np.ascontiguousarray(tset.rotations)
            if tset.rotations is not None
            else np.broadcast_to(self._no_rotation, (count, 3, 3)).copy()
        )
        positions = np.ascontiguousarray(tset.positions)
        geometry, tuning = self._kernel_args(pose)
        max_iter = opts.max_iterations or self.default_max_iterations
        q = starts.copy()
        best = np.full(count, np.inf)
        codes = np.full(count, kinematics.ITERATION_LIMIT, dtype=np.int64)
        iterations = np.zeros(count, dtype=np.int64)
        attempts = np.zeros(count, dtype=np.int64)
        done = np.zeros(count, dtype=bool)
        times = np.zeros(count)
        timed_out = np.zeros(count, dtype=bool)
        deadline = time.perf_counter() + opts.timeout * max(1, count)
        for attempt in range(opts.attempts):
            active = np.flatnonzero(~done)
            if active.size == 0:
                break
            for lo in range(0, active.size, _BLOCK):
                if time.perf_counter() > deadline:
                    timed_out[active[lo:]] = True  # this round never ran for them
                    break
                block = active[lo : lo + _BLOCK]
                t0 = time.perf_counter()
                lm_kernels.lm_batch_round(
                    block, attempt, starts, restarts, positions, rotations, pose, *geometry,
                    opts.position_tolerance, opts.orientation_tolerance, max_iter, *tuning,
                    q, best, codes, iterations, attempts, done,
                )  # fmt: skip
                times[block] += (time.perf_counter() - t0) / block.size
            if timed_out.any():
                break
            if progress is not None:
                progress(int(np.count_nonzero(done)))
        if progress is not None:
            progress(count)
        return self._recheck_batch(
            positions, tset.rotations, q, codes, iterations, attempts, timed_out, times, opts
        )

    def _recheck_batch(
        self,
        positions: FloatArray,
        rotations: FloatArray | None,
        q: FloatArray,
        codes: np.ndarray,
        iterations: np.ndarray,
        attempts: np.ndarray,
        timed_out: np.ndarray,
        times: FloatArray,
        opts: SolveOptions,
    ) -> BatchResult:
        """Success by Pinocchio FK and the limits, independent of the compiled kernels."""
        chain = self.chain
        count = q.shape[0]
        np.clip(q, chain.lower, chain.upper, out=q)
        model, data, tip = chain.model, chain.data, chain.tip_id
        pos_err = np.empty(count)
        ori_err = np.full(count, np.nan)
        for i in range(count):
            pin.forwardKinematics(model, data, q[i])
            placement = pin.updateFramePlacement(model, data, tip)
            d = positions[i] - placement.translation
            pos_err[i] = math.sqrt(float(d.dot(d)))
            if rotations is not None:
                ori_err[i] = float(np.linalg.norm(pin.log3(rotations[i] @ placement.rotation.T)))
        success = pos_err <= opts.position_tolerance
        if rotations is not None:
            success &= ori_err <= opts.orientation_tolerance
        status = np.empty(count, dtype=np.int64)
        for i in range(count):
            if success[i]:
                status[i] = STATUS_CODES[Status.CONVERGED]
            elif timed_out[i]:
                status[i] = STATUS_CODES[Status.TIMEOUT]
            elif codes[i] == kinematics.CONVERGED:
                status[i] = STATUS_CODES[Status.RECHECK_FAILED]
            else:
                status[i] = STATUS_CODES[_STATUS[int(codes[i])]]
        return BatchResult(
            q=q,
            success=success,
            status=status,
            iterations=iterations,
            attempts=np.maximum(attempts, 1),
            position_error=pos_err,
            orientation_error=ori_err,
            time_s=times,
            solver=self.name,
        )
