"""The loop shared by the paper's Jacobian baselines (pinv, transpose, dls).

Each iteration evaluates the error, stops on convergence or the wall-clock budget, asks
the method for a step from the (row-weighted) frame Jacobian of Pinocchio, caps the
step at ``max_step``, saturates the joints at their limits as the paper does, and ends
the attempt as stalled after ``stall_steps`` iterations without joint movement.
"""

from __future__ import annotations

from abc import abstractmethod
from typing import Any

import numpy as np

from hydrolek_ik.model import FloatArray
from hydrolek_ik.results import Status
from hydrolek_ik.solvers.base import Attempt, Problem, Solver, check_integer, check_positive

#: A joint move below this size [rad or m] counts as "no movement" for stall detection.
STILL_THRESHOLD = 1e-12


def jacobian_rows(problem: Problem, q: FloatArray) -> FloatArray:
    """Frame Jacobian of the tip for the problem's error dimension: ``(3, n)`` or ``(6, n)``."""
    jac = problem.kinematics.jacobian(q)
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


class JacobianStepSolver(Solver):
    """Base of methods that differ only in how a step follows from ``J`` and ``e``.

    The parameter dataclass of a subclass must have ``max_step`` [rad or m],
    ``orientation_weight`` [m/rad] and ``stall_steps`` fields.
    """

    def validate_params(self, params: Any) -> Any:
        for field in ("max_step", "orientation_weight"):
            setattr(params, field, check_positive(self.name, field, getattr(params, field)))
        params.stall_steps = check_integer(self.name, "stall_steps", params.stall_steps)
        return params

    @abstractmethod
    def step(self, jac: FloatArray, error: FloatArray) -> FloatArray:
        """Joint step ``(n,)`` from the weighted Jacobian ``(m, n)`` and error ``(m,)``.

        The returned array may be modified by the caller.
        """

    def _solve_once(self, problem: Problem, q: FloatArray) -> Attempt:
        p = self.params
        lower, upper = self.chain.lower, self.chain.upper
        weights = np.ones(problem.dim)
        weights[3:] = p.orientation_weight
        row_weights = weights[:, None]
        weighted_error = np.empty(problem.dim)
        still = 0
        for k in range(problem.max_iterations):
            e, pos_err, ori_err = problem.error(q)
            if problem.converged(pos_err, ori_err):
                return Attempt(Status.CONVERGED, k)
            if problem.timed_out():
                return Attempt(Status.TIMEOUT, k)
            jac = jacobian_rows(problem, q) * row_weights
            np.multiply(e, weights, out=weighted_error)
            dq = self.step(jac, weighted_error)
            largest = float(max(dq.max(), -dq.min()))
            if largest > p.max_step:
                dq *= p.max_step / largest
            moved = apply_step(q, dq, lower, upper)
            still = still + 1 if moved < STILL_THRESHOLD else 0
            if still >= p.stall_steps:
                return Attempt(Status.STALLED, k + 1)
        e, pos_err, ori_err = problem.error(q)
        if problem.converged(pos_err, ori_err):
            return Attempt(Status.CONVERGED, problem.max_iterations)
        return Attempt(Status.ITERATION_LIMIT, problem.max_iterations)
