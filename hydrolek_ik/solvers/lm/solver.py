"""Levenberg-Marquardt IK with error-adaptive damping and early restarts: the fast default.

Each iteration takes the step ``dq = J^T (J J^T + lambda I)^-1 e`` with the damping
``lambda = w_err * E + w_bias`` growing with the squared error ``E = 1/2 |e|^2`` (the
Sugihara (2011) choice: large steps far away stay damped, the last steps are nearly
Gauss-Newton), then saturates at the joint limits (or the problem's joint box); joints
that a limit blocks are dropped from the step and the step is re-solved, so the others
take up the motion. The step weighs the joints, ``dq = W J^T (J W J^T + lambda I)^-1 e``
(:func:`~hydrolek_ik.solvers.lm.kernels._joint_weights`): each column of ``J`` is scaled
by ``(mean |J_k|^2 / |J_j|^2)^joint_scaling`` (a joint-space damping between
Levenberg's and Marquardt's, scale-free), so a joint that moves the tip little still
takes its share of a large step (the first joint turning the arm toward a target behind
it, instead of the longest lever leaning back into a limit); and a joint whose descent
direction points toward its nearer limit is damped by a weight that falls to 0 at the
limit (the weighted least norm of Chan and Dubey, 1995), at full strength while the
error exceeds ``limit_weight_reach`` of the chain's reach, fading closer to the target.
An attempt that stops making progress (the error neither shrunk by ``progress_ratio``
nor fallen by ``progress_reach`` of the chain's reach within ``patience`` iterations)
ends early as ``STALLED``, so the seeded random restarts of
:class:`~hydrolek_ik.solvers.base.Solver` start sooner than an iteration limit would; a
slow but steady approach from far away (the first steps out of a singular start) is not
a stall. Unless the goal is a full pose, a stall with iterations to spare is not the end of
the attempt but an *escape* from a local minimum (the joint-limited arm leaning into its
limits): the attempt goes on from a configuration drawn around the mid-range by a
generator seeded from the target and the iteration of the stall (deterministic), within
the same iteration budget; its iterations count as the attempt's (``Result.attempts``
stays 1). Within a problem's own joint box (tracking) there is no escape.

The attempt runs in compiled code (Numba: :mod:`hydrolek_ik.solvers.lm.kernels` on the
shared kernel of :mod:`hydrolek_ik.kernels.kinematics`) on the chain's joint geometry;
answers are re-checked with Pinocchio like every solver's. As a
:class:`~hydrolek_ik.solvers.compiled.CompiledSolver`, its batches run in parallel threads,
and the same attempt as a numpy loop is its reference (``solve_reference``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from hydrolek_ik.exceptions import InvalidOption
from hydrolek_ik.kernels import kinematics
from hydrolek_ik.kernels.batch_rounds import geometry_arrays, packed_geometry
from hydrolek_ik.model import FloatArray
from hydrolek_ik.results import Status
from hydrolek_ik.solvers.base import (
    Attempt,
    Problem,
    SolveOptions,
    check_integer,
    check_nonnegative,
    check_positive,
)
from hydrolek_ik.solvers.clearance import clear_attempt
from hydrolek_ik.solvers.compiled import BatchRound, CompiledSolver, kernel_status
from hydrolek_ik.solvers.joint_box import box_packed, kernel_array
from hydrolek_ik.solvers.lm import kernels as lm_kernels
from hydrolek_ik.targets import TargetSet

#: Iterations per kernel call: the wall-clock budget is checked between chunks.
_CHUNK = 256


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
        progress_ratio: Error reduction factor that counts as progress within
            ``patience`` iterations.
        progress_reach: Error decrease that also counts as progress, as a fraction of the
            chain's reach (:attr:`~hydrolek_ik.model.Chain.reach`): far from the target,
            where a singular start or a long way round makes the first steps slow, a
            steady approach is not a stall. 0: no such rule.
        limit_weight: Damping of the motion of joints toward their nearer limit
            (weighted least norm, see :func:`~hydrolek_ik.solvers.lm.kernels._joint_weights`)
            [rad, m for prismatic joints]; 0 turns it off.
        limit_weight_reach: Error below which ``limit_weight`` fades in proportion to
            the error, as a fraction of the chain's reach: it keeps the large first
            steps off the limits; close to the target (which may lie next to a limit)
            the plain step converges in fewer iterations. 0: no fading.
        joint_scaling: Exponent ``p`` of the joint-space damping ``diag(|J_j|^2p)`` (0:
            Levenberg's identity, 1: Marquardt's ``diag(J^T J)``), dimensionless.
            Neither weighting applies within a problem's own joint box (tracking: a
            warm start next to the answer), only at the chain's limits.
        escape: Half-width of the escape from a stall, as a fraction of each joint's
            range: a stalled attempt on a position, axis or bounded goal with more than
            ``patience`` iterations left goes on from ``mid + escape * span * (2 u - 1)``,
            ``u`` uniform in [0, 1) per joint, seeded from the target position and the
            iteration of the stall (:func:`~hydrolek_ik.solvers.lm.kernels._escape`).
            Dimensionless, in [0, 0.5]; 0: no escape (a stall ends the attempt).
        attempt_iterations: Iteration limit of one attempt when the options give none
            (the escapes included).
    """

    error_damping: float = 1.0
    pose_error_damping: float = 0.1
    bias_damping: float = 1e-6
    orientation_weight: float = 0.25
    max_step: float = 0.6
    patience: int = 8
    progress_ratio: float = 0.5
    progress_reach: float = 0.01
    limit_weight: float = 3.0
    limit_weight_reach: float = 0.5
    joint_scaling: float = 0.5
    escape: float = 0.25
    attempt_iterations: int = 100


class LMSolver(CompiledSolver):
    """Levenberg-Marquardt with adaptive damping, limit-aware steps, early restarts."""

    name = "lm"
    description = (
        "Levenberg-Marquardt, adaptive damping, limit-aware steps; compiled; parallel batches"
    )
    Params = LMParams
    batch_compile_cost = 2.0
    extra_goal_kinds = frozenset({"axis", "bounded"})

    def validate_params(self, params: LMParams) -> LMParams:
        fields = ("error_damping", "pose_error_damping", "bias_damping", "orientation_weight")
        for field in (*fields, "max_step"):
            setattr(params, field, check_positive(self.name, field, getattr(params, field)))
        for field in ("patience", "attempt_iterations"):
            setattr(params, field, check_integer(self.name, field, getattr(params, field)))
        nonnegative = ("progress_reach", "limit_weight", "limit_weight_reach", "joint_scaling")
        for field in (*nonnegative, "escape"):
            setattr(params, field, check_nonnegative(self.name, field, getattr(params, field)))
        if params.escape > 0.5:  # mid +- 0.5 span: the escape stays within the limits
            raise InvalidOption(f"lm: escape must be in [0, 0.5]; got {params.escape!r}")
        if not 0 < params.progress_ratio < 1:
            raise InvalidOption(
                f"lm: progress_ratio must be in (0, 1); got {params.progress_ratio!r}"
            )
        return params

    @property
    def default_max_iterations(self) -> int:  # type: ignore[override]
        return int(self.params.attempt_iterations)

    def setup(self) -> None:
        self._geometry = geometry_arrays(kinematics.ChainGeometry(self.chain))
        self._packed = packed_geometry(self._geometry)
        self._no_rotation = np.eye(3)
        self._no_trace = np.empty((0, 2))
        self._tuning = {pose: self._kernel_tuning(pose) for pose in (False, True)}
        # Within a problem's own joint box (tracking) the box is a step bound, not a limit
        # to keep away from, and the start is next to the answer: the plain step there.
        # No escape either: a tracked waypoint stays next to the last one.
        self._box_tuning = {
            pose: (*t[:7], 0.0, 0.0, 0.0, 0.0, 0, 0, 0.0) for pose, t in self._tuning.items()
        }

    def _warm_up_attempt(self) -> None:
        lm_kernels.lm_attempt(
            self.chain.mid_configuration.copy(), np.zeros(3), self._no_rotation, False,
            self._packed, 1e-3, 1e-3, 1, self._tuning[False], self._no_trace, np.inf, 0,
            (0, np.zeros(6)),
        )  # fmt: skip

    def _kernel_tuning(
        self, pose: bool
    ) -> tuple[
        float, float, float, float, int, float, float, float, float, float, float, int, int, float
    ]:
        """``(w_ori, w_err, bias, max_step, patience, progress_ratio, progress_step,
        limit_weight, joint_scaling, fade, escape, offset, limit, radius)`` of the kernels
        (``progress_step``, ``fade`` and ``radius`` in metres; ``offset`` 0 and ``limit``
        0: one call is the whole attempt)."""
        p = self.params
        w_err = p.pose_error_damping if pose else p.error_damping
        return (
            float(p.orientation_weight), float(w_err), float(p.bias_damping),
            float(p.max_step), int(p.patience), float(p.progress_ratio),
            self._progress_step(), float(p.limit_weight), float(p.joint_scaling),
            self._limit_fade(), float(p.escape), 0, 0, self._radius(),
        )  # fmt: skip

    def _radius(self) -> float:
        """An upper bound of the tip's distance from the base [m]: the joints' offsets, the
        tip's and the prismatic joints' strokes added up (no escape beyond it)."""
        _, trans, _, revolute, _, tip_trans, lower, upper = self._geometry
        strokes = np.maximum(np.abs(lower), np.abs(upper))[revolute == 0.0]
        return float(
            np.linalg.norm(trans, axis=-1).sum() + np.linalg.norm(tip_trans) + strokes.sum()
        )

    def _progress_step(self) -> float:
        """The error decrease that counts as progress [m]: ``progress_reach`` of the reach."""
        return float(self.params.progress_reach) * float(self.chain.reach)

    def _limit_fade(self) -> float:
        """The error below which the limit weight fades [m]: ``limit_weight_reach`` of the
        reach."""
        return float(self.params.limit_weight_reach) * float(self.chain.reach)

    def _solve_once(self, problem: Problem, q: FloatArray) -> Attempt:
        """The compiled attempt; with a collision checker, a colliding answer is steered clear.

        When the compiled attempt reaches the target in a configuration that collides,
        :func:`~hydrolek_ik.solvers.clearance.clear_attempt` continues from it with
        clearance-constrained steps (a velocity damper on the checker's distances), so
        that targets next to obstacles are solved without many restarts.
        """
        outcome = self._kernel_attempt(problem, q)
        checker = self.collision
        if checker is None or outcome.status is not Status.CONVERGED:
            return outcome
        if not checker.check(q).in_collision:
            return outcome
        if problem.kind not in ("position", "pose"):  # the steering knows those two errors
            return Attempt(Status.IN_COLLISION, outcome.iterations)
        steered = clear_attempt(problem, q, checker)
        return Attempt(steered.status, outcome.iterations + steered.iterations, steered.extras)

    def _kernel_attempt(self, problem: Problem, q: FloatArray) -> Attempt:
        return Attempt(*self._lean_attempt(problem, q))

    def _lean_attempt(self, problem: Problem, q: FloatArray) -> tuple[Status, int]:
        """The compiled attempt as ``(status, iterations)`` (``lm`` has no extras)."""
        pose = problem.dim == 6
        target_rot, goal = problem.kernel_rotation, problem.goal
        packed = box_packed(self._packed, problem)
        tuning = self._box_tuning[pose] if problem.bounded else self._tuning[pose]
        if problem.trace is None and problem.max_iterations <= _CHUNK:  # one call: the usual case
            code, iterations, _, _ = lm_kernels.lm_attempt(
                q, problem.position, target_rot, pose, packed,
                problem.position_tolerance, problem.orientation_tolerance,
                problem.max_iterations, tuning, self._no_trace, math.inf, 0, goal,
            )  # fmt: skip
            return kernel_status(code), iterations
        done, checkpoint, since = 0, math.inf, 0
        while True:
            chunk = min(_CHUNK, problem.max_iterations - done)
            part = (*tuning[:11], done, problem.max_iterations, tuning[13])  # escapes' view
            trace = np.empty((chunk, 2)) if problem.trace is not None else self._no_trace
            code, iterations, checkpoint, since = lm_kernels.lm_attempt(
                q, problem.position, target_rot, pose, packed,
                problem.position_tolerance, problem.orientation_tolerance, chunk,
                part, trace, checkpoint, since, goal,
            )  # fmt: skip
            if problem.trace is not None:
                rows = min(iterations + 1, chunk)
                problem.trace.extend((float(a), float(b)) for a, b in trace[:rows])
            done += iterations
            status = kernel_status(code)
            if status is not Status.ITERATION_LIMIT or done >= problem.max_iterations:
                return status, done
            if problem.timed_out():
                return Status.TIMEOUT, done

    def _reference_attempt(self, problem: Problem, q: FloatArray) -> Attempt:
        """The compiled attempt as a numpy loop (for tests and speed comparisons)."""
        if problem.kind not in ("position", "pose"):
            raise InvalidOption(
                f"lm's Python reference solves position and pose goals, not {problem.kind} "
                f"goals (the compiled lm solves them)"
            )
        p = self.params
        lower, upper = problem.lower, problem.upper
        w_err = p.error_damping if problem.rotation is None else p.pose_error_damping
        limit_weight = 0.0 if problem.bounded else p.limit_weight
        scaling = 0.0 if problem.bounded else p.joint_scaling
        tx, ty, tz = (float(v) for v in problem.position)
        escapes = p.escape > 0.0 and problem.rotation is None and not problem.bounded
        escapes = escapes and math.sqrt(tx * tx + ty * ty + tz * tz) <= self._radius()
        progress_step, fade = self._progress_step(), self._limit_fade()
        weights = np.ones(problem.dim)
        weights[3:] = p.orientation_weight
        checkpoint, since = math.inf, 0
        for k in range(problem.max_iterations):
            e, pos_err, ori_err = problem.error(q)
            if not (math.isfinite(pos_err) and math.isfinite(ori_err)):
                return Attempt(Status.NUMERICAL_ERROR, k)
            if problem.converged(pos_err, ori_err):
                return Attempt(Status.CONVERGED, k)
            if problem.timed_out():
                return Attempt(Status.TIMEOUT, k)
            err = pos_err + ori_err * p.orientation_weight
            if err < checkpoint * p.progress_ratio or (
                progress_step > 0.0 and err < checkpoint - progress_step
            ):
                checkpoint, since = err, 0
            else:
                since += 1
                if since >= p.patience:
                    if not (escapes and k + p.patience < problem.max_iterations):
                        return Attempt(Status.STALLED, k)
                    lm_kernels._escape(q, problem.position, lower, upper, float(p.escape), k)
                    checkpoint, since = math.inf, 0
                    continue
            jac = problem.kinematics.jacobian(q)[: problem.dim] * weights[:, None]
            ew = e * weights
            damping = w_err * 0.5 * float(ew @ ew) + p.bias_damping
            near = limit_weight if fade <= 0.0 else limit_weight * min(1.0, err / fade)
            w = _joint_weights(q, jac, ew, lower, upper, near, scaling)
            try:
                dq = _damped_step(jac, ew, damping, w)
                q_new, clipped = _cap_and_clip(q, dq, lower, upper, p.max_step)
                blocked = ((q <= lower) & (dq < 0.0)) | ((q >= upper) & (dq > 0.0))
                if clipped and blocked.any():
                    jac[:, blocked] = 0.0
                    dq = _damped_step(jac, ew, damping, w)
                    q_new, _ = _cap_and_clip(q, dq, lower, upper, p.max_step)
            except np.linalg.LinAlgError:
                return Attempt(Status.NUMERICAL_ERROR, k)
            q[:] = q_new
        return Attempt(Status.ITERATION_LIMIT, problem.max_iterations)

    def track_waypoints(
        self,
        targets: TargetSet,
        start: FloatArray,
        bounds: FloatArray,
        horizons: npt.NDArray[np.int64],
        options: SolveOptions,
    ) -> tuple[FloatArray, npt.NDArray[np.int64], FloatArray] | None:
        """Bounded tracking in one compiled loop (:mod:`hydrolek_ik.solvers.lm.tracking_kernel`).

        The same attempt per waypoint as a bounded :meth:`solve` (one start, no trace).
        With a collision checker, restarts or a trace, None: the generic loop then runs.
        Per-waypoint seconds come from the kernel's tick counter (the wall time shared
        equally if the counter is unusable); the re-check is the caller's.
        """
        if self.collision is not None or options.attempts != 1 or options.record_trace:
            return None
        from hydrolek_ik.solvers.lm.tracking_kernel import lm_track

        count, n = len(targets), self.chain.n
        pose = targets.rotations is not None
        rotations = (
            np.ascontiguousarray(targets.rotations, dtype=np.float64)
            if targets.rotations is not None
            else np.broadcast_to(self._no_rotation, (count, 3, 3)).copy()
        )
        out_q = np.empty((count, n))
        codes = np.zeros(count, dtype=np.int64)
        iterations = np.zeros(count, dtype=np.int64)
        ticks = np.zeros(count, dtype=np.int64)
        clock = kinematics.TickClock()
        lm_track(
            kernel_array(start), np.ascontiguousarray(targets.positions, dtype=np.float64),
            rotations, pose, self._geometry, kernel_array(bounds),
            np.ascontiguousarray(horizons, dtype=np.int64),
            float(options.position_tolerance), float(options.orientation_tolerance),
            int(options.max_iterations or self.default_max_iterations), self._box_tuning[pose],
            out_q, codes, iterations, ticks,
        )  # fmt: skip
        clock.stop()
        if clock.usable:
            seconds = clock.seconds(ticks.astype(np.float64))
        else:
            seconds = np.full(count, clock.elapsed / max(1, count - 1))
        seconds[0] = 0.0
        return out_q, iterations, seconds

    def _round_kernel(self) -> Callable[..., None]:
        return lm_kernels.lm_chunk  # type: ignore[no-any-return]

    def _round_method(self, r: BatchRound) -> tuple[object, ...]:
        return self._tuning[r.pose], np.int64(r.mode), r.bounds

    def _round_scratch(self, method: tuple[object, ...]) -> tuple[object, ...]:
        return lm_kernels.lm_round_scratch(self.chain.n)  # type: ignore[no-any-return]


def _damped_step(jac: FloatArray, e: FloatArray, damping: float, w: FloatArray) -> FloatArray:
    """``W J^T (J W J^T + damping I)^-1 e``, ``W = diag(w)`` (numpy)."""
    lhs = (jac * w) @ jac.T
    lhs[np.diag_indices_from(lhs)] += damping
    return np.asarray(w * (jac.T @ np.linalg.solve(lhs, e)), dtype=np.float64)


def _joint_weights(
    q: FloatArray,
    jac: FloatArray,
    e: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
    limit_weight: float,
    scaling: float,
) -> FloatArray:
    """The joint weights of :func:`~hydrolek_ik.solvers.lm.kernels._joint_weights` (numpy)."""
    n = q.shape[0]
    w = np.ones(n)
    if scaling > 0.0:
        c = np.sum(jac * jac, axis=0)  # row by row, as the kernel's loop
        mean = 0.0
        for value in c:  # in order (numpy's sum pairs terms from 8 on)
            mean += float(value)
        mean /= n
        if mean > 0.0:
            ratio = mean / np.maximum(c, 1e-6 * mean)
            w = np.sqrt(ratio) if scaling == 0.5 else ratio**scaling
    if limit_weight <= 0.0:
        return w
    span = upper - lower
    side = 2.0 * q - upper - lower
    toward = (span > 0.0) & (side != 0.0) & ((jac.T @ e) * side > 0.0)
    dd = ((upper - q) * (q - lower)) ** 2
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        damped = w * (1.0 / (1.0 + limit_weight * span * span * np.abs(side) / (4.0 * dd)))
    w[toward] = np.where(dd[toward] <= 0.0, 0.0, damped[toward])
    return w


def _cap_and_clip(
    q: FloatArray, dq: FloatArray, lower: FloatArray, upper: FloatArray, max_step: float
) -> tuple[FloatArray, bool]:
    """Scale ``dq`` (in place) to ``max_step``; ``(clip(q + dq), whether a limit clipped)``."""
    largest = float(np.abs(dq).max())
    if largest > max_step:
        dq *= max_step / largest
    moved = q + dq
    clipped = bool(np.any(moved < lower) or np.any(moved > upper))
    return np.minimum(np.maximum(moved, lower), upper), clipped
