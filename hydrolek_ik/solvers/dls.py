"""Damped least squares (Levenberg-Marquardt style) IK on Pinocchio's frame Jacobian.

Each iteration solves ``(J J^T + lambda^2 I) y = e`` and steps ``dq = J^T y``, then
saturates the joints at their limits (as the paper does for every method).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from hydrolek_ik.model import FloatArray
from hydrolek_ik.results import Status
from hydrolek_ik.solvers.base import Problem, Solver, check_integer, check_positive


@dataclass
class DLSParams:
    """Parameters of :class:`DLSSolver`.

    Attributes:
        damping: Damping ``lambda`` [m for position rows; the same number is used for the
            rad rows of pose targets]. Larger is more robust near singularities, slower.
        max_step: Largest joint change per iteration [rad or m] (the step is scaled down
            uniformly when exceeded).
        orientation_weight: Weight of the orientation rows relative to position [m/rad].
        stall_steps: Consecutive iterations with a joint change below ``1e-12`` after
            saturation that count as a stall.
    """

    damping: float = 0.02
    max_step: float = 0.5
    orientation_weight: float = 0.5
    stall_steps: int = 3


def jacobian_rows(problem: Problem, q: FloatArray) -> FloatArray:
    """Frame Jacobian of the tip for the problem's error dimension: ``(3, n)`` or ``(6, n)``."""
    chain = problem.chain
    jac = pin.computeFrameJacobian(
        chain.model, chain.data, q, chain.tip_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    )
    return jac[:3] if problem.dim == 3 else jac


def apply_step(q: FloatArray, dq: FloatArray, lower: FloatArray, upper: FloatArray) -> float:
    """``q += dq`` then clip to the limits, in place; returns the size of the actual move.

    ``dq`` is overwritten with the move actually made (after saturation).
    """
    np.add(q, dq, out=dq)
    np.maximum(dq, lower, out=dq)
    np.minimum(dq, upper, out=dq)
    dq -= q
    q += dq
    return float(max(dq.max(), -dq.min()))


class DLSSolver(Solver):
    """Damped least squares on Pinocchio's Jacobian, saturating at the joint limits."""

    name = "dls"
    description = "damped least squares on Pinocchio's frame Jacobian, joint-limit saturation"
    Params = DLSParams
    default_max_iterations = 500

    def validate_params(self, params: DLSParams) -> DLSParams:
        for field in ("damping", "max_step", "orientation_weight"):
            setattr(params, field, check_positive(self.name, field, getattr(params, field)))
        params.stall_steps = check_integer(self.name, "stall_steps", params.stall_steps)
        return params

    def _solve_once(self, problem: Problem, q: FloatArray) -> tuple[Status, int]:
        p = self.params
        lower, upper = self.chain.lower, self.chain.upper
        dim = problem.dim
        weights = np.ones(dim)
        if dim == 6:
            weights[3:] = p.orientation_weight
        damping_eye = (p.damping**2) * np.eye(dim)
        still = 0
        for k in range(problem.max_iterations):
            e, pos_err, ori_err = problem.error(q)
            if problem.converged(pos_err, ori_err):
                return Status.CONVERGED, k
            if problem.timed_out():
                return Status.TIMEOUT, k
            jac = jacobian_rows(problem, q) * weights[:, None]
            y = np.linalg.solve(jac @ jac.T + damping_eye, e * weights)
            dq = jac.T @ y
            largest = float(np.abs(dq).max())
            if largest > p.max_step:
                dq *= p.max_step / largest
            moved = apply_step(q, dq, lower, upper)
            still = still + 1 if moved < 1e-12 else 0
            if still >= p.stall_steps:
                return Status.STALLED, k + 1
        e, pos_err, ori_err = problem.error(q)
        if problem.converged(pos_err, ori_err):
            return Status.CONVERGED, problem.max_iterations
        return Status.ITERATION_LIMIT, problem.max_iterations
