"""Levenberg-Marquardt IK with error-adaptive damping and early restarts: the fast default.

Each iteration takes the step ``dq = J^T (J J^T + lambda I)^-1 e`` with the damping
``lambda = w_err * E + w_bias`` growing with the squared error ``E = 1/2 |e|^2`` (the
Sugihara (2011) choice: large steps far away stay damped, the last steps are nearly
Gauss-Newton), then saturates at the joint limits. An attempt that stops making
progress (error not reduced by ``progress_ratio`` over ``patience`` iterations) ends
early as ``STALLED``, so the seeded random restarts of :class:`~hydrolek_ik.solvers.base.Solver`
start sooner than an iteration limit would allow.

:meth:`LMSolver.solve_batch` solves many targets at once with the vectorised NumPy
kinematics of the chain (one array operation per iteration for all active targets),
for throughput on thousands of targets.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pinocchio as pin
from scipy.linalg.lapack import dposv as _dposv

from hydrolek_ik.exceptions import InvalidOption
from hydrolek_ik.model import FloatArray
from hydrolek_ik.results import STATUS_CODES, BatchResult, Status
from hydrolek_ik.solvers.base import Problem, SolveOptions, Solver, as_target_set


@dataclass
class LMParams:
    """Parameters of :class:`LMSolver`.

    Attributes:
        error_damping: ``w_err``: damping per unit of squared error [1/m^2 scaled].
        bias_damping: ``w_bias``: constant damping that keeps the step bounded at
            singularities [m^2].
        orientation_weight: Weight of orientation rows relative to position [m/rad].
        max_step: Largest joint change per iteration [rad or m].
        patience: Iterations allowed without enough progress before giving up.
        progress_ratio: Required error reduction factor over ``patience`` iterations.
        attempt_iterations: Iteration limit of one attempt when the options give none.
    """

    error_damping: float = 1.0
    bias_damping: float = 1e-6
    orientation_weight: float = 0.5
    max_step: float = 0.6
    patience: int = 8
    progress_ratio: float = 0.5
    attempt_iterations: int = 60


def _positive(name: str, value: object) -> None:
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float))
        or not math.isfinite(value)
        or value <= 0
    ):
        raise InvalidOption(f"lm: {name} must be a finite number > 0; got {value!r}")


class LMSolver(Solver):
    """Levenberg-Marquardt with adaptive damping, joint-limit saturation, early restarts."""

    name = "lm"
    description = "Levenberg-Marquardt, error-adaptive damping, early restarts; vectorised batches"
    Params = LMParams

    def validate_params(self, params: LMParams) -> LMParams:
        for field in ("error_damping", "bias_damping", "orientation_weight", "max_step"):
            _positive(field, getattr(params, field))
        for field in ("patience", "attempt_iterations"):
            value = getattr(params, field)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise InvalidOption(f"lm: {field} must be an integer >= 1; got {value!r}")
        if not 0 < params.progress_ratio < 1:
            raise InvalidOption(
                f"lm: progress_ratio must be in (0, 1); got {params.progress_ratio!r}"
            )
        return params

    @property
    def default_max_iterations(self) -> int:  # type: ignore[override]
        return int(self.params.attempt_iterations)

    def setup(self) -> None:
        self._eye3 = np.eye(3)
        self._eye6 = np.eye(6)

    def _solve_once(self, problem: Problem, q: FloatArray) -> tuple[Status, int]:
        p = self.params
        chain = self.chain
        model, data, tip = chain.model, chain.data, chain.tip_id
        lower, upper = chain.lower, chain.upper
        rotation = problem.rotation
        pose = rotation is not None
        eye = self._eye6 if pose else self._eye3
        e = np.empty(6 if pose else 3)
        q_new = np.empty_like(q)
        w = p.orientation_weight
        target = problem.position
        tol_p, tol_r = problem.position_tolerance, problem.orientation_tolerance
        deadline = problem.deadline
        checkpoint = math.inf
        since = 0
        local = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        trace = problem.trace
        clock = time.perf_counter
        for k in range(problem.max_iterations):
            jac = pin.computeFrameJacobian(model, data, q, tip, local)  # also updates oMf[tip]
            placement = data.oMf[tip]
            e[:3] = target - placement.translation
            pos_err = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
            ori_err = 0.0
            if pose:
                e[3:] = pin.log3(rotation @ placement.rotation.T)
                ori_err = math.sqrt(e[3] * e[3] + e[4] * e[4] + e[5] * e[5])
                e[3:] *= w
                jac[3:] *= w
            else:
                jac = jac[:3]
            if trace is not None:
                trace.append((pos_err, ori_err if pose else math.nan))
            if pos_err <= tol_p and (not pose or ori_err <= tol_r):
                return Status.CONVERGED, k
            if clock() > deadline:
                return Status.TIMEOUT, k
            err = pos_err + ori_err * w
            if err < checkpoint * p.progress_ratio:
                checkpoint, since = err, 0
            else:
                since += 1
                if since >= p.patience:
                    return Status.STALLED, k
            damping = p.error_damping * 0.5 * float(e.dot(e)) + p.bias_damping
            dq = jac.T @ _spd_solve(jac @ jac.T + damping * eye, e)
            largest = max(dq.max(), -dq.min())
            if largest > p.max_step:
                dq *= p.max_step / largest
            np.add(q, dq, out=q_new)
            np.maximum(q_new, lower, out=q_new)
            np.minimum(q_new, upper, out=q_new)
            if (q_new != q + dq).any():
                # Joints at a limit that the step pushes outwards cannot move: drop their
                # columns and re-solve, so the other joints take up the motion.
                blocked = ((q <= lower) & (dq < 0)) | ((q >= upper) & (dq > 0))
                if blocked.any():
                    jac[:, blocked] = 0.0  # jac is a fresh array from Pinocchio
                    dq = jac.T @ _spd_solve(jac @ jac.T + damping * eye, e)
                    largest = max(dq.max(), -dq.min())
                    if largest > p.max_step:
                        dq *= p.max_step / largest
                    np.add(q, dq, out=q_new)
                    np.maximum(q_new, lower, out=q_new)
                    np.minimum(q_new, upper, out=q_new)
            q[:] = q_new
        return Status.ITERATION_LIMIT, problem.max_iterations

    # ------------------------------------------------------------------ vectorised batches
    def solve_batch(
        self,
        targets: object,
        q0: npt.ArrayLike | None = None,
        options: SolveOptions | None = None,
        progress: Callable[[int], None] | None = None,
    ) -> BatchResult:
        """Solve many targets at once, vectorised over targets.

        Same contract as :meth:`Solver.solve_batch` (and the same success rule: every
        answer is re-checked with Pinocchio FK and the joint limits); attempts of all
        targets advance together, one NumPy array operation per iteration. Times per
        target are the batch wall time divided by ``N``. Traces are not recorded.
        """
        tset = as_target_set(targets)  # type: ignore[arg-type]
        opts = options if options is not None else SolveOptions()
        if not isinstance(opts, SolveOptions):
            raise InvalidOption(f"options must be SolveOptions; got {type(opts).__name__}")
        t0 = time.perf_counter()
        deadline = t0 + opts.timeout * max(1, len(tset))
        starts = self._batch_starts(len(tset), q0)
        out = _BatchLM(self, tset.positions, tset.rotations, opts, deadline).run(starts)
        q, iterations, attempts, timed_out = out
        result = self._recheck_batch(tset, q, iterations, attempts, timed_out, opts)
        result.time_s[:] = (time.perf_counter() - t0) / max(1, len(tset))
        if progress is not None:
            progress(len(tset))
        return result

    def _recheck_batch(
        self,
        tset: object,
        q: FloatArray,
        iterations: np.ndarray,
        attempts: np.ndarray,
        timed_out: np.ndarray,
        opts: SolveOptions,
    ) -> BatchResult:
        from hydrolek_ik.targets import TargetSet

        if not isinstance(tset, TargetSet):
            raise TypeError("internal: expected a TargetSet")
        chain = self.chain
        count = len(tset)
        np.clip(q, chain.lower, chain.upper, out=q)
        # Re-check with Pinocchio, independently of the NumPy kinematics the batch used.
        model, data, tip = chain.model, chain.data, chain.tip_id
        reached = np.empty((count, 3))
        rotations = np.empty((count, 3, 3)) if tset.rotations is not None else None
        for i in range(count):
            pin.forwardKinematics(model, data, q[i])
            placement = pin.updateFramePlacement(model, data, tip)
            reached[i] = placement.translation
            if rotations is not None:
                rotations[i] = placement.rotation
        pos_err = np.linalg.norm(tset.positions - reached, axis=1)
        success = pos_err <= opts.position_tolerance
        ori_err = np.full(count, np.nan)
        if rotations is not None and tset.rotations is not None:
            rel = np.einsum("nij,nkj->nik", tset.rotations, rotations)
            ori_err = np.linalg.norm(_log3_batch(rel), axis=1)
            success &= ori_err <= opts.orientation_tolerance
        status = np.where(
            success,
            STATUS_CODES[Status.CONVERGED],
            np.where(timed_out, STATUS_CODES[Status.TIMEOUT], STATUS_CODES[Status.STALLED]),
        ).astype(np.int64)
        return BatchResult(
            q=q,
            success=success,
            status=status,
            iterations=iterations,
            attempts=attempts,
            position_error=pos_err,
            orientation_error=ori_err,
            time_s=np.zeros(count),
            solver=self.name,
        )


class _BatchLM:
    """State of a vectorised LM run over ``N`` targets (internal to :class:`LMSolver`)."""

    def __init__(
        self,
        solver: LMSolver,
        positions: FloatArray,
        rotations: FloatArray | None,
        opts: SolveOptions,
        deadline: float,
    ) -> None:
        self.solver = solver
        self.chain = solver.chain
        self.positions = positions
        self.rotations = rotations
        self.opts = opts
        self.deadline = deadline
        self.max_iter = opts.max_iterations or solver.params.attempt_iterations

    def run(self, starts: FloatArray) -> tuple[FloatArray, np.ndarray, np.ndarray, np.ndarray]:
        p = self.solver.params
        chain = self.chain
        count = starts.shape[0]
        pose = self.rotations is not None
        dim = 6 if pose else 3
        w = p.orientation_weight
        q = starts.copy()
        best_q = q.copy()
        best_err = np.full(count, np.inf)
        iterations = np.zeros(count, dtype=np.int64)
        attempts = np.ones(count, dtype=np.int64)
        attempt_iter = np.zeros(count, dtype=np.int64)
        checkpoint = np.full(count, np.inf)
        attempt_best = np.full(count, np.inf)
        since = np.zeros(count, dtype=np.int64)
        done = np.zeros(count, dtype=bool)
        timed_out = np.zeros(count, dtype=bool)
        rng = np.random.default_rng(self.opts.seed)
        eye = np.eye(dim)
        tol_p, tol_r = self.opts.position_tolerance, self.opts.orientation_tolerance
        while True:
            active = np.flatnonzero(~done)
            if active.size == 0:
                break
            if time.perf_counter() > self.deadline:
                timed_out[active] = True
                break
            qa = q[active]
            poses, jac = chain.fk_jacobian_batch(qa)
            e = np.empty((active.size, dim))
            e[:, :3] = self.positions[active] - poses[:, :3, 3]
            pos_err = np.linalg.norm(e[:, :3], axis=1)
            ori_err = np.zeros(active.size)
            if pose:
                rel = np.einsum("nij,nkj->nik", self.rotations[active], poses[:, :3, :3])  # type: ignore[index]
                e[:, 3:] = _log3_batch(rel) * w
                ori_err = np.linalg.norm(e[:, 3:], axis=1) / w
                jac[:, 3:, :] *= w
                jac_t = jac
            else:
                jac_t = jac[:, :3, :]
            err = pos_err + ori_err * w
            improved = err < best_err[active]
            best_err[active] = np.where(improved, err, best_err[active])
            best_q[active[improved]] = qa[improved]
            converged = (pos_err <= tol_p) & ((ori_err <= tol_r) if pose else True)
            done[active[converged]] = True
            best_q[active[converged]] = qa[converged]
            # progress bookkeeping per attempt
            ab = np.minimum(attempt_best[active], err)
            attempt_best[active] = ab
            progressed = ab < checkpoint[active] * p.progress_ratio
            checkpoint[active] = np.where(progressed, ab, checkpoint[active])
            since[active] = np.where(progressed, 0, since[active] + 1)
            exhausted = (since[active] >= p.patience) | (attempt_iter[active] >= self.max_iter)
            restart = active[exhausted & ~converged]
            if restart.size:
                out_of_attempts = attempts[restart] >= self.opts.attempts
                done[restart[out_of_attempts]] = True
                again = restart[~out_of_attempts]
                if again.size:
                    q[again] = chain.random_configurations(again.size, rng)
                    attempts[again] += 1
                    attempt_iter[again] = 0
                    checkpoint[again] = np.inf
                    attempt_best[again] = np.inf
                    since[again] = 0
            step = ~converged & ~exhausted
            if not np.any(step):
                continue
            idx = active[step]
            js = jac_t[step]
            es = e[step]
            damping = p.error_damping * 0.5 * (es * es).sum(axis=1) + p.bias_damping
            lhs = js @ js.transpose(0, 2, 1) + damping[:, None, None] * eye
            y = np.linalg.solve(lhs, es[:, :, None])[:, :, 0]
            dq = (y[:, None, :] @ js)[:, 0, :]
            qs = q[idx]
            blocked = ((qs <= chain.lower) & (dq < 0)) | ((qs >= chain.upper) & (dq > 0))
            rows = np.flatnonzero(blocked.any(axis=1))
            if rows.size:  # re-solve without the joints a limit blocks (see _solve_once)
                jb = js[rows] * ~blocked[rows][:, None, :]
                lhs_b = jb @ jb.transpose(0, 2, 1) + damping[rows, None, None] * eye
                yb = np.linalg.solve(lhs_b, es[rows][:, :, None])[:, :, 0]
                dq[rows] = (yb[:, None, :] @ jb)[:, 0, :]
            largest = np.abs(dq).max(axis=1)
            scale = np.where(largest > p.max_step, p.max_step / np.maximum(largest, 1e-300), 1.0)
            q[idx] = np.clip(qs + dq * scale[:, None], chain.lower, chain.upper)
            iterations[idx] += 1
            attempt_iter[idx] += 1
        return best_q, iterations, attempts, timed_out


def _spd_solve(matrix: FloatArray, rhs: FloatArray) -> FloatArray:
    """Solve ``matrix x = rhs`` for a symmetric positive-definite matrix (LAPACK ``posv``).

    About 4x less overhead than ``numpy.linalg.solve`` on the 3x3 and 6x6 systems here;
    falls back to it should the Cholesky factorisation fail (loss of definiteness).
    """
    _, x, info = _dposv(matrix, rhs)
    if info != 0:
        return np.asarray(np.linalg.solve(matrix, rhs), dtype=float)
    return np.asarray(x, dtype=float)


def _log3_batch(rot: FloatArray) -> FloatArray:
    """Rotation vectors of rotation matrices ``(N, 3, 3)`` -> ``(N, 3)`` [rad]."""
    cos = np.clip((np.trace(rot, axis1=1, axis2=2) - 1.0) * 0.5, -1.0, 1.0)
    angle = np.arccos(cos)
    vee = np.stack(
        [rot[:, 2, 1] - rot[:, 1, 2], rot[:, 0, 2] - rot[:, 2, 0], rot[:, 1, 0] - rot[:, 0, 1]],
        axis=1,
    )
    sin = np.sin(angle)
    small = sin < 1e-6
    factor = np.where(small, 0.5 + angle**2 / 12.0, angle / (2.0 * np.where(small, 1.0, sin)))
    out = vee * factor[:, None]
    near_pi = small & (cos < 0)
    for i in np.flatnonzero(near_pi):  # rare: fall back to Pinocchio's exact log near pi
        out[i] = pin.log3(rot[i])
    return out
