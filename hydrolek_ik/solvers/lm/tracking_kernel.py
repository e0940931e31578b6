"""``lm``'s bounded tracking loop in compiled code: every waypoint in one kernel call.

Each waypoint ``k >= 1`` is one attempt of
:func:`~hydrolek_ik.solvers.lm.kernels.lm_iterations` (the attempt that ``LMSolver.solve``
runs, here on scratch allocated once for the whole loop) warm-started from the previous answer, on the
joint box ``[max(lower, q_prev - bound_k), min(upper, q_prev + bound_k)]`` passed as the
limits of its geometry tuple, after the anticipated warm start of
:mod:`hydrolek_ik.tracking.anticipation` when ``horizons[k] > 0`` (one more attempt, on
the extrapolated target within ``horizons[k] + 1`` steps of motion). With a Python call
per waypoint, the call and the box arithmetic alone would cost more than the compiled
attempt; here the loop has none. The answers are re-checked afterwards with Pinocchio by
:mod:`hydrolek_ik.tracking.bounded`. Units: m, rad.
"""

from __future__ import annotations

import math

import numpy as np

from hydrolek_ik.kernels.kinematics import cpu_cycles, jit_kernel, log3
from hydrolek_ik.solvers.lm.kernels import lm_iterations_called, lm_work


@jit_kernel
def _exp3(w, out):  # type: ignore[no-untyped-def]
    """Rotation matrix of the rotation vector ``w`` (Rodrigues) into ``out`` (3, 3)."""
    angle = math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
    if angle < 1e-12:
        a, b = 1.0, 0.5  # sin(x)/x and (1 - cos x)/x^2 at 0
    else:
        a, b = math.sin(angle) / angle, (1.0 - math.cos(angle)) / (angle * angle)
    x, y, z = w[0], w[1], w[2]
    out[0, 0] = 1.0 - b * (y * y + z * z)
    out[1, 1] = 1.0 - b * (x * x + z * z)
    out[2, 2] = 1.0 - b * (x * x + y * y)
    out[0, 1] = -a * z + b * x * y
    out[1, 0] = a * z + b * x * y
    out[0, 2] = a * y + b * x * z
    out[2, 0] = -a * y + b * x * z
    out[1, 2] = -a * x + b * y * z
    out[2, 1] = a * x + b * y * z


@jit_kernel
def _extrapolate(positions, rotations, pose, k, h, out_pos, out_rot, rel, vec, step):  # type: ignore[no-untyped-def]
    """Target ``k`` extrapolated ``h`` steps at the velocity of ``k - 1 -> k``."""
    for a in range(3):
        out_pos[a] = positions[k, a] + h * (positions[k, a] - positions[k - 1, a])
    if not pose:
        return
    for a in range(3):
        for b in range(3):
            s = 0.0
            for c in range(3):
                s += rotations[k, a, c] * rotations[k - 1, b, c]
            rel[a, b] = s  # R_k R_{k-1}^T
    log3(rel, vec)
    for a in range(3):
        vec[a] *= h
    _exp3(vec, step)
    for a in range(3):
        for b in range(3):
            s = 0.0
            for c in range(3):
                s += step[a, c] * rotations[k, c, b]
            out_rot[a, b] = s


@jit_kernel
def lm_track(  # type: ignore[no-untyped-def]
    q_start, positions, rotations, pose, geometry, bounds, horizons, tol_p, tol_r, max_iter,
    tuning, out_q, out_codes, out_iter, out_ticks,
):  # fmt: skip
    """Waypoints ``1 .. N-1`` of bounded tracking from ``q_start`` (waypoint 0's answer).

    ``positions`` ``(N, 3)``, ``rotations`` ``(N, 3, 3)`` (identity when not ``pose``),
    ``bounds`` ``(N, n)``: the largest step of each joint into waypoint ``k`` (its velocity
    limit times the time step; row 0 unused), ``horizons`` ``(N,)``: steps of
    anticipation (0: none). ``geometry`` and ``tuning`` are those of ``LMSolver``
    (:func:`~hydrolek_ik.kernels.batch_rounds.geometry_arrays`, the chain's limits
    last). Writes ``out_q`` ``(N, n)`` (row 0 = ``q_start``), the kernel status code,
    iterations (both attempts) and ticks (:func:`~hydrolek_ik.kernels.kinematics.cpu_cycles`)
    per waypoint.
    """
    rot, trans, axes, revolute, tip_rot, tip_trans, lower, upper = geometry
    n = q_start.shape[0]
    lo = np.empty(n)
    hi = np.empty(n)
    box = (rot, trans, axes, revolute, tip_rot, tip_trans, lo, hi)
    lo_ahead = np.empty(n)
    hi_ahead = np.empty(n)
    box_ahead = (rot, trans, axes, revolute, tip_rot, tip_trans, lo_ahead, hi_ahead)
    q = q_start.copy()
    q_ahead = np.empty(n)
    pos_ahead = np.empty(3)
    rot_ahead = np.eye(3)
    rel = np.empty((3, 3))
    step = np.empty((3, 3))
    vec = np.empty(3)
    no_trace = np.empty((0, 2))
    work = lm_work(n)
    for j in range(n):
        out_q[0, j] = q[j]
    for k in range(1, positions.shape[0]):
        t0 = np.int64(cpu_cycles())
        for j in range(n):
            lo[j] = max(lower[j], q[j] - bounds[k, j])
            hi[j] = min(upper[j], q[j] + bounds[k, j])
        h = horizons[k]
        its_ahead = 0
        if h > 0:
            _extrapolate(positions, rotations, pose, k, h, pos_ahead, rot_ahead, rel, vec, step)
            for j in range(n):
                lo_ahead[j] = max(lower[j], q[j] - (h + 1) * bounds[k, j])
                hi_ahead[j] = min(upper[j], q[j] + (h + 1) * bounds[k, j])
                q_ahead[j] = q[j]
            _, its_ahead, _, _ = lm_iterations_called(
                q_ahead, pos_ahead, rot_ahead, pose, box_ahead, tol_p, tol_r, max_iter, tuning,
                no_trace, np.inf, np.int64(0), np.bool_(False), work, np.int64(pose), work[5],
            )  # fmt: skip
            for j in range(n):
                moved = min(max(q_ahead[j], lo_ahead[j]), hi_ahead[j]) - q[j]
                q[j] = min(max(q[j] + moved / (h + 1), lo[j]), hi[j])
        code, iterations, _, _ = lm_iterations_called(
            q, positions[k], rotations[k], pose, box, tol_p, tol_r, max_iter, tuning,
            no_trace, np.inf, np.int64(0), np.bool_(False), work, np.int64(pose), work[5],
        )  # fmt: skip
        for j in range(n):
            q[j] = min(max(q[j], lo[j]), hi[j])
            out_q[k, j] = q[j]
        out_codes[k] = code
        out_iter[k] = iterations + its_ahead
        out_ticks[k] = np.int64(cpu_cycles()) - t0


__all__ = ["lm_track"]
