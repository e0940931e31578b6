"""The compiled state-space attempt (Algorithm II), resumable in chunks of iterations.

Operation for operation the Python reference of :class:`hydrolek_ik.solvers.state_space.solver.
StateSpaceSolver` (its docstring describes the algorithm and its options): both orders of
the state update, ``A = 0`` or not, the gain-schedule cell look-up, the secant correction
of the gain, saturation, and the stall, patience and progress rules, on the tip of the
shared FK kernel (:func:`~hydrolek_ik.kernels.kinematics.fk_pose`, or on position
targets the position-only backward pass :func:`~hydrolek_ik.kernels.kinematics.
fk_position`). The matrix-vector products sum their terms left to right from ``+0.0``
(:func:`matvec`), the order of the reference's
:func:`~hydrolek_ik.solvers.state_space.step.matvec`, never a BLAS kernel's, so that on the
kernel's FK a position target gives bit-identical joints, counts and state on any IEEE-754
machine; pose targets differ in the last bits of the orientation error (Pinocchio's
``log3`` in the reference, of the product summed in this kernel's order,
:func:`~hydrolek_ik.kernels.kinematics.log3` here).

Inputs prepared once by the solver: ``table`` ``(K, n, dim)``, the effective ``B`` of each
schedule cell acting on the SI error (``K = 1``, the constant ``B``, when unscheduled);
the schedule as ``joints`` ``(J,)``, ``edges`` ``(J, E)`` (row ``s`` padded past
``counts[s]``) and ``strides`` ``(J,)`` (``J = 0`` when unscheduled); ``a`` and ``c``
``(n, n)`` with ``c`` already in SI output units, and flags for ``A = 0`` and for ``A``
and ``C`` diagonal (the presets' case: the products then need no full matrix product,
:func:`diagonal_matvec`). The attempt's running values are the
controller state ``x`` ``(n,)``, ``counters = [best score, idle iterations,
iterations since the best improved, secant cell]`` and the secant memory
(:func:`split_state`), so that the caller can run it in chunks and check its
wall-clock budget in between. Geometry is the tuple of
:func:`~hydrolek_ik.kernels.batch_rounds.geometry_arrays`. Units: m, rad.
"""

from __future__ import annotations

import math

import numpy as np

from hydrolek_ik.kernels.batch_rounds import (
    load_start,
    record_attempt,
    record_work,
    same_bits,
)
from hydrolek_ik.kernels.kinematics import (
    CONVERGED,
    ITERATION_LIMIT,
    STALLED,
    cpu_cycles,
    fk_pose,
    fk_position,
    fk_scratch,
    jit_called,
    jit_counting_free,
    jit_inline,
    jit_kernel,
    rotation_error,
)

#: Schedule rows with at most this many edges are searched by counting, longer ones by
#: bisection.
_LINEAR_EDGES = 8

#: ``counters`` layout: ``CELL`` is the schedule cell of the secant-corrected gain (-1:
#: none yet, reset at the next iteration).
BEST, IDLE, SINCE_BEST, CELL = 0, 1, 2, 3
COUNTERS_SIZE = 4

#: Smallest ``|y|^2`` (squared SI error change) for which a secant update is made (the
#: reference's is this one: :mod:`hydrolek_ik.solvers.state_space.secant`).
SECANT_FLOOR = 1e-30


@jit_inline
def task_error(  # type: ignore[no-untyped-def]
    q, target_pos, target_rot, pose, rot, trans, axes, revolute, tip_rot, tip_trans, scratch,
    pos, r, rel, vec, e, evaluate,
):  # fmt: skip
    """``Problem.error`` on the kernel's FK: writes ``e`` (3 or 6), returns the two norms.

    With ``evaluate`` False, ``(pos, r)`` already hold the tip pose of ``q``. Arrays come
    one by one, not in tuples: unpacking a tuple of arrays inside the iteration loop
    costs reference-count updates on every iteration.
    """
    if evaluate:
        if pose:  # written out, not through a helper: one inlining level (see fk_position)
            fk_pose(q, rot, trans, axes, revolute, tip_rot, tip_trans, scratch, pos, r)
        else:
            fk_position(q, rot, trans, axes, revolute, tip_trans, pos)
    e[0] = target_pos[0] - pos[0]
    e[1] = target_pos[1] - pos[1]
    e[2] = target_pos[2] - pos[2]
    pos_err = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
    ori_err = 0.0
    if pose:
        ori_err = rotation_error(target_rot, r, rel, vec)
        e[3] = vec[0]
        e[4] = vec[1]
        e[5] = vec[2]
    return pos_err, ori_err


@jit_inline
def matvec(a, x, out):  # type: ignore[no-untyped-def]
    """``out = a @ x``, each row's terms summed left to right from ``+0.0`` (no FMA).

    The fixed order of the reference's :func:`~hydrolek_ik.solvers.state_space.step.matvec`:
    IEEE-754 rounding makes the two bit-identical on any machine, whatever BLAS numpy
    loaded.
    """
    rows, m = a.shape
    for j in range(rows):
        s = 0.0
        for c in range(m):
            s = s + a[j, c] * x[c]
        out[j] = s


@jit_inline
def all_finite(x):  # type: ignore[no-untyped-def]
    """No entry of ``x`` is infinite or NaN."""
    finite = True
    for j in range(x.shape[0]):
        finite &= math.isfinite(x[j])
    return finite


@jit_inline
def diagonal_matvec(a, diagonal, x, out):  # type: ignore[no-untyped-def]
    """:func:`matvec`, faster when the caller knows ``a`` is diagonal (square).

    With finite ``x`` every off-diagonal product is an exact zero and every sum with it
    exact, so the left-to-right sum is the rounded diagonal product (``+0.0`` for a zero,
    as the sum starts from ``+0.0``); a non-finite ``x`` (``0 * inf = nan``) takes the
    full product.
    """
    if diagonal and all_finite(x):
        for j in range(x.shape[0]):
            out[j] = 0.0 + a[j, j] * x[j]
        return
    matvec(a, x, out)


@jit_inline
def _step_general(a, c, flags, x, be, x_next, dq):  # type: ignore[no-untyped-def]
    """``x(k+1) = A x + be``, ``dtheta = C x`` (either order) with full products."""
    a_zero, a_diagonal, c_diagonal, before = flags
    n = x.shape[0]
    if not before:
        diagonal_matvec(c, c_diagonal, x, dq)
    if a_zero:
        for j in range(n):
            x_next[j] = be[j]
    else:
        diagonal_matvec(a, a_diagonal, x, x_next)
        for j in range(n):
            x_next[j] = x_next[j] + be[j]
    for j in range(n):
        x[j] = x_next[j]
    if before:
        diagonal_matvec(c, c_diagonal, x, dq)


@jit_kernel
def state_space_work(n, dim):  # type: ignore[no-untyped-def]
    """Scratch of :func:`state_space_steps`: ``(fk scratch, pos, r, rel, vec, e, be, x_next,
    dq)`` for ``n`` joints and a ``dim``-row error (allocate once, reuse)."""
    return (
        fk_scratch(n), np.empty(3), np.empty((3, 3)), np.empty((3, 3)), np.empty(3),
        np.empty(dim), np.empty(n), np.empty(n), np.empty(n),
    )  # fmt: skip


@jit_kernel
def attempt_state_size(n, dim):  # type: ignore[no-untyped-def]
    """Length of an attempt's flat ``state`` (:func:`split_state`) for ``n`` joints and a
    ``dim``-row error."""
    return COUNTERS_SIZE + n * dim + dim + n


@jit_inline
def split_state(state, n, dim):  # type: ignore[no-untyped-def]
    """Views of what an attempt carries between iterations besides ``x``: ``(counters,
    (h, e_prev, prev))``, the counters, the gain in use ``(n, dim)`` (the cell's ``B``,
    secant-corrected with ``secant``), the previous error and the joints before the last
    step. One flat array, so that Python passes one array per solve."""
    h_end = COUNTERS_SIZE + n * dim
    counters = state[:COUNTERS_SIZE]
    h = state[COUNTERS_SIZE:h_end].reshape((n, dim))
    return counters, (h, state[h_end : h_end + dim], state[h_end + dim : h_end + dim + n])


@jit_inline
def start_attempt(x, counters):  # type: ignore[no-untyped-def]
    """An attempt's start: ``x = 0``, no best score yet, no idle iterations, no secant cell."""
    for j in range(x.shape[0]):
        x[j] = 0.0
    counters[BEST] = np.inf
    counters[IDLE] = 0.0
    counters[SINCE_BEST] = 0.0
    counters[CELL] = -1.0


@jit_kernel
def state_space_iterations(  # type: ignore[no-untyped-def]
    q, target_pos, target_rot, pose, geometry, table, joints, edges, counts, strides, a, c,
    a_zero, a_diagonal, c_diagonal, before, stall_limit, patience, secant, keep, tol_p, tol_r,
    x, state, first, last, max_iter, trace,
):  # fmt: skip
    """:func:`state_space_steps` on fresh scratch (one solve's chunk of iterations).

    ``state`` (:func:`attempt_state_size`, :func:`split_state`) holds what the attempt
    carries between chunks besides ``x``. With ``first == 0`` the attempt starts: ``x``
    and the counters are reset here (``x = 0``, no best, no cell). The iterations run in
    :func:`_iterations_on`, without reference counting, as a batch chunk's do.
    """
    n = q.shape[0]
    dim = table.shape[2]
    counters, memory = split_state(state, n, dim)
    method = (
        table, joints, edges, counts, strides, a, c, a_zero, a_diagonal, c_diagonal, before,
        stall_limit, patience, secant, keep,
    )  # fmt: skip
    return _iterations_on(
        q, target_pos, target_rot, pose, geometry, method, tol_p, tol_r, x, counters,
        memory, first, last, max_iter, trace, state_space_work(n, dim),
    )  # fmt: skip


@jit_counting_free
def _iterations_on(  # type: ignore[no-untyped-def]
    q, target_pos, target_rot, pose, geometry, method, tol_p, tol_r, x, counters, memory,
    first, last, max_iter, trace, work,
):  # fmt: skip
    """:func:`state_space_iterations` on the scratch its caller allocated (no reference
    counting: :data:`~hydrolek_ik.kernels.kinematics.jit_counting_free`; no allocation)."""
    (
        table, joints, edges, counts, strides, a, c, a_zero, a_diagonal, c_diagonal, before,
        stall_limit, patience, secant, keep,
    ) = method  # fmt: skip
    if first == 0:
        start_attempt(x, counters)
    return state_space_steps_called(
        q, target_pos, target_rot, pose, geometry, table, joints, edges, counts, strides, a, c,
        a_zero, a_diagonal, c_diagonal, before, (stall_limit, patience, secant, keep), tol_p,
        tol_r, x, counters, memory, first, last, max_iter, trace, np.bool_(False), work,
    )  # fmt: skip


@jit_inline
def schedule_cell(q, joints, edges, counts, strides):  # type: ignore[no-untyped-def]
    """The gain-schedule cell of ``q``: per scheduled joint Python's ``bisect_right`` of its
    value in its edges, combined with ``strides`` (0 when unscheduled)."""
    cell = 0
    for s in range(joints.shape[0]):
        value = q[joints[s]]
        lo = 0
        hi = counts[s]
        if hi <= _LINEAR_EDGES:
            # The edges not above the value, counted without branches (the same index as
            # bisection for strictly increasing edges, NaN included: every comparison
            # false, as bisect_right's).
            for m in range(hi):
                lo += not (value < edges[s, m])
        else:
            while lo < hi:
                mid = (lo + hi) // 2
                if value < edges[s, mid]:
                    hi = mid
                else:
                    lo = mid + 1
        cell += strides[s] * lo
    return cell


@jit_inline
def load_gain(h, table, cell):  # type: ignore[no-untyped-def]
    """The gain in use becomes cell ``cell``'s ``B`` (the secant correction's reset)."""
    for j in range(h.shape[0]):
        for i in range(h.shape[1]):
            h[j, i] = table[cell, j, i]


@jit_inline
def secant_correct(h, e_prev, e, q, prev):  # type: ignore[no-untyped-def]
    """:func:`hydrolek_ik.solvers.state_space.secant.secant_update` of ``h`` in place, with
    ``y = e_prev - e`` and ``step = q - prev``: the same sums in the same order (written out
    on scalars for a 3-row error). ``e_prev`` may be overwritten (the caller renews it)."""
    n, dim = h.shape
    if dim == 3:
        y0, y1, y2 = e_prev[0] - e[0], e_prev[1] - e[1], e_prev[2] - e[2]
        yy = ((0.0 + y0 * y0) + y1 * y1) + y2 * y2
        if yy > SECANT_FLOOR:
            w0, w1, w2 = y0 / yy, y1 / yy, y2 / yy
            for j in range(n):
                res = (q[j] - prev[j]) - (((0.0 + h[j, 0] * y0) + h[j, 1] * y1) + h[j, 2] * y2)
                h[j, 0] = h[j, 0] + res * w0
                h[j, 1] = h[j, 1] + res * w1
                h[j, 2] = h[j, 2] + res * w2
        return
    yy = 0.0
    for i in range(dim):
        e_prev[i] = e_prev[i] - e[i]  # y, in place until e_prev is renewed
        yy += e_prev[i] * e_prev[i]
    if yy > SECANT_FLOOR:
        for j in range(n):
            hy = 0.0
            for i in range(dim):
                hy += h[j, i] * e_prev[i]
            res = (q[j] - prev[j]) - hy
            for i in range(dim):
                h[j, i] = h[j, i] + res * (e_prev[i] / yy)


@jit_inline
def gain_times_error(h, e, be):  # type: ignore[no-untyped-def]
    """``be = h e`` in :func:`matvec`'s order (written out on scalars for a 3-row error)."""
    if h.shape[1] == 3:
        e0, e1, e2 = e[0], e[1], e[2]
        for j in range(h.shape[0]):
            be[j] = ((0.0 + h[j, 0] * e0) + h[j, 1] * e1) + h[j, 2] * e2
    else:
        matvec(h, e, be)


@jit_inline
def controller_step(a, c, flags, x, be, x_next, dq):  # type: ignore[no-untyped-def]
    """``x(k+1) = A x + be`` and ``dtheta = C x`` (before or after the update, ``flags``'
    last entry), elementwise when ``A`` (or zero) and ``C`` are diagonal and ``x`` is
    finite (the products then round as :func:`matvec` does), else full products."""
    a_zero, a_diagonal, c_diagonal, before = flags
    n = x.shape[0]
    if not ((a_zero or a_diagonal) and c_diagonal and all_finite(x)):
        _step_general(a, c, flags, x, be, x_next, dq)
        return
    finite = True
    for j in range(n):
        xj = x[j]
        if not before:
            dq[j] = 0.0 + c[j, j] * xj
        xj = be[j] if a_zero else (0.0 + a[j, j] * xj) + be[j]
        x[j] = xj
        finite &= xj - xj == 0.0
    if before and finite:
        for j in range(n):
            dq[j] = 0.0 + c[j, j] * x[j]
    elif before:
        matvec(c, x, dq)


@jit_inline
def saturated_step(q, dq, prev, lower, upper):  # type: ignore[no-untyped-def]
    """``prev = q``, then ``q = clip(q + dq, lower, upper)``."""
    for j in range(q.shape[0]):
        prev[j] = q[j]
        v = q[j] + dq[j]
        if v < lower[j]:
            v = lower[j]
        elif v > upper[j]:
            v = upper[j]
        q[j] = v


@jit_inline
def idle_step(q, prev, dq):  # type: ignore[no-untyped-def]
    """Whether the last step was idle: nothing moved (largest change below 1e-12, NaN
    counting as a move, as numpy's max propagates it) or a joint was held at a limit."""
    moved = 0.0
    held = False
    for j in range(q.shape[0]):
        d = abs(q[j] - prev[j])
        if d > moved or d != d:
            moved = d
        if dq[j] != 0.0 and q[j] == prev[j]:
            held = True
    return moved < 1e-12 or held


@jit_inline
def record_error(trace, rows, pos_err, ori_err, pose):  # type: ignore[no-untyped-def]
    """Row ``rows`` of ``trace`` (when tracing) is ``(position, orientation or nan)``;
    returns the rows written so far."""
    if trace.shape[0] == 0:
        return rows
    trace[rows, 0] = pos_err
    trace[rows, 1] = ori_err if pose else np.nan
    return rows + 1


@jit_inline
def state_space_steps(  # type: ignore[no-untyped-def]
    q, target_pos, target_rot, pose, geometry, table, joints, edges, counts, strides, a, c,
    a_zero, a_diagonal, c_diagonal, before, rules, tol_p, tol_r, x, counters, memory, first,
    last, max_iter, trace, start_known, work,
):  # fmt: skip
    """Iterations ``first .. last - 1`` (``q``, ``x``, ``counters`` and ``memory`` updated in place).

    Returns ``(code, iterations, rows)``: CONVERGED at the iteration whose error is within
    tolerance, STALLED after the iteration that exhausted ``stall_limit`` or ``patience``,
    ITERATION_LIMIT with ``iterations = last`` when the chunk ran out (the attempt goes
    on if ``last < max_iter``; at ``max_iter`` the final joints are checked once more
    and may still converge). ``trace`` (``(0, 2)`` for none, else at least
    ``last - first + 1`` rows) receives ``(position, orientation or nan)`` of every error
    evaluation; ``rows`` is how many were written. With ``start_known``, ``work``'s tip
    pose (``work[1]``, ``work[2]``) already holds that of ``q`` and the first iteration
    does not compute it (:func:`load_start_pose`). ``rules`` is ``(stall_limit, patience,
    secant, keep)``, one argument so that a call stays under the 30 positional arguments
    above which CPython passes them as ``*args``, which Numba's inliner refuses. The gain
    in use is ``memory``'s ``h`` (:func:`split_state`): the cell's ``B``, loaded when the
    cell differs from ``counters[CELL]``, and with ``secant`` otherwise corrected
    (:func:`secant_correct`); an iteration improves when its score is below ``keep``
    (``1 - min_improvement``) times the best. The helpers are inlined into a caller
    compiled without reference counting, so that passing arrays to them costs nothing.
    """
    rot, trans, axes, revolute, tip_rot, tip_trans, lower, upper = geometry
    flags = (a_zero, a_diagonal, c_diagonal, before)
    scratch, pos, r, rel, vec, e, be, x_next, dq = work  # from state_space_work
    h, e_prev, prev = memory  # from split_state
    stall_limit, patience, secant, keep = rules
    best, idle, since = counters[BEST], counters[IDLE], counters[SINCE_BEST]
    last_cell = counters[CELL]
    rows = 0
    code = ITERATION_LIMIT
    k_end = last
    for k in range(first, last):
        pos_err, ori_err = task_error(
            q, target_pos, target_rot, pose, rot, trans, axes, revolute, tip_rot, tip_trans,
            scratch, pos, r, rel, vec, e, k > first or not start_known,
        )  # fmt: skip
        rows = record_error(trace, rows, pos_err, ori_err, pose)
        if pos_err <= tol_p and (not pose or ori_err <= tol_r):
            code, k_end = CONVERGED, k
            break
        score = pos_err + ori_err if pose else pos_err
        improved = score < best * keep
        if score < best:  # not min(): a NaN score leaves the best as it is
            best = score
        cell = schedule_cell(q, joints, edges, counts, strides)
        if cell != last_cell:
            load_gain(h, table, cell)
            last_cell = cell
        elif secant:
            secant_correct(h, e_prev, e, q, prev)
        if secant:
            for i in range(e.shape[0]):
                e_prev[i] = e[i]
        gain_times_error(h, e, be)
        controller_step(a, c, flags, x, be, x_next, dq)
        saturated_step(q, dq, prev, lower, upper)
        if improved:
            idle = since = 0.0
            continue
        since += 1.0
        if since >= patience:
            code, k_end = STALLED, k + 1
            break
        idle = idle + 1.0 if idle_step(q, prev, dq) else 0.0
        if idle >= stall_limit:
            code, k_end = STALLED, k + 1
            break
    counters[BEST], counters[IDLE], counters[SINCE_BEST] = best, idle, since
    counters[CELL] = last_cell
    if code == ITERATION_LIMIT and last >= max_iter:  # the reference's final check
        pos_err, ori_err = task_error(
            q, target_pos, target_rot, pose, rot, trans, axes, revolute, tip_rot, tip_trans,
            scratch, pos, r, rel, vec, e, True,
        )  # fmt: skip
        rows = record_error(trace, rows, pos_err, ori_err, pose)
        if pos_err <= tol_p and (not pose or ori_err <= tol_r):
            code = CONVERGED
        k_end = max_iter
    return code, k_end, rows


#: :func:`state_space_steps` compiled once for the single solve
#: (:func:`~hydrolek_ik.kernels.kinematics.jit_called`); the batch chunk inlines it.
state_space_steps_called = jit_called(state_space_steps)


@jit_kernel
def start_pose_cache(n):  # type: ignore[no-untyped-def]
    """Scratch of :func:`load_start_pose`: ``(q, pos, rot)``, ``q`` NaN (empty)."""
    return np.full(n, np.nan), np.empty(3), np.empty((3, 3))


@jit_inline
def load_start_pose(q, geometry, pose, cache, work):  # type: ignore[no-untyped-def]
    """Tip pose at ``q`` into ``work``'s ``(pos, r)`` (:func:`state_space_work`).

    Taken from ``cache`` (:func:`start_pose_cache`) when ``q`` equals the configuration
    it holds, bit for bit, else computed and cached: a batch round's targets mostly share
    their start, so a chunk evaluates it once (the same numbers either way).
    """
    rot, trans, axes, revolute, tip_rot, tip_trans, _, _ = geometry
    cq, cpos, cr = cache
    n = q.shape[0]
    if not same_bits(q, cq):
        if pose:
            fk_pose(q, rot, trans, axes, revolute, tip_rot, tip_trans, work[0], cpos, cr)
        else:
            fk_position(q, rot, trans, axes, revolute, tip_trans, cpos)
        for j in range(n):
            cq[j] = q[j]
    pos, r = work[1], work[2]
    for a in range(3):
        pos[a] = cpos[a]
        for b in range(3):
            r[a, b] = cr[a, b]


@jit_kernel
def state_space_round_scratch(n, memory):  # type: ignore[no-untyped-def]
    """One thread's scratch of :func:`state_space_chunk` for ``n`` joints and a gain table
    with ``memory`` inputs: ``(q, x, counters, state_space_work, record_work,
    start_pose_cache, empty trace, memory)``."""
    counters, secant_memory = split_state(np.empty(attempt_state_size(n, memory)), n, memory)
    return (
        np.empty(n), np.empty(n), counters, state_space_work(n, memory), record_work(n),
        start_pose_cache(n), np.empty((0, 2)), secant_memory,
    )  # fmt: skip


@jit_counting_free
def state_space_chunk(  # type: ignore[no-untyped-def]
    first, last, active, attempt, starts, target_pos, target_rot, pose, geometry, tol_p, tol_r,
    max_iter, method, out_q, out_best, out_codes, out_iter, out_attempts, out_done, out_ticks,
    scratch,
):  # fmt: skip
    """Targets ``active[first:last]`` of a batch round on one thread.

    The chunk kernel of :meth:`hydrolek_ik.solvers.compiled.CompiledSolver._batch_round`
    (run on slices of the round by :func:`hydrolek_ik.kernels.threads.run_round`); per
    target: :func:`~hydrolek_ik.kernels.batch_rounds.load_start` and its tip pose
    (:func:`load_start_pose`, shared by the slice's targets with the same start), one
    whole attempt of :func:`state_space_steps`, then :func:`~hydrolek_ik.kernels.
    batch_rounds.record_attempt` (the bookkeeping of :meth:`Solver.solve`). ``method`` is
    the round's ``(table, joints, edges, counts, strides, a, c, a_zero, a_diagonal,
    c_diagonal, before, stall_limit, patience, secant, keep)``, ``scratch``
    :func:`state_space_round_scratch`'s, allocated by the caller; compiled without
    reference counting (:data:`~hydrolek_ik.kernels.kinematics.jit_counting_free`: no
    allocation here).
    """
    (
        table, joints, edges, counts, strides, a, c, a_zero, a_diagonal, c_diagonal, before,
        stall_limit, patience, secant, keep,
    ) = method  # fmt: skip
    q, x, counters, work, rec, cache, no_trace, memory = scratch
    rules = (stall_limit, patience, secant, keep)
    for k in range(first, last):
        t0 = np.int64(cpu_cycles())
        i = active[k]
        start_attempt(x, counters)
        load_start(i, starts, q)
        load_start_pose(q, geometry, pose, cache, work)
        code, iterations, _ = state_space_steps(
            q, target_pos[i], target_rot[i], pose, geometry, table, joints, edges, counts,
            strides, a, c, a_zero, a_diagonal, c_diagonal, before, rules, tol_p, tol_r, x,
            counters, memory, np.int64(0), max_iter, max_iter, no_trace, np.bool_(True), work,
        )  # fmt: skip
        record_attempt(
            i, attempt, code, iterations, t0, q, starts, target_pos[i], target_rot[i],
            pose, geometry, tol_p, tol_r, out_q, out_best, out_codes, out_iter,
            out_attempts, out_done, out_ticks, rec, work[1], work[2], np.bool_(True), np.int64(pose), rec[3],
        )  # fmt: skip
