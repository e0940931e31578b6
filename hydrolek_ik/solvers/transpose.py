"""Jacobian transpose IK (the paper's eqs. 11 and 12).

Each iteration steps ``dq = alpha J^T e`` with the step length of eq. (12),
``alpha = (|J^T e| / |J J^T e|)^2``, which is the exact minimiser of the linearised
error along the gradient direction ``J^T e``. The joints then saturate at their limits.

Section 6.4's singular case is guarded: when ``J^T e = 0`` (the error is orthogonal to
every column of the Jacobian, e.g. a straight planar arm asked to shorten) eq. (12) is
0/0. No step is taken, and after ``stall_steps`` such iterations the attempt ends as
stalled instead of producing NaN.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hydrolek_ik.exceptions import InvalidOption
from hydrolek_ik.model import FloatArray
from hydrolek_ik.results import Status
from hydrolek_ik.solvers.base import (
    Problem,
    Solver,
    check_integer,
    check_positive,
)
from hydrolek_ik.solvers.dls import apply_step, jacobian_rows

#: A joint move below this size [rad or m] counts as "no movement" for stall detection.
STILL_THRESHOLD = 1e-12
#: ``|J J^T e|^2`` below this is treated as the 0/0 case of eq. (12) [m^2].
DEGENERATE = 1e-300


@dataclass
class TransposeParams:
    """Parameters of :class:`TransposeSolver`.

    Attributes:
        gain: Scale applied to eq. (12)'s ``alpha`` (1 = the paper's step), in (0, 1].
        max_step: Largest joint change per iteration [rad or m]; the step is scaled down
            uniformly when exceeded.
        orientation_weight: Weight of the orientation rows relative to position [m/rad].
        stall_steps: Consecutive iterations without joint movement that count as a stall.
    """

    gain: float = 1.0
    max_step: float = 0.5
    orientation_weight: float = 0.5
    stall_steps: int = 3


class TransposeSolver(Solver):
    """Jacobian transpose with the eq. (12) step length, saturating at the limits."""

    name = "transpose"
    description = "Jacobian transpose, step length of eq. (12) with the 0/0 guard, saturation"
    Params = TransposeParams
    # Steepest descent zig-zags on ill-conditioned Jacobians: it needs many iterations.
    default_max_iterations = 2000

    def validate_params(self, params: TransposeParams) -> TransposeParams:
        for field in ("gain", "max_step", "orientation_weight"):
            setattr(params, field, check_positive(self.name, field, getattr(params, field)))
        if params.gain > 1:
            raise InvalidOption(f"transpose: gain must be in (0, 1]; got {params.gain!r}")
        params.stall_steps = check_integer(self.name, "stall_steps", params.stall_steps)
        return params

    def _solve_once(self, problem: Problem, q: FloatArray) -> tuple[Status, int]:
        p = self.params
        lower, upper = self.chain.lower, self.chain.upper
        dim, n = problem.dim, self.chain.n
        weights = np.ones(dim)
        if dim == 6:
            weights[3:] = p.orientation_weight
        row_weights = weights[:, None]
        we = np.empty(dim)
        grad = np.empty(n)  # J^T e
        jgrad = np.empty(dim)  # J J^T e
        zero_step = np.zeros(n)
        still = 0
        for k in range(problem.max_iterations):
            e, pos_err, ori_err = problem.error(q)
            if problem.converged(pos_err, ori_err):
                return Status.CONVERGED, k
            if problem.timed_out():
                return Status.TIMEOUT, k
            jac = jacobian_rows(problem, q) * row_weights
            np.multiply(e, weights, out=we)
            np.dot(jac.T, we, out=grad)
            np.dot(jac, grad, out=jgrad)
            grad_sq = float(grad @ grad)
            jgrad_sq = float(jgrad @ jgrad)
            if jgrad_sq <= DEGENERATE or grad_sq == 0.0:
                # Eq. (12) is 0/0 (|J J^T e| = 0 implies J^T e = 0): no step.
                dq = zero_step
            else:
                dq = grad
                dq *= p.gain * grad_sq / jgrad_sq
                largest = float(np.abs(dq).max())
                if largest > p.max_step:
                    dq *= p.max_step / largest
            moved = apply_step(q, dq, lower, upper)
            still = still + 1 if moved < STILL_THRESHOLD else 0
            if still >= p.stall_steps:
                return Status.STALLED, k + 1
        e, pos_err, ori_err = problem.error(q)
        if problem.converged(pos_err, ori_err):
            return Status.CONVERGED, problem.max_iterations
        return Status.ITERATION_LIMIT, problem.max_iterations
