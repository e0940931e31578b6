"""One attempt's inputs and outputs: :class:`Problem` (target, tolerances, budget, the error
function) and :class:`Attempt` (what a method's attempt returns).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
import pinocchio as pin

from hydrolek_ik.kernels.goal_rows import AXIS_GOAL, BOUNDED_GOAL, POSE_GOAL, POSITION_GOAL
from hydrolek_ik.kernels.tip import KernelKinematics, PinocchioKinematics
from hydrolek_ik.model import Chain, FloatArray
from hydrolek_ik.results import Status
from hydrolek_ik.solvers.options import SolveOptions
from hydrolek_ik.targets import Target, axis_angle, target_twist, within

#: What :attr:`Problem.kinematics` may be.
TipKinematics = PinocchioKinematics | KernelKinematics


@dataclass(frozen=True, slots=True)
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
        kind: The goal's kind (:attr:`hydrolek_ik.targets.Target.kind`).
        goal: ``(mode, bounds)`` as the compiled kernels take them.
        kernel_rotation: The target rotation the kernels take: the goal's, identity for
            a position goal, for an axis goal a frame whose z axis is the direction.
        trace: List the attempt appends ``(position_error, orientation_error)`` to, or None.
        kinematics: Tip pose and Jacobian the attempt evaluates (``placement(q)``,
            ``jacobian(q)``): Pinocchio unless another backend was given.
        lower, upper: This solve's joint box ``(n,)`` [rad or m]: the chain's limits by
            default, or a box inside them (tracking bounds each joint's step by its speed
            limit times the time step). Attempts keep ``q`` within it, and the base class
            clips every answer to it.
    """

    __slots__ = (
        "_err",
        "_kinematics",
        "_target",
        "chain",
        "deadline",
        "dim",
        "goal",
        "kernel_rotation",
        "kind",
        "lower",
        "max_iterations",
        "orientation_tolerance",
        "position",
        "position_tolerance",
        "rotation",
        "trace",
        "upper",
        "within_bounds",
    )

    def __init__(
        self,
        chain: Chain,
        target: Target,
        options: SolveOptions,
        max_iterations: int,
        deadline: float,
        kinematics: TipKinematics | None = None,
        lower: FloatArray | None = None,
        upper: FloatArray | None = None,
    ) -> None:
        self.chain = chain
        self.lower = chain.lower if lower is None else lower
        self.upper = chain.upper if upper is None else upper
        # Pinocchio's adapter is made on first use: compiled attempts never ask for it, and
        # check() reads the tip straight from the thread's Pinocchio data.
        self._kinematics = kinematics
        self.position = target.position
        self.rotation = target.rotation
        self.kind = target.kind
        self.dim = 3 if self.kind == "position" else 6
        mode, bounds, self.kernel_rotation = goal_of(target)
        #: ``(mode, bounds)`` of the compiled kernels (:mod:`hydrolek_ik.kernels.goal_rows`).
        self.goal = (mode, bounds)
        self.within_bounds = False  # a bounded goal: the rule held at the last check()
        self.position_tolerance = float(options.position_tolerance)
        self.orientation_tolerance = float(options.orientation_tolerance)
        self.max_iterations = max_iterations
        self.deadline = deadline
        self.trace: list[tuple[float, float]] | None = None
        self._err: FloatArray | None = None  # error()'s vector, made on first use
        self._target: list[float] = self.position.tolist()

    @property
    def kinematics(self) -> TipKinematics:
        """The tip kinematics attempts evaluate (Pinocchio unless another was given)."""
        kinematics = self._kinematics
        if kinematics is None:
            kinematics = self._kinematics = PinocchioKinematics(self.chain)
        return kinematics

    def error(self, q: FloatArray, position_only: bool = False) -> tuple[FloatArray, float, float]:
        """Task-space error of configuration ``q`` and its norms.

        With ``position_only`` a position target's tip is evaluated by
        ``kinematics.position`` rather than ``placement``: what the Jacobian-free methods
        (``state-space``, ``ik-pid``) ask for, so that on the kernel's FK the reference
        evaluates the same position-only pass as their compiled attempts (Pinocchio's
        numbers are the same either way). Pose targets always use ``placement``.

        Returns:
            ``(e, position_error, orientation_error)`` where ``e`` (shape ``(dim,)``,
            reused between calls: copy it to keep it) is the target minus the current
            position [m], followed for pose targets by the rotation vector ``log(R_t R^T)``
            [rad], both in base-frame axes; ``orientation_error`` is 0.0 for position-only.
        """
        rotation = None
        if position_only and self.rotation is None:
            translation = self.kinematics.position(q)
        else:
            translation, rotation = self.kinematics.placement(q)
        e = self._err
        if e is None:
            e = self._err = np.zeros(self.dim)
        e[:3] = self.position - translation
        pos_err = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
        ori_err = 0.0
        if self.rotation is not None and rotation is not None:
            e[3:] = pin.log3(relative_rotation(self.rotation, rotation))
            ori_err = math.sqrt(e[3] * e[3] + e[4] * e[4] + e[5] * e[5])
        if self.trace is not None:
            self.trace.append((pos_err, ori_err if self.rotation is not None else math.nan))
        return e, pos_err, ori_err

    def check(self, q: FloatArray) -> tuple[float, float]:
        """``(position_error, orientation_error)`` of ``q``: the norms of :meth:`error`
        (bit-identical), without the error vector and the trace (the final re-check).

        For an axis goal the orientation error is the angle between the tip's z axis and
        the goal direction; for a bounded goal the angle of ``log3(R_t^T R)``, and
        :attr:`within_bounds` records whether every twist component is within its bound
        (what :meth:`converged` then reports)."""
        translation, rotation = self._tip(q)
        if self.kind == "axis" or self.kind == "bounded":
            return self._check_goal(translation, rotation)
        x, y, z = translation.tolist()
        px, py, pz = self._target
        dx, dy, dz = px - x, py - y, pz - z
        pos_err = math.sqrt(dx * dx + dy * dy + dz * dz)
        if self.rotation is None:
            return pos_err, 0.0
        v = pin.log3(self.rotation @ rotation.T)
        return pos_err, math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])

    def _tip(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Tip position and rotation of ``q`` for :meth:`check`: Pinocchio's, read straight
        from the thread's data as ``PinocchioKinematics.placement`` evaluates it, or the
        given kinematics'."""
        kinematics = self._kinematics
        if kinematics is not None:
            return kinematics.placement(q)
        chain = self.chain
        data, translation, rotation = chain.tip_views()
        pin.forwardKinematics(chain.model, data, q)
        pin.updateFramePlacement(chain.model, data, chain.tip_id)
        return translation, rotation

    def _check_goal(self, translation: FloatArray, rotation: FloatArray) -> tuple[float, float]:
        """:meth:`check` of an axis or bounded goal, on the tip's pose."""
        x, y, z = translation.tolist()
        px, py, pz = self._target
        dx, dy, dz = px - x, py - y, pz - z
        pos_err = math.sqrt(dx * dx + dy * dy + dz * dz)
        if self.kind == "axis":
            return pos_err, axis_angle(rotation, self.kernel_rotation[:, 2])
        twist = target_twist(self.position, self.kernel_rotation, translation, rotation)
        self.within_bounds = within(twist, self.goal[1])
        wx, wy, wz = twist[3:].tolist()
        return pos_err, math.sqrt(wx * wx + wy * wy + wz * wz)

    def converged(self, position_error: float, orientation_error: float) -> bool:
        """True when the goal is reached: both errors within tolerance, or for a bounded
        goal the rule at the last :meth:`check`."""
        if self.kind == "bounded":
            return self.within_bounds
        return position_error <= self.position_tolerance and (
            self.dim == 3 or orientation_error <= self.orientation_tolerance
        )

    @property
    def bounded(self) -> bool:
        """True when the joint box is not the chain's limits (the same array objects)."""
        return self.lower is not self.chain.lower or self.upper is not self.chain.upper

    def timed_out(self) -> bool:
        """True once the attempt's wall-clock budget is spent."""
        return time.perf_counter() > self.deadline


#: The bounds argument of goals without bounds (never read by the kernels).
_NO_BOUNDS = np.zeros(6)
_IDENTITY = np.eye(3)


def axis_frame(direction: FloatArray) -> FloatArray:
    """A rotation whose z column is the unit ``direction`` (its x, y columns arbitrary)."""
    dx, dy, dz = direction.tolist()
    hx, hy = (1.0, 0.0) if abs(dx) < 0.9 else (0.0, 1.0)  # a helper not along d
    xx, xy, xz = hy * dz, -hx * dz, hx * dy - hy * dx  # helper x d
    norm = math.sqrt(xx * xx + xy * xy + xz * xz)
    xx, xy, xz = xx / norm, xy / norm, xz / norm
    yx, yy, yz = dy * xz - dz * xy, dz * xx - dx * xz, dx * xy - dy * xx  # d x x
    return np.array([[xx, yx, dx], [xy, yy, dy], [xz, yz, dz]])


def goal_of(target: Target) -> tuple[int, FloatArray, FloatArray]:
    """``(mode, bounds, kernel rotation)`` of a target for the compiled kernels."""
    kind = target.kind
    if kind == "axis":
        return AXIS_GOAL, _NO_BOUNDS, axis_frame(cast(FloatArray, target.direction))
    if kind == "bounded":
        bounds = np.ascontiguousarray(cast(FloatArray, target.bounds))
        return BOUNDED_GOAL, bounds, cast(FloatArray, target.rotation)
    rotation = _IDENTITY if target.rotation is None else target.rotation
    return (POSE_GOAL if kind == "pose" else POSITION_GOAL), _NO_BOUNDS, rotation


def relative_rotation(target_rot: FloatArray, rot: FloatArray) -> FloatArray:
    """``target_rot @ rot.T`` with each entry's three terms summed left to right: the order
    of :func:`~hydrolek_ik.kernels.kinematics.rotation_error`, not a BLAS kernel's (whose
    rounding depends on the machine), so that the references' pose errors do not."""
    t, r = target_rot.tolist(), rot.tolist()
    return np.array([[ta[0] * rb[0] + ta[1] * rb[1] + ta[2] * rb[2] for rb in r] for ta in t])


#: An attempt: updates ``q`` in place for a :class:`Problem`, returns its outcome.
AttemptFunction = Callable[[Problem, FloatArray], "Attempt | tuple[Status, int]"]
