"""The success rule of each goal kind, for one answer or many: the errors a re-check reports.

For a tip at ``(p, R)`` and a goal at ``(p_t, R_t)`` (base frame; m, rad):

* ``position``: ``|p_t - p| <= tol_p``;
* ``pose``: and the angle of ``R_t R^T`` ``<= tol_r``;
* ``axis``: ``|p_t - p| <= tol_p`` and the angle between the tip's z axis and the goal
  direction ``<= tol_r`` (the spin about it free);
* ``bounded``: the error twist in the target frame, translation ``R_t^T (p - p_t)`` and
  rotation ``log3(R_t^T R)``: every ``|e_i| <= b_i`` (the tolerances do not apply).

The reported orientation error is the pose angle, the axis angle, or the angle of the
bounded twist's rotation (``|log3(R_t^T R)|``); position-only goals report NaN in batch
arrays (None for a single result).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from hydrolek_ik.model import FloatArray
from hydrolek_ik.targets.target_set import TargetSet


def axis_angle(rotation: FloatArray, direction: FloatArray) -> float:
    """Angle [rad] between the z column of ``rotation`` and the unit ``direction``."""
    zx, zy, zz = rotation[:, 2].tolist()
    dx, dy, dz = direction.tolist()
    cx, cy, cz = zy * dz - zz * dy, zz * dx - zx * dz, zx * dy - zy * dx
    return math.atan2(math.sqrt(cx * cx + cy * cy + cz * cz), zx * dx + zy * dy + zz * dz)


def target_twist(
    target_pos: FloatArray, target_rot: FloatArray, position: FloatArray, rotation: FloatArray
) -> FloatArray:
    """The error twist of a bounded goal in the target frame: ``R_t^T (p - p_t)``, then
    ``log3(R_t^T R)`` [m, rad], shape ``(6,)``.

    The products are summed in a fixed order of their own (not by a BLAS kernel, whose
    rounding depends on the machine), and in Python floats: for one 3x3 pose that is
    faster than numpy's calls.
    """
    (a, b, c), (d, e, f), (g, h, k) = target_rot.tolist()  # R_t, row by row
    (m, n, o), (p, q, r), (s, t, u) = rotation.tolist()  # R
    (x, y, z), (tx, ty, tz) = position.tolist(), target_pos.tolist()
    dx, dy, dz = x - tx, y - ty, z - tz
    rel = np.array([  # R_t^T R, each entry's three terms summed top to bottom
        [a * m + d * p + g * s, a * n + d * q + g * t, a * o + d * r + g * u],
        [b * m + e * p + h * s, b * n + e * q + h * t, b * o + e * r + h * u],
        [c * m + f * p + k * s, c * n + f * q + k * t, c * o + f * r + k * u],
    ])  # fmt: skip
    wx, wy, wz = pin.log3(rel).tolist()
    return np.array([
        a * dx + d * dy + g * dz, b * dx + e * dy + h * dz, c * dx + f * dy + k * dz,
        wx, wy, wz,
    ])  # fmt: skip


def within(twist: FloatArray, bounds: FloatArray) -> bool:
    """True when every ``|twist_i| <= bounds_i`` (``inf``: a free axis)."""
    e0, e1, e2, e3, e4, e5 = twist.tolist()
    b0, b1, b2, b3, b4, b5 = bounds.tolist()
    return (
        abs(e0) <= b0 and abs(e1) <= b1 and abs(e2) <= b2
        and abs(e3) <= b3 and abs(e4) <= b4 and abs(e5) <= b5
    )  # fmt: skip


def goal_errors(
    targets: TargetSet,
    positions: FloatArray,
    rotations: FloatArray,
    position_tolerance: float,
    orientation_tolerance: float,
) -> tuple[FloatArray, FloatArray, np.ndarray]:
    """``(position_error, orientation_error, reached)`` of tips ``(positions (N, 3),
    rotations (N, 3, 3))`` for the goals of ``targets``, by each kind's rule (the module)."""
    pos_err = np.sqrt(np.sum((positions - targets.positions) ** 2, axis=1))
    count = len(targets)
    ori_err = np.full(count, np.nan)
    kind = targets.kind
    if kind == "position":
        return pos_err, ori_err, pos_err <= position_tolerance
    if kind == "axis":
        directions = targets.directions if targets.directions is not None else np.zeros((0, 3))
        for i in range(count):
            ori_err[i] = axis_angle(rotations[i], directions[i])
        return (
            pos_err,
            ori_err,
            (pos_err <= position_tolerance) & (ori_err <= orientation_tolerance),
        )
    target_rot = targets.rotations if targets.rotations is not None else np.zeros((0, 3, 3))
    if kind == "pose":
        for i in range(count):
            ori_err[i] = float(np.linalg.norm(pin.log3(target_rot[i] @ rotations[i].T)))
        return (
            pos_err,
            ori_err,
            (pos_err <= position_tolerance) & (ori_err <= orientation_tolerance),
        )
    bounds = targets.bounds if targets.bounds is not None else np.zeros((0, 6))
    reached = np.zeros(count, dtype=bool)
    for i in range(count):
        twist = target_twist(targets.positions[i], target_rot[i], positions[i], rotations[i])
        wx, wy, wz = twist[3:].tolist()
        ori_err[i] = math.sqrt(wx * wx + wy * wy + wz * wz)
        reached[i] = within(twist, bounds[i])
    return pos_err, ori_err, reached


def axis_errors(targets: TargetSet, rotations: FloatArray) -> FloatArray:
    """Angle [rad] between each tip's z axis (``rotations (N, 3, 3)``) and its goal's: the
    direction of a tool-axis goal, the z column of a pose (full or bounded); NaN for
    position goals."""
    out = np.full(len(targets), np.nan)
    if targets.directions is not None:
        goal_axes = targets.directions
    elif targets.rotations is not None:
        goal_axes = targets.rotations[:, :, 2]
    else:
        return out
    for i in range(len(targets)):
        out[i] = axis_angle(rotations[i], goal_axes[i])
    return out


__all__ = ["axis_angle", "axis_errors", "goal_errors", "target_twist", "within"]
