"""The compiled attempt of the Jacobian baselines (pinv, transpose, dls) and its batch-round chunk kernel.

One loop, :func:`jacobian_attempt`, mirrors
:meth:`hydrolek_ik.solvers.jacobian.loop.JacobianStepSolver._reference_attempt` on the shared
serial-chain kernel (:mod:`hydrolek_ik.kernels.kinematics`): error and convergence check,
the row-weighted Jacobian, the method's step (:data:`PINV`: minimum-norm least squares
``J^+ e`` by a one-sided Jacobi SVD with numpy's ``rcond`` cut-off; :data:`TRANSPOSE`:
``alpha J^T e`` with eq. (12)'s ``alpha`` and its 0/0 guard; :data:`DLS`:
``J^T (J J^T + lambda^2 I)^-1 e`` by LU with partial pivoting), the ``max_step`` cap,
saturation at the limits and stall counting. Units: m, rad.
"""

from __future__ import annotations

import math

import numpy as np

from hydrolek_ik.kernels.batch_rounds import (
    load_start,
    record_attempt,
    record_work,
    tip_error,
)
from hydrolek_ik.kernels.goal_rows import AXIS_GOAL, goal_rows
from hydrolek_ik.kernels.kinematics import (
    CONVERGED,
    ITERATION_LIMIT,
    NUMERICAL_ERROR,
    STALLED,
    cpu_cycles,
    fk_jacobian_work,
    fk_work,
    jit_counting_free,
    jit_inline,
    jit_kernel,
)

#: Step rules (the ``method`` entry of the tuning tuple).
PINV = 0
TRANSPOSE = 1
DLS = 2
STEP_RULES = (PINV, TRANSPOSE, DLS)
#: A joint move below this size [rad or m] counts as "no movement" for stall detection.
STILL_THRESHOLD = 1e-12
#: ``|J J^T e|^2`` below this is treated as the 0/0 case of eq. (12) [m^2].
DEGENERATE = 1e-300
#: Jacobi sweeps of the SVD before it stops (it converges in well under 10 on 6 x 7).
_MAX_SWEEPS = 40


@jit_kernel
def _jacobi_svd(b, v, rows, cols):  # type: ignore[no-untyped-def]
    """One-sided (Hestenes) Jacobi on ``b[:rows, :cols]``: afterwards ``B_in V = b``.

    The columns of ``b`` end mutually orthogonal (their norms are the singular values)
    and ``v[:cols, :cols]`` is the orthogonal matrix of the rotations.
    """
    frob = 0.0
    for i in range(rows):
        for j in range(cols):
            frob += b[i, j] * b[i, j]
    for i in range(cols):
        for j in range(cols):
            v[i, j] = 1.0 if i == j else 0.0
    negligible = 1e-32 * frob  # columns below ~1e-16 of the matrix: numerically zero
    tol = rows * 2.220446049250313e-16
    for _ in range(_MAX_SWEEPS):
        rotated = False
        for p in range(cols - 1):
            for r in range(p + 1, cols):
                alpha = 0.0
                beta = 0.0
                gamma = 0.0
                for i in range(rows):
                    alpha += b[i, p] * b[i, p]
                    beta += b[i, r] * b[i, r]
                    gamma += b[i, p] * b[i, r]
                if alpha <= negligible or beta <= negligible:
                    continue
                if abs(gamma) <= tol * math.sqrt(alpha * beta):
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                t = math.copysign(1.0, zeta) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                c = 1.0 / math.sqrt(1.0 + t * t)
                s = c * t
                for i in range(rows):
                    bp = b[i, p]
                    b[i, p] = c * bp - s * b[i, r]
                    b[i, r] = s * bp + c * b[i, r]
                for i in range(cols):
                    vp = v[i, p]
                    v[i, p] = c * vp - s * v[i, r]
                    v[i, r] = s * vp + c * v[i, r]
        if not rotated:
            return


@jit_kernel
def pinv_step(jac, e, m, rcond, dq, b, v):  # type: ignore[no-untyped-def]
    """``dq = J^+ e`` for the first ``m`` rows of ``jac``, as ``numpy.linalg.lstsq``.

    Singular values ``<= rcond * s_max`` are treated as zero (numpy's ``rcond``); the
    SVD is a one-sided Jacobi on ``J^T`` (``J`` when it has more rows than columns).
    ``b`` ``(>= max(m, n), >= min(m, n))`` and ``v`` ``(6, 6)`` or larger are scratch.
    """
    n = jac.shape[1]
    tall = m > n
    rows = m if tall else n
    cols = n if tall else m
    for i in range(rows):
        for j in range(cols):
            b[i, j] = jac[i, j] if tall else jac[j, i]
    _jacobi_svd(b, v, rows, cols)
    largest = 0.0
    for j in range(cols):
        s2 = 0.0
        for i in range(rows):
            s2 += b[i, j] * b[i, j]
        largest = max(largest, s2)
    cut = rcond * rcond * largest
    for k in range(n):
        dq[k] = 0.0
    for j in range(cols):
        s2 = 0.0
        for i in range(rows):
            s2 += b[i, j] * b[i, j]
        if s2 <= cut or s2 == 0.0:
            continue
        # J = V S W^T (wide: b = W S) or J = U S V^T (tall: b = U S); J^+ e = sum over
        # singular triplets of (left . e) / s * right, with b's columns carrying one s.
        proj = 0.0
        if tall:
            for i in range(m):
                proj += b[i, j] * e[i]
            for k in range(n):
                dq[k] += v[k, j] * (proj / s2)
        else:
            for i in range(m):
                proj += v[i, j] * e[i]
            for k in range(n):
                dq[k] += b[k, j] * (proj / s2)


@jit_inline
def transpose_step(jac, e, m, gain, dq, jgrad):  # type: ignore[no-untyped-def]
    """``dq = gain * alpha * J^T e`` with eq. (12)'s ``alpha = |J^T e|^2 / |J J^T e|^2``.

    When ``|J J^T e|^2 <= DEGENERATE`` or ``J^T e = 0`` (eq. (12) is 0/0) the step is zero.
    """
    n = jac.shape[1]
    grad_sq = 0.0
    for k in range(n):
        s = 0.0
        for a in range(m):
            s += jac[a, k] * e[a]
        dq[k] = s
        grad_sq += s * s
    jgrad_sq = 0.0
    for a in range(m):
        s = 0.0
        for k in range(n):
            s += jac[a, k] * dq[k]
        jgrad[a] = s
        jgrad_sq += s * s
    if jgrad_sq <= DEGENERATE or grad_sq == 0.0:
        for k in range(n):
            dq[k] = 0.0
        return
    f = gain * grad_sq / jgrad_sq
    for k in range(n):
        dq[k] *= f


@jit_inline
def dls_step(jac, e, m, damping_sq, dq, lhs, y):  # type: ignore[no-untyped-def]
    """``dq = J^T y`` with ``(J J^T + damping_sq I) y = e`` (LU, partial pivoting).

    Returns False if a pivot is zero (impossible for ``damping_sq > 0``).
    """
    n = jac.shape[1]
    for a in range(m):
        for b in range(m):
            s = 0.0
            for k in range(n):
                s += jac[a, k] * jac[b, k]
            lhs[a, b] = s
        lhs[a, a] += damping_sq
        y[a] = e[a]
    for c in range(m):
        p = c
        for a in range(c + 1, m):
            if abs(lhs[a, c]) > abs(lhs[p, c]):
                p = a
        if lhs[p, c] == 0.0:
            return False
        if p != c:
            for b in range(m):
                lhs[c, b], lhs[p, b] = lhs[p, b], lhs[c, b]
            y[c], y[p] = y[p], y[c]
        for a in range(c + 1, m):
            f = lhs[a, c] / lhs[c, c]
            for b in range(c + 1, m):
                lhs[a, b] -= f * lhs[c, b]
            y[a] -= f * y[c]
    for a in range(m - 1, -1, -1):
        s = y[a]
        for b in range(a + 1, m):
            s -= lhs[a, b] * y[b]
        y[a] = s / lhs[a, a]
    for k in range(n):
        s = 0.0
        for a in range(m):
            s += jac[a, k] * y[a]
        dq[k] = s
    return True


@jit_inline
def _step(method, jac, e, m, param, gain, dq, mat, v, vec):  # type: ignore[no-untyped-def]
    """The method's step into ``dq``; False on a numerical failure or an unknown method."""
    if method == PINV:
        pinv_step(jac, e, m, param, dq, mat, v)
        if gain != 1.0:
            for k in range(dq.shape[0]):
                dq[k] *= gain
    elif method == TRANSPOSE:
        transpose_step(jac, e, m, gain, dq, vec)
    elif method == DLS:
        return dls_step(jac, e, m, param, dq, v, vec)
    else:
        return False
    return True


@jit_inline
def _cap_and_saturate(q, dq, lower, upper, max_step):  # type: ignore[no-untyped-def]
    """Scale ``dq`` to ``max_step``, then ``q += clip(q + dq) - q``; returns the largest move."""
    n = q.shape[0]
    largest = 0.0
    for k in range(n):
        largest = max(largest, abs(dq[k]))
    if largest > max_step:
        f = max_step / largest
        for k in range(n):
            dq[k] *= f
    moved = 0.0
    for k in range(n):
        target = min(max(q[k] + dq[k], lower[k]), upper[k])
        d = target - q[k]
        q[k] += d
        moved = max(moved, abs(d))
    return moved


@jit_kernel
def jacobian_work(n):  # type: ignore[no-untyped-def]
    """Scratch of :func:`jacobian_iterations` for ``n`` joints (allocate once, reuse)."""
    size = max(6, n)
    return (
        np.empty(3), np.empty((3, 3)), np.empty((6, n)), np.empty(6), np.empty((3, 3)),
        np.empty(6), np.empty(n), np.empty((size, size)), np.empty((size, size)), fk_work(n),
    )  # fmt: skip


@jit_kernel
def jacobian_attempt(  # type: ignore[no-untyped-def]
    q, target_pos, target_rot, pose, geometry, tol_p, tol_r, chunk, final, still, tuning, trace,
    goal,
):  # fmt: skip
    """:func:`jacobian_iterations` on fresh scratch (one solve's chunk of iterations);
    ``goal`` is ``(mode, bounds)`` (:mod:`hydrolek_ik.kernels.goal_rows`)."""
    mode, bounds = goal
    return jacobian_iterations(
        q, target_pos, target_rot, pose, geometry, tol_p, tol_r, chunk, final, still, tuning,
        trace, jacobian_work(q.shape[0]), mode, bounds,
    )  # fmt: skip


@jit_kernel
def jacobian_iterations(  # type: ignore[no-untyped-def]
    q, target_pos, target_rot, pose, geometry, tol_p, tol_r, chunk, final, still, tuning, trace,
    work, mode, bounds,
):  # fmt: skip
    """Up to ``chunk`` iterations of a Jacobian baseline from ``q`` (updated in place).

    ``tuning`` is ``(method, orientation_weight, max_step, stall_steps, param, gain)``
    with ``param`` = rcond (pinv) or lambda^2 (dls). ``still`` carries the stall count
    between chunks; with ``final`` the error after the last iteration is checked too (the
    attempt's end). ``trace`` is ``(chunk + 1, 2)`` or ``(0, 2)``; ``work`` is scratch
    from :func:`jacobian_work`. ``mode`` and ``bounds`` are the goal's
    (:mod:`hydrolek_ik.kernels.goal_rows`): an axis or bounded goal (``pose`` True) iterates
    on :func:`~hydrolek_ik.kernels.goal_rows.goal_rows`' rows and ends by its rule.

    Returns:
        ``(code, iterations, still, trace_rows)``; ITERATION_LIMIT with ``iterations ==
        chunk`` when the chunk ran out (the caller continues unless ``final``).
    """
    rot, trans, axes, revolute, tip_rot, tip_trans, lower, upper = geometry
    method, w_ori, max_step, stall_steps, param, gain = tuning
    m = 6 if pose else 3
    n = q.shape[0]
    pos, r, jac, e, rel, vec, dq, mat, v, fkw = work
    record = trace.shape[0] > 0
    for k in range(chunk + 1):
        if k == chunk and not final:
            return ITERATION_LIMIT, chunk, still, chunk
        fk_jacobian_work(q, rot, trans, axes, revolute, tip_rot, tip_trans, pos, r, jac, fkw)
        pos_err, ori_err = tip_error(pos, r, target_pos, target_rot, pose, e, rel, vec)
        if mode >= AXIS_GOAL:
            pos_err, ori_err, reached = goal_rows(
                mode, pos, r, target_pos, target_rot, bounds, tol_p, tol_r, e, jac, rel, vec
            )
        else:
            reached = pos_err <= tol_p and (not pose or ori_err <= tol_r)
        if record:
            trace[k, 0] = pos_err
            trace[k, 1] = ori_err if pose else np.nan
        if not (math.isfinite(pos_err) and math.isfinite(ori_err)):
            return NUMERICAL_ERROR, k, still, k + 1
        if reached:
            return CONVERGED, k, still, k + 1
        if k == chunk:
            return ITERATION_LIMIT, chunk, still, chunk + 1
        for a in range(3, m):
            e[a] *= w_ori
            for j in range(n):
                jac[a, j] *= w_ori
        if not _step(method, jac, e, m, param, gain, dq, mat, v, vec):
            return NUMERICAL_ERROR, k, still, k + 1
        moved = _cap_and_saturate(q, dq, lower, upper, max_step)
        still = still + 1 if moved < STILL_THRESHOLD else 0
        if still >= stall_steps:
            return STALLED, k + 1, still, k + 1
    return ITERATION_LIMIT, chunk, still, chunk + 1  # unreachable


@jit_kernel
def jacobian_round_scratch(n):  # type: ignore[no-untyped-def]
    """One thread's scratch of :func:`jacobian_chunk`: ``(q, jacobian_work, record_work,
    empty trace)``."""
    return np.empty(n), jacobian_work(n), record_work(n), np.empty((0, 2))


@jit_counting_free
def jacobian_chunk(  # type: ignore[no-untyped-def]
    first, last, active, attempt, starts, target_pos, target_rot, pose, geometry, tol_p, tol_r,
    max_iter, method, out_q, out_best, out_codes, out_iter, out_attempts, out_done, out_ticks,
    scratch,
):  # fmt: skip
    """Targets ``active[first:last]`` of a batch round on one thread.

    The chunk kernel of :meth:`hydrolek_ik.solvers.compiled.CompiledSolver._batch_round`
    (run on slices of the round by :func:`hydrolek_ik.kernels.threads.run_round`): per
    target :func:`~hydrolek_ik.kernels.batch_rounds.load_start`, one whole
    :func:`jacobian_iterations` and :func:`~hydrolek_ik.kernels.batch_rounds.record_attempt`.
    ``method`` is ``(tuning, mode, bounds)``: the tuning tuple of
    :func:`jacobian_iterations`, the round's goal mode (:mod:`~hydrolek_ik.kernels.
    goal_rows`) and the targets' bounds ``(N, 6)``; ``scratch`` is
    :func:`jacobian_round_scratch`'s, allocated by the caller; compiled without reference counting (:data:`~hydrolek_ik.kernels.kinematics.
    jit_counting_free`: no allocation here).
    """
    q, work, rec, empty_trace = scratch
    tuning, mode, bounds = method
    for k in range(first, last):
        t0 = np.int64(cpu_cycles())
        i = active[k]
        load_start(i, starts, q)
        code, its, _, _ = jacobian_iterations(
            q, target_pos[i], target_rot[i], pose, geometry, tol_p, tol_r, max_iter,
            np.bool_(True), np.int64(0), tuning, empty_trace, work, mode, bounds[i],
        )  # fmt: skip
        record_attempt(
            i, attempt, code, its, t0, q, starts, target_pos[i], target_rot[i], pose,
            geometry, tol_p, tol_r, out_q, out_best, out_codes, out_iter, out_attempts,
            out_done, out_ticks, rec, work[0], work[1], np.bool_(True), mode, bounds[i],
        )  # fmt: skip
