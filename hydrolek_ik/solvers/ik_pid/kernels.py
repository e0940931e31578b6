"""The compiled IK-PID attempt (Algorithm I), resumable in chunks of passes.

Operation for operation the Python reference of :class:`hydrolek_ik.solvers.ik_pid.solver.
IKPIDSolver` (its docstring describes the algorithm): the same joint order, PID terms,
three-way trial with saturation and tie rules, stopping rules and floating-point
expressions, on the tip of the shared FK kernel (:func:`~hydrolek_ik.kernels.
kinematics.fk_pose`, or on position targets the position-only backward pass
:func:`~hydrolek_ik.kernels.kinematics.fk_position`). On that FK a position target gives
bit-identical joints and counts; pose targets differ in the last bits of the orientation error (the reference
takes it from Pinocchio's ``log3`` of the product in the kernel's sum order, the kernel from
:func:`~hydrolek_ik.kernels.kinematics.log3`).

:func:`ik_pid_chunk` runs whole attempts for a slice of a batch round's targets on one
thread (a round of :meth:`hydrolek_ik.solvers.compiled.CompiledSolver.solve_batch`). Geometry is
the tuple of :func:`~hydrolek_ik.kernels.batch_rounds.geometry_arrays`.

The attempt's running values live in a small ``state`` array so that the caller can run
it in chunks of passes and check its wall-clock budget in between:
``state = [err, pos_err, ori_err, prev_err, sigma, joint_moves]`` (the error ``|e|`` in
solver units, the position [m] and orientation [rad] errors of the current joints, the
PID's previous error and running sum, and the number of joint moves so far).
Units: joints in rad or m; ``scale`` converts a PID step (solver units) to them.
"""

from __future__ import annotations

import math

import numpy as np

from hydrolek_ik.kernels.batch_rounds import (
    load_start,
    record_attempt,
    record_work,
)
from hydrolek_ik.kernels.kinematics import (
    CONVERGED,
    ITERATION_LIMIT,
    STALLED,
    cpu_cycles,
    fk_pose,
    fk_position,
    fk_scratch,
    jit_inline,
    jit_kernel,
    rotation_error,
)

#: ``state`` layout.
ERR, POS, ORI, PREV, SIGMA, MOVES = 0, 1, 2, 3, 4, 5
STATE_SIZE = 6


@jit_kernel
def new_work(n):  # type: ignore[no-untyped-def]
    """Per-attempt buffers of :func:`pid_error`: FK scratch, tip pose, rotation error."""
    return fk_scratch(n), np.empty(3), np.empty((3, 3)), np.empty((3, 3)), np.empty(3)


@jit_inline
def pid_error(q, target_pos, target_rot, pose, geometry, work, inv_len, ori_w):  # type: ignore[no-untyped-def]
    """``(|e| in solver units, position error [m], orientation error [rad])`` of ``q``.

    ``|e| = pos / length_unit`` (position targets) or ``sqrt(a^2 + b^2)`` with
    ``a = pos / length_unit`` and ``b = ori * ori_w``, as the reference's ``measure``.
    """
    rot, trans, axes, revolute, tip_rot, tip_trans, _, _ = geometry
    scratch, pos_buf, rot_buf, rel, vec = work
    if pose:  # written out, not through a helper: one inlining level (see fk_position)
        fk_pose(q, rot, trans, axes, revolute, tip_rot, tip_trans, scratch, pos_buf, rot_buf)
    else:
        fk_position(q, rot, trans, axes, revolute, tip_trans, pos_buf)
    dx = target_pos[0] - pos_buf[0]
    dy = target_pos[1] - pos_buf[1]
    dz = target_pos[2] - pos_buf[2]
    pos = math.sqrt(dx * dx + dy * dy + dz * dz)
    if not pose:
        return pos * inv_len, pos, 0.0
    ori = rotation_error(target_rot, rot_buf, rel, vec)
    a = pos * inv_len
    b = ori * ori_w
    return math.sqrt(a * a + b * b), pos, ori


@jit_kernel
def ik_pid_start(q, target_pos, target_rot, pose, geometry, inv_len, ori_w, tol_p, tol_r, state):  # type: ignore[no-untyped-def]
    """Error of the start ``q`` into ``state`` (PID reset); True when it already converged."""
    work = new_work(q.shape[0])
    _, pos, ori = pid_error(q, target_pos, target_rot, pose, geometry, work, inv_len, ori_w)
    err = pos * inv_len if not pose else math.hypot(pos * inv_len, ori * ori_w)
    state[ERR] = err
    state[POS] = pos
    state[ORI] = ori
    state[PREV] = err
    state[SIGMA] = 0.0
    state[MOVES] = 0.0
    return pos <= tol_p and (not pose or ori <= tol_r)


@jit_kernel
def ik_pid_passes(  # type: ignore[no-untyped-def]
    q, target_pos, target_rot, pose, geometry, scale, kp, ki, kd, inv_len, ori_w, tol_p, tol_r,
    state, first, last, trace,
):  # fmt: skip
    """Passes ``first .. last - 1`` of an attempt (``q`` and ``state`` updated in place).

    Returns ``(code, passes, rows)``: CONVERGED / STALLED with the pass count including
    the last (partial) pass, or ITERATION_LIMIT with ``passes = last`` when the chunk ran
    out (the attempt goes on if ``last`` is below its limit). ``trace`` (``(0, 2)`` for
    none, else at least ``last - first + 1`` rows) receives the reference's trace points:
    ``(position, orientation or nan)`` at the start of every pass after the first, and
    after the converging move; ``rows`` is how many were written. One function: the
    trial loop is the hot path, and a helper taking arrays (even inlined) costs
    reference-count updates on every trial.
    """
    n = q.shape[0]
    rot, trans, axes, revolute, tip_rot, tip_trans, lower, upper = geometry
    scratch, pos_buf, rot_buf, rel, vec = new_work(n)
    err, pos, ori = state[ERR], state[POS], state[ORI]
    prev, sigma, moves = state[PREV], state[SIGMA], state[MOVES]
    record = trace.shape[0] > 0
    rows = 0
    code = ITERATION_LIMIT
    passes = last
    for it in range(first, last):
        if it > 0 and record:
            trace[rows, 0] = pos
            trace[rows, 1] = ori if pose else np.nan
            rows += 1
        moved = False
        for idx in range(n):
            i = n - 1 - idx  # last joint (nearest the tip) first
            moves += 1.0
            sigma += err
            step = kp * err + ki * sigma + kd * (err - prev)
            prev = err
            step = abs(step) * scale[i]  # negative PID output: its magnitude
            old = q[i]
            best_val, best_err, best_pos, best_ori = old, err, pos, ori
            for side in range(2):  # +step first, then -step, each saturated
                if side == 0:
                    trial = old + step
                    if trial > upper[i]:
                        trial = upper[i]
                else:
                    trial = old - step
                    if trial < lower[i]:
                        trial = lower[i]
                if trial != old:
                    q[i] = trial
                    # pid_error written out: a helper taking the arrays would cost
                    # reference-count updates on every trial (about a fifth of it).
                    if pose:
                        fk_pose(
                            q, rot, trans, axes, revolute, tip_rot, tip_trans, scratch,
                            pos_buf, rot_buf,
                        )  # fmt: skip
                    else:
                        fk_position(q, rot, trans, axes, revolute, tip_trans, pos_buf)
                    dx = target_pos[0] - pos_buf[0]
                    dy = target_pos[1] - pos_buf[1]
                    dz = target_pos[2] - pos_buf[2]
                    p2 = math.sqrt(dx * dx + dy * dy + dz * dz)
                    o2 = 0.0
                    e2 = p2 * inv_len
                    if pose:
                        o2 = rotation_error(target_rot, rot_buf, rel, vec)
                        ea = p2 * inv_len
                        eb = o2 * ori_w
                        e2 = math.sqrt(ea * ea + eb * eb)
                    if e2 < best_err:  # strict: ties keep "no move", then "+"
                        best_val, best_err, best_pos, best_ori = trial, e2, p2, o2
            q[i] = best_val
            if best_val != old:
                moved = True
                err, pos, ori = best_err, best_pos, best_ori
                if pos <= tol_p and (not pose or ori <= tol_r):
                    if record:
                        trace[rows, 0] = pos
                        trace[rows, 1] = ori if pose else np.nan
                        rows += 1
                    code = CONVERGED
                    break
        if code == CONVERGED:
            passes = it + 1
            break
        if not moved:
            code = STALLED
            passes = it + 1
            break
    state[ERR], state[POS], state[ORI] = err, pos, ori
    state[PREV], state[SIGMA], state[MOVES] = prev, sigma, moves
    return code, passes, rows


@jit_kernel
def ik_pid_attempt(  # type: ignore[no-untyped-def]
    q, target_pos, target_rot, pose, geometry, scale, kp, ki, kd, inv_len, ori_w, tol_p, tol_r,
    max_passes, state,
):  # fmt: skip
    """A whole attempt without a budget or trace (batches): ``(code, passes)``."""
    if ik_pid_start(q, target_pos, target_rot, pose, geometry, inv_len, ori_w, tol_p, tol_r, state):
        return CONVERGED, 0
    code, passes, _ = ik_pid_passes(
        q, target_pos, target_rot, pose, geometry, scale, kp, ki, kd, inv_len, ori_w, tol_p,
        tol_r, state, np.int64(0), max_passes, np.empty((0, 2)),
    )  # fmt: skip
    return code, passes


@jit_kernel
def ik_pid_round_scratch(n):  # type: ignore[no-untyped-def]
    """One thread's scratch of :func:`ik_pid_chunk`: ``(q, PID state, record_work)``."""
    return np.empty(n), np.empty(STATE_SIZE), record_work(n)


@jit_kernel
def ik_pid_chunk(  # type: ignore[no-untyped-def]
    first, last, active, attempt, starts, target_pos, target_rot, pose, geometry, tol_p, tol_r,
    max_passes, method, out_q, out_best, out_codes, out_iter, out_attempts, out_done, out_ticks,
    scratch,
):  # fmt: skip
    """Targets ``active[first:last]`` of a batch round on one thread.

    The chunk kernel of :meth:`hydrolek_ik.solvers.compiled.CompiledSolver._batch_round`
    (run on slices of the round by :func:`hydrolek_ik.kernels.threads.run_round`); per
    target: :func:`~hydrolek_ik.kernels.batch_rounds.load_start`, one whole
    :func:`ik_pid_attempt`, then :func:`~hydrolek_ik.kernels.batch_rounds.record_attempt`
    (the bookkeeping of :meth:`Solver.solve`). ``method`` is ``(scale, kp, ki, kd,
    inv_len, ori_w)`` of :func:`ik_pid_attempt`, ``scratch`` :func:`ik_pid_round_scratch`'s.
    """
    scale, kp, ki, kd, inv_len, ori_w = method
    q, state, rec = scratch
    for k in range(first, last):
        t0 = np.int64(cpu_cycles())
        i = active[k]
        load_start(i, starts, q)
        code, passes = ik_pid_attempt(
            q, target_pos[i], target_rot[i], pose, geometry, scale, kp, ki, kd, inv_len,
            ori_w, tol_p, tol_r, max_passes, state,
        )  # fmt: skip
        record_attempt(
            i, attempt, code, passes, t0, q, starts, target_pos[i], target_rot[i], pose,
            geometry, tol_p, tol_r, out_q, out_best, out_codes, out_iter, out_attempts,
            out_done, out_ticks, rec, rec[1], rec[2], np.bool_(False), np.int64(pose), rec[3],  # last: a trial's
        )  # fmt: skip
