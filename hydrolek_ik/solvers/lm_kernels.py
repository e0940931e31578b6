"""The compiled Levenberg-Marquardt attempt of ``lm`` and its parallel batch round.

Built on the shared serial-chain kernel (:mod:`hydrolek_ik.solvers.kinematics`); the
solver class (:mod:`hydrolek_ik.solvers.lm`) wraps these with validation, restarts and the
Pinocchio re-check. Units: m, rad.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from hydrolek_ik.solvers.compiled_kernels import load_start, record_attempt
from hydrolek_ik.solvers.kinematics import (
    CONVERGED,
    ITERATION_LIMIT,
    NUMERICAL_ERROR,
    STALLED,
    fk_jacobian,
    jit_kernel,
    jit_parallel_kernel,
    log3,
    ticks,
)


@jit_kernel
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


@jit_kernel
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


@jit_kernel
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


@jit_parallel_kernel
def lm_batch_round(  # type: ignore[no-untyped-def]
    active, attempt, starts, restarts, target_pos, target_rot, pose, geometry, tol_p, tol_r,
    max_iter, w_ori, w_err, bias, max_step, patience, progress_ratio, out_q, out_best,
    out_status, out_iter, out_attempts, out_done, out_ticks,
):  # fmt: skip
    """Attempt number ``attempt`` for the targets ``active`` in parallel threads (``prange``).

    One round of :meth:`hydrolek_ik.solvers.compiled.CompiledSolver.solve_batch`: per
    target, the start of :func:`~hydrolek_ik.solvers.compiled_kernels.load_start`, one
    whole :func:`lm_attempt`, and the bookkeeping of
    :func:`~hydrolek_ik.solvers.compiled_kernels.record_attempt` (``geometry`` is the tuple
    of :func:`~hydrolek_ik.solvers.compiled_kernels.geometry_arrays`).
    """
    rot, trans, axes, revolute, tip_rot, tip_trans, lower, upper = geometry
    n = starts.shape[1]
    empty_trace = np.empty((0, 2))
    for k in nb.prange(active.shape[0]):
        t0 = np.int64(ticks())
        i = active[k]
        q = np.empty(n)
        load_start(i, attempt, starts, restarts, q)
        st, its = lm_attempt(
            q, target_pos[i], target_rot[i], pose, rot, trans, axes, revolute, tip_rot,
            tip_trans, lower, upper, tol_p, tol_r, max_iter, w_ori, w_err, bias, max_step,
            patience, progress_ratio, empty_trace,
        )  # fmt: skip
        record_attempt(
            i, attempt, st, its, t0, q, starts, restarts, target_pos[i], target_rot[i], pose,
            geometry, tol_p, tol_r, out_q, out_best, out_status, out_iter, out_attempts,
            out_done, out_ticks,
        )  # fmt: skip
