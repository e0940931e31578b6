"""Collision-aware steps: damped least squares under clearance constraints, as a small QP.

Used by solvers that steer away from obstacles during the iteration instead of only
rejecting colliding answers (``lm`` when a collision checker is attached). Each step
solves::

    min  1/2 |W (J dq - e)|^2 + 1/2 damping |dq|^2
    s.t. d_i + grad d_i . dq >= buffer - (1 - gain) (buffer - d_i)   for pairs closer than
                                                                     the activation distance
         max(lower - q, -max_step) <= dq <= min(upper - q, max_step)

(``lower``/``upper``: the problem's joint box, the chain's limits unless tracking bounds it)

with daqp (the dense QP solver mink uses here too; it takes simple bounds directly).
``d_i`` are the signed clearances of :meth:`CollisionChecker.constraints` (minus the
scene margin for obstacle pairs), ``W`` weights orientation rows. The constraint is a
velocity damper: a pair may approach its buffer only by a fraction ``gain`` of the gap
per step, and a pair inside it is pushed out by that fraction. Units: m, rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import daqp
import numpy as np

from hydrolek_ik.model import FloatArray
from hydrolek_ik.results import Status
from hydrolek_ik.solvers.problem import Attempt, Problem

if TYPE_CHECKING:
    from hydrolek_ik.collision import CollisionChecker


@dataclass(frozen=True)
class ClearanceSettings:
    """Tuning of the constrained steps (see the module docstring).

    Attributes:
        max_iterations: Steps at most.
        activation_distance: Pairs closer than this [m] (after the margin) constrain a step.
        buffer: Clearance [m] beyond the margin that the steps aim to keep.
        gain: Fraction of the gap to the buffer a pair may close (or must open) per step.
        damping: Tikhonov damping of the step.
        max_step: Largest joint change per step [rad or m].
        orientation_weight: Weight of orientation rows [m/rad].
        patience: Steps without a better (error, clearance) before giving up.
    """

    max_iterations: int = 120
    activation_distance: float = 0.06
    buffer: float = 0.004
    gain: float = 0.5
    damping: float = 1e-4
    max_step: float = 0.2
    orientation_weight: float = 0.5
    patience: int = 25


def _qp_step(
    jac: FloatArray,
    err: FloatArray,
    rows_d: FloatArray,
    rows_g: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
    s: ClearanceSettings,
) -> FloatArray | None:
    """One constrained step, or None when the QP has no solution.

    daqp takes the joint bounds as the first ``n`` entries of its bound vectors (simple
    bounds) and the clearance rows as ``A dq <= b``:
    ``d + g dq >= buffer - (1 - gain)(buffer - d)  <=>  -g dq <= gain (d - buffer)``.
    """
    n = jac.shape[1]
    hessian = np.ascontiguousarray(jac.T @ jac + s.damping * np.eye(n))
    linear = np.ascontiguousarray(-jac.T @ err)
    a_rows = np.ascontiguousarray(-rows_g, dtype=float).reshape(-1, n)
    upper_b = np.concatenate((upper, s.gain * (rows_d - s.buffer)))
    lower_b = np.concatenate((lower, np.full(rows_d.size, -1e30)))
    dq, _, exitflag, _ = daqp.solve(hessian, linear, a_rows, upper_b, lower_b)
    if exitflag < 1 or not np.all(np.isfinite(dq)):
        return None
    return np.asarray(dq, dtype=float)


def clear_attempt(
    problem: Problem,
    q: FloatArray,
    checker: CollisionChecker,
    settings: ClearanceSettings | None = None,
) -> Attempt:
    """Steer ``q`` (updated in place) to the target while keeping clear of collisions.

    Returns ``CONVERGED`` only for a configuration within tolerance that the checker
    finds collision-free; ``STALLED`` when neither the error nor the clearance improves
    for ``patience`` steps or the QP is infeasible; ``TIMEOUT`` on the budget.
    Extras: ``clearance_steps``.
    """
    s = settings or ClearanceSettings()
    weights = np.ones(problem.dim)
    weights[3:] = s.orientation_weight
    best = (math.inf, -math.inf)
    since = 0
    for k in range(s.max_iterations):
        e, pos_err, ori_err = problem.error(q)
        err = e.copy()
        clearance = checker.check(q)
        if problem.converged(pos_err, ori_err) and not clearance.in_collision:
            return Attempt(Status.CONVERGED, k, {"clearance_steps": k})
        if problem.timed_out():
            return Attempt(Status.TIMEOUT, k, {"clearance_steps": k})
        score = (pos_err + ori_err, min(clearance.obstacle_clearance_m, clearance.self_clearance_m))
        if score[0] < best[0] - 1e-9 or score[1] > best[1] + 1e-6:
            best = (min(best[0], score[0]), max(best[1], score[1]))
            since = 0
        else:
            since += 1
            if since >= s.patience:
                return Attempt(Status.STALLED, k, {"clearance_steps": k})
        jac = problem.kinematics.jacobian(q)[: problem.dim] * weights[:, None]
        rows = checker.constraints(q, s.activation_distance)
        lower = np.maximum(problem.lower - q, -s.max_step)
        upper = np.minimum(problem.upper - q, s.max_step)
        dq = _qp_step(jac, err * weights, rows.distances, rows.gradients, lower, upper, s)
        if dq is None:
            return Attempt(Status.STALLED, k, {"clearance_steps": k})
        q += dq
        np.clip(q, problem.lower, problem.upper, out=q)
    return Attempt(Status.ITERATION_LIMIT, s.max_iterations, {"clearance_steps": s.max_iterations})
