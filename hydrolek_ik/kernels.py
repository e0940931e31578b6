"""Compiled (Numba) serial-chain kinematics and the Levenberg-Marquardt attempt of ``lm``.

Pinocchio is the reference kinematics of the project; these kernels re-implement FK and
the tip Jacobian of a *serial* chain from the joint geometry that Pinocchio extracted
(:class:`hydrolek_ik.model.Chain`), so that a whole IK attempt runs in machine code with
no Python per iteration. Tests check them against Pinocchio to 1e-12, and every answer
of a solver built on them is re-checked with Pinocchio by the solver base class.

Conventions are those of :meth:`Chain.jacobian`: poses of the tip in the base frame,
Jacobian rows (linear, angular) in base-frame axes at the tip origin. Units: m, rad.
Numba compiles on first use and caches the machine code next to this file.
"""

from __future__ import annotations

import math
from typing import Any

import numba as nb
import numpy as np

from hydrolek_ik.model import Chain, FloatArray

# Status codes returned by the kernels (mapped to hydrolek_ik.results.Status by callers).
CONVERGED = 0
ITERATION_LIMIT = 1
STALLED = 2
NUMERICAL_ERROR = 3

# Typed as Any: Numba dispatchers take the arrays positionally, mypy cannot see through them.
_jit: Any = nb.njit(cache=True, fastmath=False, nogil=True)
_parallel_jit: Any = nb.njit(cache=True, parallel=True, nogil=True)


class ChainGeometry:
    """Contiguous arrays describing a serial chain, as the kernels take them.

    Attributes:
        rot: Joint placement rotations relative to the previous joint, ``(n, 3, 3)``.
        trans: Joint placement translations, ``(n, 3)`` [m].
        axes: Joint axes in their own frames, ``(n, 3)`` (unit vectors).
        revolute: 1.0 for revolute, 0.0 for prismatic joints, ``(n,)``.
        tip_rot: Tip frame rotation relative to the last joint, ``(3, 3)``.
        tip_trans: Tip frame translation relative to the last joint, ``(3,)`` [m].
        lower: Lower limits ``(n,)``; upper: upper limits ``(n,)``.
    """

    def __init__(self, chain: Chain) -> None:
        g = chain._geometry
        self.n = chain.n
        self.rot = np.ascontiguousarray(g.placements[:, :3, :3])
        self.trans = np.ascontiguousarray(g.placements[:, :3, 3])
        self.axes = np.ascontiguousarray(g.axes)
        self.revolute = g.revolute.astype(np.float64)
        self.tip_rot = np.ascontiguousarray(g.tip_placement[:3, :3])
        self.tip_trans = np.ascontiguousarray(g.tip_placement[:3, 3])
        self.lower = np.ascontiguousarray(chain.lower, dtype=np.float64)
        self.upper = np.ascontiguousarray(chain.upper, dtype=np.float64)

    def fk_jacobian(self, q: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Tip position ``(3,)``, rotation ``(3, 3)`` and Jacobian ``(6, n)`` at ``q``."""
        pos = np.empty(3)
        rot = np.empty((3, 3))
        jac = np.empty((6, self.n))
        fk_jacobian(
            np.ascontiguousarray(q, dtype=np.float64),
            self.rot, self.trans, self.axes, self.revolute, self.tip_rot, self.tip_trans,
            pos, rot, jac,
        )  # fmt: skip
        return pos, rot, jac


@_jit
def fk_jacobian(q, rot, trans, axes, revolute, tip_rot, tip_trans, out_pos, out_rot, out_jac):  # type: ignore[no-untyped-def]
    """Tip pose and Jacobian of a serial chain (writes ``out_pos``, ``out_rot``, ``out_jac``)."""
    n = q.shape[0]
    r = np.eye(3)
    t = np.zeros(3)
    origins = np.empty((n, 3))
    waxes = np.empty((n, 3))
    rp = np.empty((3, 3))
    m = np.empty((3, 3))
    for i in range(n):
        # placement: r <- r * rot_i, t <- r * trans_i + t
        for a in range(3):
            acc = t[a]
            for b in range(3):
                acc += r[a, b] * trans[i, b]
            origins[i, a] = acc
            for col in range(3):
                acc2 = 0.0
                for b in range(3):
                    acc2 += r[a, b] * rot[i, b, col]
                rp[a, col] = acc2
        for a in range(3):
            t[a] = origins[i, a]
            waxes[i, a] = rp[a, 0] * axes[i, 0] + rp[a, 1] * axes[i, 1] + rp[a, 2] * axes[i, 2]
        if revolute[i] > 0.5:
            x, y, z = axes[i, 0], axes[i, 1], axes[i, 2]
            c = math.cos(q[i])
            s = math.sin(q[i])
            v = 1.0 - c
            m[0, 0] = c + x * x * v
            m[0, 1] = x * y * v - z * s
            m[0, 2] = x * z * v + y * s
            m[1, 0] = y * x * v + z * s
            m[1, 1] = c + y * y * v
            m[1, 2] = y * z * v - x * s
            m[2, 0] = z * x * v - y * s
            m[2, 1] = z * y * v + x * s
            m[2, 2] = c + z * z * v
            for a in range(3):
                for cc in range(3):
                    r[a, cc] = rp[a, 0] * m[0, cc] + rp[a, 1] * m[1, cc] + rp[a, 2] * m[2, cc]
        else:
            for a in range(3):
                t[a] += waxes[i, a] * q[i]
                for cc in range(3):
                    r[a, cc] = rp[a, cc]
    for a in range(3):
        acc = t[a]
        for b in range(3):
            acc += r[a, b] * tip_trans[b]
        out_pos[a] = acc
        for cc in range(3):
            s = 0.0
            for b in range(3):
                s += r[a, b] * tip_rot[b, cc]
            out_rot[a, cc] = s
    for i in range(n):
        if revolute[i] > 0.5:
            dx = out_pos[0] - origins[i, 0]
            dy = out_pos[1] - origins[i, 1]
            dz = out_pos[2] - origins[i, 2]
            ax, ay, az = waxes[i, 0], waxes[i, 1], waxes[i, 2]
            out_jac[0, i] = ay * dz - az * dy
            out_jac[1, i] = az * dx - ax * dz
            out_jac[2, i] = ax * dy - ay * dx
            out_jac[3, i] = ax
            out_jac[4, i] = ay
            out_jac[5, i] = az
        else:
            for a in range(3):
                out_jac[a, i] = waxes[i, a]
                out_jac[3 + a, i] = 0.0


@_jit
def log3(r, out):  # type: ignore[no-untyped-def]
    """Rotation vector of a rotation matrix ``r`` (3, 3) into ``out`` (3,) [rad]."""
    tr = r[0, 0] + r[1, 1] + r[2, 2]
    cos = min(1.0, max(-1.0, 0.5 * (tr - 1.0)))
    angle = math.acos(cos)
    vx = r[2, 1] - r[1, 2]
    vy = r[0, 2] - r[2, 0]
    vz = r[1, 0] - r[0, 1]
    if angle < 1e-4:
        f = 0.5 + angle * angle / 12.0
        out[0], out[1], out[2] = f * vx, f * vy, f * vz
    elif angle < math.pi - 1e-3:
        f = angle / (2.0 * math.sin(angle))
        out[0], out[1], out[2] = f * vx, f * vy, f * vz
    else:  # near pi: axis from the symmetric part, sign from the skew part
        d = 1.0 - cos
        ax = math.sqrt(max(0.0, (r[0, 0] - cos) / d))
        ay = math.sqrt(max(0.0, (r[1, 1] - cos) / d))
        az = math.sqrt(max(0.0, (r[2, 2] - cos) / d))
        if ax >= ay and ax >= az:
            ay = math.copysign(ay, r[0, 1] + r[1, 0])
            az = math.copysign(az, r[0, 2] + r[2, 0])
            if vx < 0:
                ax, ay, az = -ax, -ay, -az
        elif ay >= az:
            ax = math.copysign(ax, r[0, 1] + r[1, 0])
            az = math.copysign(az, r[1, 2] + r[2, 1])
            if vy < 0:
                ax, ay, az = -ax, -ay, -az
        else:
            ax = math.copysign(ax, r[0, 2] + r[2, 0])
            ay = math.copysign(ay, r[1, 2] + r[2, 1])
            if vz < 0:
                ax, ay, az = -ax, -ay, -az
        norm = math.sqrt(ax * ax + ay * ay + az * az)
        out[0], out[1], out[2] = angle * ax / norm, angle * ay / norm, angle * az / norm


@_jit
def _damped_step(jac, e, m, damping, dq, lhs, y):  # type: ignore[no-untyped-def]
    """``dq = J^T (J J^T + damping I)^-1 e`` for the first ``m`` rows (Cholesky). False on failure."""
    n = jac.shape[1]
    for a in range(m):
        for b in range(a + 1):
            s = 0.0
            for k in range(n):
                s += jac[a, k] * jac[b, k]
            lhs[a, b] = s
        lhs[a, a] += damping
    # Cholesky factorisation in place (lower triangle) and two triangular solves.
    for a in range(m):
        s = lhs[a, a]
        for k in range(a):
            s -= lhs[a, k] * lhs[a, k]
        if s <= 0.0:
            return False
        d = math.sqrt(s)
        lhs[a, a] = d
        for b in range(a + 1, m):
            s2 = lhs[b, a]
            for k in range(a):
                s2 -= lhs[b, k] * lhs[a, k]
            lhs[b, a] = s2 / d
    for a in range(m):
        s = e[a]
        for k in range(a):
            s -= lhs[a, k] * y[k]
        y[a] = s / lhs[a, a]
    for a in range(m - 1, -1, -1):
        s = y[a]
        for k in range(a + 1, m):
            s -= lhs[k, a] * y[k]
        y[a] = s / lhs[a, a]
    for k in range(n):
        s = 0.0
        for a in range(m):
            s += jac[a, k] * y[a]
        dq[k] = s
    return True


@_jit
def lm_attempt(  # type: ignore[no-untyped-def]
    q, target_pos, target_rot, pose, rot, trans, axes, revolute, tip_rot, tip_trans,
    lower, upper, tol_p, tol_r, max_iter, w_ori, w_err, bias, max_step, patience,
    progress_ratio, trace,
):  # fmt: skip
    """One LM attempt from ``q`` (updated in place); returns ``(status, iterations)``.

    Same algorithm as :meth:`hydrolek_ik.solvers.lm.LMSolver._solve_once`: damping
    ``w_err * |e|^2 / 2 + bias``, the step capped at ``max_step``, saturation at the
    limits, joints blocked by a limit dropped and the step re-solved, and a stall when
    the error has not shrunk by ``progress_ratio`` within ``patience`` iterations.
    ``trace`` is ``(k, 2)`` (position, orientation error per iteration) or ``(0, 2)``.
    """
    n = q.shape[0]
    m = 6 if pose else 3
    pos = np.empty(3)
    cur = np.empty(3)
    r = np.empty((3, 3))
    rel = np.empty((3, 3))
    jac = np.empty((6, n))
    e = np.empty(6)
    dq = np.empty(n)
    q_new = np.empty(n)
    lhs = np.empty((6, 6))
    y = np.empty(6)
    record = trace.shape[0] > 0
    checkpoint = np.inf
    since = 0
    for k in range(max_iter):
        fk_jacobian(q, rot, trans, axes, revolute, tip_rot, tip_trans, pos, r, jac)
        e[0] = target_pos[0] - pos[0]
        e[1] = target_pos[1] - pos[1]
        e[2] = target_pos[2] - pos[2]
        pos_err = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
        ori_err = 0.0
        if pose:
            for a in range(3):
                for b in range(3):
                    rel[a, b] = (
                        target_rot[a, 0] * r[b, 0]
                        + target_rot[a, 1] * r[b, 1]
                        + target_rot[a, 2] * r[b, 2]
                    )
            log3(rel, cur)
            ori_err = math.sqrt(cur[0] * cur[0] + cur[1] * cur[1] + cur[2] * cur[2])
            for a in range(3):
                e[3 + a] = cur[a] * w_ori
                for j in range(n):
                    jac[3 + a, j] *= w_ori
        if record and k < trace.shape[0]:
            trace[k, 0] = pos_err
            trace[k, 1] = ori_err if pose else np.nan
        if not (math.isfinite(pos_err) and math.isfinite(ori_err)):
            return NUMERICAL_ERROR, k
        if pos_err <= tol_p and (not pose or ori_err <= tol_r):
            return CONVERGED, k
        err = pos_err + ori_err * w_ori
        if err < checkpoint * progress_ratio:
            checkpoint = err
            since = 0
        else:
            since += 1
            if since >= patience:
                return STALLED, k
        sq = 0.0
        for a in range(m):
            sq += e[a] * e[a]
        damping = w_err * 0.5 * sq + bias
        if not _damped_step(jac, e, m, damping, dq, lhs, y):
            return NUMERICAL_ERROR, k
        clipped = _cap_and_clip(q, dq, lower, upper, max_step, q_new)
        if clipped:
            blocked = False
            for j in range(n):
                if (q[j] <= lower[j] and dq[j] < 0.0) or (q[j] >= upper[j] and dq[j] > 0.0):
                    blocked = True
                    for a in range(m):
                        jac[a, j] = 0.0
            if blocked:
                if not _damped_step(jac, e, m, damping, dq, lhs, y):
                    return NUMERICAL_ERROR, k
                _cap_and_clip(q, dq, lower, upper, max_step, q_new)
        for j in range(n):
            q[j] = q_new[j]
    return ITERATION_LIMIT, max_iter


@_jit
def _cap_and_clip(q, dq, lower, upper, max_step, q_new):  # type: ignore[no-untyped-def]
    """Scale ``dq`` to ``max_step``, ``q_new = clip(q + dq)``; True if a limit clipped."""
    n = q.shape[0]
    largest = 0.0
    for j in range(n):
        largest = max(largest, abs(dq[j]))
    if largest > max_step:
        f = max_step / largest
        for j in range(n):
            dq[j] *= f
    clipped = False
    for j in range(n):
        v = q[j] + dq[j]
        if v < lower[j]:
            v = lower[j]
            clipped = True
        elif v > upper[j]:
            v = upper[j]
            clipped = True
        q_new[j] = v
    return clipped


@_parallel_jit
def lm_batch_round(  # type: ignore[no-untyped-def]
    active, attempt, starts, restarts, target_pos, target_rot, pose, rot, trans, axes,
    revolute, tip_rot, tip_trans, lower, upper, tol_p, tol_r, max_iter, w_ori, w_err, bias,
    max_step, patience, progress_ratio, out_q, out_best, out_status, out_iter, out_attempts,
    out_done,
):  # fmt: skip
    """Attempt number ``attempt`` for the targets ``active`` in parallel threads (``prange``).

    Attempt 0 starts from ``starts[i]``, attempt ``a >= 1`` from ``restarts[a - 1]``
    (shared by all targets, as in :meth:`Solver.solve`), so a batch reproduces
    per-target solves. Per target it keeps the configuration with the lowest error
    (position plus orientation, the score of :meth:`Solver.solve`) in ``out_q`` /
    ``out_best`` / ``out_status``, adds the iterations, and sets ``out_done`` on
    convergence. The caller loops over attempts and checks its wall-clock budget.
    """
    n = starts.shape[1]
    empty_trace = np.empty((0, 2))
    for k in nb.prange(active.shape[0]):
        i = active[k]
        q = np.empty(n)
        pos = np.empty(3)
        r = np.empty((3, 3))
        jac = np.empty((6, n))
        rel = np.empty((3, 3))
        vec = np.empty(3)
        for j in range(n):
            q[j] = starts[i, j] if attempt == 0 else restarts[attempt - 1, j]
        st, its = lm_attempt(
            q, target_pos[i], target_rot[i], pose, rot, trans, axes, revolute, tip_rot,
            tip_trans, lower, upper, tol_p, tol_r, max_iter, w_ori, w_err, bias, max_step,
            patience, progress_ratio, empty_trace,
        )  # fmt: skip
        out_iter[i] += its
        out_attempts[i] = attempt + 1
        fk_jacobian(q, rot, trans, axes, revolute, tip_rot, tip_trans, pos, r, jac)
        dx = target_pos[i, 0] - pos[0]
        dy = target_pos[i, 1] - pos[1]
        dz = target_pos[i, 2] - pos[2]
        score = math.sqrt(dx * dx + dy * dy + dz * dz)
        if pose:
            for u in range(3):
                for v in range(3):
                    rel[u, v] = (
                        target_rot[i, u, 0] * r[v, 0]
                        + target_rot[i, u, 1] * r[v, 1]
                        + target_rot[i, u, 2] * r[v, 2]
                    )
            log3(rel, vec)
            score += math.sqrt(vec[0] * vec[0] + vec[1] * vec[1] + vec[2] * vec[2])
        if st == CONVERGED or score < out_best[i] or attempt == 0:
            out_best[i] = score
            out_status[i] = st
            for j in range(n):
                out_q[i, j] = q[j]
        if st == CONVERGED:
            out_done[i] = True
