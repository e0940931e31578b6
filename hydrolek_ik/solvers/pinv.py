"""Jacobian pseudo-inverse IK (the paper's eq. 9 with ``J^-1`` replaced by ``J^+``).

Each iteration takes the minimum-norm least-squares step ``dq = J^+ e`` (singular values
below ``rcond`` times the largest are treated as zero), optionally scaled by ``gain`` and
capped at ``max_step``, then saturates the joints at their limits. A step that leaves
the joints where they are for ``stall_steps`` iterations in a row (a zero step at a
singularity, or every moving joint pinned at a limit) ends the attempt as stalled.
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


@dataclass
class PinvParams:
    """Parameters of :class:`PinvSolver`.

    Attributes:
        rcond: Relative cut-off of small singular values of the (weighted) Jacobian,
            dimensionless: singular values ``<= rcond * s_max`` are discarded.
        gain: Step scale applied to ``J^+ e`` (1 = full Gauss-Newton step), in (0, 1].
        max_step: Largest joint change per iteration [rad or m]; the step is scaled down
            uniformly when exceeded.
        orientation_weight: Weight of the orientation rows relative to position [m/rad].
        stall_steps: Consecutive iterations without joint movement that count as a stall.
    """

    rcond: float = 1e-6
    gain: float = 1.0
    max_step: float = 0.5
    orientation_weight: float = 0.5
    stall_steps: int = 3


class PinvSolver(Solver):
    """Jacobian pseudo-inverse steps on Pinocchio's Jacobian, saturating at the limits."""

    name = "pinv"
    description = "Jacobian pseudo-inverse (minimum-norm least squares), joint-limit saturation"
    Params = PinvParams
    default_max_iterations = 500

    def validate_params(self, params: PinvParams) -> PinvParams:
        for field in ("rcond", "gain", "max_step", "orientation_weight"):
            setattr(params, field, check_positive(self.name, field, getattr(params, field)))
        if params.rcond >= 1:
            raise InvalidOption(f"pinv: rcond must be < 1; got {params.rcond!r}")
        if params.gain > 1:
            raise InvalidOption(f"pinv: gain must be in (0, 1]; got {params.gain!r}")
        params.stall_steps = check_integer(self.name, "stall_steps", params.stall_steps)
        return params

    def _solve_once(self, problem: Problem, q: FloatArray) -> tuple[Status, int]:
        p = self.params
        lower, upper = self.chain.lower, self.chain.upper
        dim = problem.dim
        weights = np.ones(dim)
        if dim == 6:
            weights[3:] = p.orientation_weight
        row_weights = weights[:, None]
        we = np.empty(dim)
        still = 0
        for k in range(problem.max_iterations):
            e, pos_err, ori_err = problem.error(q)
            if problem.converged(pos_err, ori_err):
                return Status.CONVERGED, k
            if problem.timed_out():
                return Status.TIMEOUT, k
            jac = jacobian_rows(problem, q) * row_weights
            np.multiply(e, weights, out=we)
            # Minimum-norm least squares = J^+ e, without forming J^+ explicitly.
            dq = np.asarray(np.linalg.lstsq(jac, we, rcond=p.rcond)[0], dtype=np.float64)
            if p.gain != 1.0:
                dq *= p.gain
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
