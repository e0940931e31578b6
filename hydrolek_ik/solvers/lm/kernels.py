"""The compiled Levenberg-Marquardt attempt of ``lm`` and its batch-round chunk kernel.

Built on the shared serial-chain kernel (:mod:`hydrolek_ik.kernels.kinematics`); the
solver class (:mod:`hydrolek_ik.solvers.lm.solver`) wraps these with validation, restarts and the
Pinocchio re-check. Units: m, rad.
"""

from __future__ import annotations

import math

import numpy as np

from hydrolek_ik.kernels.batch_rounds import (
    geometry_views,
    load_start,
    record_attempt,
    record_work,
    same_bits,
    tip_error,
)
from hydrolek_ik.kernels.goal_rows import AXIS_GOAL, POSE_GOAL, goal_rows
from hydrolek_ik.kernels.kinematics import (
    CONVERGED,
    ITERATION_LIMIT,
    NUMERICAL_ERROR,
    STALLED,
    cpu_cycles,
    fk_jacobian_work,
    fk_work,
    jit_called,
    jit_counting_free,
    jit_inline,
    jit_kernel,
)


@jit_inline
def _damped_step(jac, e, m, damping, dq, lhs, y, w):  # type: ignore[no-untyped-def]
    """``dq = W J^T (J W J^T + damping I)^-1 e`` for the first ``m`` rows (Cholesky), ``W =
    diag(w)`` the joint weights of :func:`_joint_weights`. False on failure."""
    n = jac.shape[1]
    for a in range(m):
        for b in range(a + 1):
            s = 0.0
            for k in range(n):
                s += jac[a, k] * w[k] * jac[b, k]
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
        dq[k] = w[k] * s
    return True


@jit_inline
def _joint_weights(q, jac, e, m, lower, upper, limit_weight, scaling, w):  # type: ignore[no-untyped-def]
    """Joint weights ``w`` of the step ``W J^T (J W J^T + damping I)^-1 e``, ``W = diag(w)``.

    ``w_j = s_j * l_j``, both 1 when ``scaling`` and ``limit_weight`` are 0:

    * ``s_j = (c / max(c_j, 1e-6 c))^scaling``, ``c_j = |J_j|^2`` the squared norm of
      column ``j`` (its first ``m`` rows), ``c`` their mean: the joint-space damping
      ``diag(c_j^scaling)`` between Levenberg's identity (0) and Marquardt's ``diag(J^T
      J)`` (1), scale-free. A joint that moves the tip little (the first joint while
      the tip passes near its axis) then takes a larger share of the step than in the
      plain damped step, where the joints with the longest lever arms take nearly all
      of a large error.
    * ``l_j = 1 / (1 + limit_weight |dH/dq_j|)`` for a joint whose descent direction
      ``(J^T e)_j`` points toward its nearer limit, else 1: the weighted least norm of
      Chan and Dubey (1995), ``H = sum (u - l)^2 / (4 (u - q)(q - l))``; 0 at the limit.
    """
    n = q.shape[0]
    for j in range(n):
        w[j] = 1.0
    if scaling > 0.0:
        mean = 0.0
        for j in range(n):
            c = 0.0
            for a in range(m):
                c += jac[a, j] * jac[a, j]
            w[j] = c
            mean += c
        mean /= n
        if mean > 0.0:
            for j in range(n):
                ratio = mean / max(w[j], 1e-6 * mean)
                w[j] = math.sqrt(ratio) if scaling == 0.5 else ratio**scaling
        else:
            for j in range(n):
                w[j] = 1.0
    if limit_weight <= 0.0:
        return
    for j in range(n):
        span = upper[j] - lower[j]
        side = 2.0 * q[j] - upper[j] - lower[j]
        if span <= 0.0 or side == 0.0:
            continue
        s = 0.0
        for a in range(m):
            s += jac[a, j] * e[a]
        if s * side <= 0.0:
            continue
        d = (upper[j] - q[j]) * (q[j] - lower[j])
        dd = d * d
        if dd <= 0.0:
            w[j] = 0.0
        else:
            w[j] *= 1.0 / (1.0 + limit_weight * span * span * abs(side) / (4.0 * dd))


#: splitmix64's constants (Steele, Lea and Flood, 2014): the escape's generator.
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1, _MIX2 = np.uint64(0xBF58476D1CE4E5B9), np.uint64(0x94D049BB133111EB)
#: Scale of the numbers hashed for the escape's seed: ``floor(v * 2^32)``, exact.
_HASH_SCALE = 4294967296.0


@jit_inline
def _mix(z):  # type: ignore[no-untyped-def]
    """splitmix64's finaliser of the uint64 ``z``."""
    z = (z ^ (z >> np.uint64(30))) * _MIX1
    z = (z ^ (z >> np.uint64(27))) * _MIX2
    return z ^ (z >> np.uint64(31))


@jit_inline
def _escape(q, target_pos, lower, upper, scale, iteration):  # type: ignore[no-untyped-def]
    """Move ``q`` (a stalled configuration) to ``mid + scale * span * (2 u - 1)``, joint by
    joint, ``u`` in [0, 1) from splitmix64 seeded by the target position (``floor(v *
    2^32)`` of each coordinate, exact) and the attempt's ``iteration`` of the stall:
    deterministic, another point for each escape. Joints without a finite range keep
    their value."""
    z = np.uint64(iteration)
    for a in range(3):
        z = _mix(z + _GOLDEN + np.uint64(np.int64(math.floor(target_pos[a] * _HASH_SCALE))))
    for j in range(q.shape[0]):
        z = _mix(z + _GOLDEN)
        u = float(z >> np.uint64(11)) * (1.0 / 9007199254740992.0)
        span = upper[j] - lower[j]
        if math.isfinite(span):
            q[j] = 0.5 * (lower[j] + upper[j]) + scale * span * (2.0 * u - 1.0)


@jit_kernel
def lm_work(n):  # type: ignore[no-untyped-def]
    """Scratch of :func:`lm_iterations` for ``n`` joints (allocate once, reuse per attempt)."""
    return (
        np.empty(3), np.empty(3), np.empty((3, 3)), np.empty((3, 3)), np.empty((6, n)),
        np.empty(6), np.empty(n), np.empty(n), np.empty((6, 6)), np.empty(6), fk_work(n),
        np.empty(n),
    )  # fmt: skip


@jit_kernel
def lm_attempt(  # type: ignore[no-untyped-def]
    q, target_pos, target_rot, pose, packed, tol_p, tol_r, max_iter, tuning, trace,
    checkpoint, since, goal,
):  # fmt: skip
    """:func:`lm_iterations` of one solve, on fresh scratch and the geometry of
    :func:`~hydrolek_ik.kernels.batch_rounds.packed_geometry` (one array to unbox).

    ``goal`` is ``(mode, bounds)``: a mode of :mod:`hydrolek_ik.kernels.goal_rows` and the
    six bounds of a bounded goal (read only by that mode; an axis goal's direction is the
    z column of ``target_rot``)."""
    return _lm_attempt_on(
        q, target_pos, target_rot, pose, packed, tol_p, tol_r, max_iter, tuning, trace,
        checkpoint, since, goal, lm_work(q.shape[0]),
    )  # fmt: skip


@jit_counting_free
def _lm_attempt_on(  # type: ignore[no-untyped-def]
    q, target_pos, target_rot, pose, packed, tol_p, tol_r, max_iter, tuning, trace,
    checkpoint, since, goal, work,
):  # fmt: skip
    """:func:`lm_attempt` on the scratch ``work`` its caller allocated (no reference
    counting: :data:`~hydrolek_ik.kernels.kinematics.jit_counting_free`)."""
    mode, bounds = goal
    return lm_iterations_called(
        q, target_pos, target_rot, pose, geometry_views(packed), tol_p, tol_r, max_iter,
        tuning, trace, checkpoint, since, np.bool_(False), work, mode, bounds,
    )  # fmt: skip


@jit_inline
def lm_iterations(  # type: ignore[no-untyped-def]
    q, target_pos, target_rot, pose, geometry, tol_p, tol_r, max_iter, tuning, trace,
    checkpoint, since, start_known, work, mode, bounds,
):  # fmt: skip
    """Up to ``max_iter`` LM iterations from ``q`` (updated in place).

    The algorithm of :mod:`hydrolek_ik.solvers.lm.solver` (and of its Python reference
    :meth:`~hydrolek_ik.solvers.lm.solver.LMSolver._reference_attempt`): damping
    ``w_err * |e|^2 / 2 + bias``, the joints weighted by :func:`_joint_weights` (the
    column scaling and the damping of motion toward a limit, the latter fading in
    proportion to the error once it is below ``fade`` [m]; ``scaling`` and
    ``limit_weight`` 0: the plain step), the step capped at ``max_step``, saturation at
    the limits, joints blocked by a limit dropped and the step re-solved, and a stall
    when the error has neither shrunk by ``progress_ratio`` nor fallen by
    ``progress_step`` [m] within ``patience`` iterations. Unless the goal is a full pose, a
    stall with more than ``patience`` of the attempt's ``limit`` iterations left (0: this
    call's ``max_iter``; ``offset`` iterations came before this call) is an escape instead
    (:func:`_escape`; ``escape`` 0: none): the attempt goes on from a configuration drawn
    around the mid-range, its stall state reset; not for a target farther than ``radius``
    [m] from the base (out of reach). ``geometry``: the tuple of
    :func:`~hydrolek_ik.kernels.batch_rounds.geometry_arrays`, ``tuning``: ``(w_ori,
    w_err, bias, max_step, patience, progress_ratio, progress_step, limit_weight,
    scaling, fade, escape, offset, limit, radius)``, ``trace``
    is ``(k, 2)`` (position, orientation error per iteration) or ``(0, 2)``. The stall
    state ``(checkpoint, since)`` (start: ``(inf, 0)``) carries over between calls.
    ``work`` is scratch from :func:`lm_work`; with ``start_known`` its tip position,
    rotation and Jacobian (``work[0]``, ``work[2]``, ``work[4]``) already hold those of
    ``q`` (:func:`load_start_evaluation`) and the first iteration does not compute them.
    ``mode`` (:mod:`hydrolek_ik.kernels.goal_rows`) is the goal's kind: for an axis or a
    bounded goal (``pose`` True, 6 rows) :func:`~hydrolek_ik.kernels.goal_rows.goal_rows`
    makes the rows and says when the goal is reached; ``bounds`` (6,) is read only then.

    Returns:
        ``(status, iterations, checkpoint, since)``.
    """
    rot, trans, axes, revolute, tip_rot, tip_trans, lower, upper = geometry
    w_ori, w_err, bias, max_step, patience, progress_ratio, progress_step = tuning[:7]
    limit_weight, scaling, fade, escape, offset, limit, radius = tuning[7:]
    left = (limit if limit > 0 else max_iter) - offset - patience  # escape while k < left
    tx, ty, tz = target_pos[0], target_pos[1], target_pos[2]
    escapes = (
        escape > 0.0 and mode != POSE_GOAL and math.sqrt(tx * tx + ty * ty + tz * tz) <= radius
    )
    n = q.shape[0]
    m = 6 if pose else 3
    pos, vec, r, rel, jac, e, dq, q_new, lhs, y, fkw, w = work
    record = trace.shape[0] > 0
    for k in range(max_iter):
        if k > 0 or not start_known:
            fk_jacobian_work(q, rot, trans, axes, revolute, tip_rot, tip_trans, pos, r, jac, fkw)
        pos_err, ori_err = tip_error(pos, r, target_pos, target_rot, pose, e, rel, vec)
        reached = False
        if mode >= AXIS_GOAL:
            pos_err, ori_err, reached = goal_rows(
                mode, pos, r, target_pos, target_rot, bounds, tol_p, tol_r, e, jac, rel, vec
            )
        elif pos_err <= tol_p and (not pose or ori_err <= tol_r):
            reached = True
        _weight_rotation_rows(e, jac, m, w_ori)
        if record and k < trace.shape[0]:
            trace[k, 0] = pos_err
            trace[k, 1] = ori_err if pose else np.nan
        if not (math.isfinite(pos_err) and math.isfinite(ori_err)):
            return NUMERICAL_ERROR, k, checkpoint, since
        if reached:
            return CONVERGED, k, checkpoint, since
        err = pos_err + ori_err * w_ori
        if err < checkpoint * progress_ratio or (
            progress_step > 0.0 and err < checkpoint - progress_step
        ):
            checkpoint = err
            since = 0
        else:
            since += 1
            if since >= patience:
                if not (escapes and k < left):
                    return STALLED, k, checkpoint, since
                _escape(q, target_pos, lower, upper, escape, offset + k)
                checkpoint, since = np.inf, 0
                continue
        sq = 0.0
        for a in range(m):
            sq += e[a] * e[a]
        damping = w_err * 0.5 * sq + bias
        near = limit_weight if fade <= 0.0 else limit_weight * min(1.0, err / fade)
        _joint_weights(q, jac, e, m, lower, upper, near, scaling, w)
        if not _damped_step(jac, e, m, damping, dq, lhs, y, w):
            return NUMERICAL_ERROR, k, checkpoint, since
        if _cap_and_clip(q, dq, lower, upper, max_step, q_new) and _drop_blocked(
            q, dq, lower, upper, jac, m
        ):  # joints blocked by a limit dropped, the step solved again
            if not _damped_step(jac, e, m, damping, dq, lhs, y, w):
                return NUMERICAL_ERROR, k, checkpoint, since
            _cap_and_clip(q, dq, lower, upper, max_step, q_new)
        for j in range(n):
            q[j] = q_new[j]
    return ITERATION_LIMIT, max_iter, checkpoint, since


#: :func:`lm_iterations` compiled once for the single solve and the tracking loop
#: (:func:`~hydrolek_ik.kernels.kinematics.jit_called`); the batch chunk inlines it.
lm_iterations_called = jit_called(lm_iterations)


@jit_inline
def _weight_rotation_rows(e, jac, m, w_ori):  # type: ignore[no-untyped-def]
    """The rotation rows ``3..m`` of the error and the Jacobian times ``w_ori``, in place."""
    for a in range(3, m):
        e[a] *= w_ori
        for j in range(jac.shape[1]):
            jac[a, j] *= w_ori


@jit_inline
def _drop_blocked(q, dq, lower, upper, jac, m):  # type: ignore[no-untyped-def]
    """Zero the Jacobian columns of joints at a limit that ``dq`` pushes further; True if any."""
    blocked = False
    for j in range(q.shape[0]):
        if (q[j] <= lower[j] and dq[j] < 0.0) or (q[j] >= upper[j] and dq[j] > 0.0):
            blocked = True
            for a in range(m):
                jac[a, j] = 0.0
    return blocked


@jit_inline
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


@jit_kernel
def start_cache(n):  # type: ignore[no-untyped-def]
    """Scratch of :func:`load_start_evaluation`: ``(q, pos, rot, jac)``, ``q`` NaN (empty)."""
    return np.full(n, np.nan), np.empty(3), np.empty((3, 3)), np.empty((6, n))


@jit_inline
def load_start_evaluation(q, geometry, cache, work):  # type: ignore[no-untyped-def]
    """Tip position, rotation and Jacobian at ``q`` into ``work`` (:func:`lm_work`).

    Taken from ``cache`` (:func:`start_cache`) when ``q`` equals the configuration it
    holds, bit for bit, else computed and cached: the targets of a batch round mostly
    share their start (the mid-range, or the round's shared restart), so one chunk of a
    round evaluates it once instead of once per target (the same numbers either way).
    """
    rot, trans, axes, revolute, tip_rot, tip_trans, _, _ = geometry
    cq, cpos, cr, cjac = cache
    n = q.shape[0]
    if not same_bits(q, cq):
        fk_jacobian_work(
            q, rot, trans, axes, revolute, tip_rot, tip_trans, cpos, cr, cjac, work[10]
        )  # fmt: skip
        for j in range(n):
            cq[j] = q[j]
    pos, r, jac = work[0], work[2], work[4]
    for a in range(3):
        pos[a] = cpos[a]
        for b in range(3):
            r[a, b] = cr[a, b]
    for a in range(6):
        for j in range(n):
            jac[a, j] = cjac[a, j]


@jit_kernel
def lm_round_scratch(n):  # type: ignore[no-untyped-def]
    """One thread's scratch of :func:`lm_chunk`: ``(q, lm_work, record_work, start_cache,
    empty trace)``."""
    return np.empty(n), lm_work(n), record_work(n), start_cache(n), np.empty((0, 2))


@jit_counting_free
def lm_chunk(  # type: ignore[no-untyped-def]
    first, last, active, attempt, starts, target_pos, target_rot, pose, geometry, tol_p, tol_r,
    max_iter, method, out_q, out_best, out_status, out_iter, out_attempts, out_done, out_ticks,
    scratch,
):  # fmt: skip
    """Targets ``active[first:last]`` of a batch round on one thread, no allocation.

    The chunk kernel of :meth:`hydrolek_ik.solvers.compiled.CompiledSolver._batch_round`
    (run on slices of the round by :func:`hydrolek_ik.kernels.threads.run_round`): per
    target, the start of :func:`~hydrolek_ik.kernels.batch_rounds.load_start` and its
    evaluation (:func:`load_start_evaluation`, shared by the slice's targets with the same
    start), one whole :func:`lm_iterations`, and the bookkeeping of
    :func:`~hydrolek_ik.kernels.batch_rounds.record_attempt`. ``method`` is ``(tuning,
    mode, bounds)``: the tuning tuple of :func:`lm_iterations`, the round's goal mode
    (:mod:`~hydrolek_ik.kernels.goal_rows`) and the targets' bounds ``(N, 6)``; ``scratch`` is :func:`lm_round_scratch`'s, allocated
    by the caller; compiled without reference counting (:data:`~hydrolek_ik.kernels.kinematics.
    jit_counting_free`): the reference-count updates of the arrays handed to the inlined
    helpers would otherwise be most of a converged target's cost.
    """
    q, work, rec, cache, empty_trace = scratch
    tuning, mode, bounds = method
    for k in range(first, last):
        t0 = np.int64(cpu_cycles())
        i = active[k]
        load_start(i, starts, q)
        load_start_evaluation(q, geometry, cache, work)
        st, its, _, _ = lm_iterations(
            q, target_pos[i], target_rot[i], pose, geometry, tol_p, tol_r, max_iter,
            tuning, empty_trace, np.inf, np.int64(0), np.bool_(True), work, mode, bounds[i],
        )  # fmt: skip
        record_attempt(
            i, attempt, st, its, t0, q, starts, target_pos[i], target_rot[i], pose,
            geometry, tol_p, tol_r, out_q, out_best, out_status, out_iter, out_attempts,
            out_done, out_ticks, rec, work[0], work[2], np.bool_(True), mode, bounds[i],
        )  # fmt: skip
