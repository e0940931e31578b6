"""The compiled (Numba) serial-chain kinematics kernel shared by every compiled solver.

Pinocchio is the reference kinematics of the project; this kernel re-implements FK and
the tip Jacobian of a *serial* chain from the joint geometry that Pinocchio extracted
(:class:`hydrolek_ik.model.Chain`), so that a whole IK attempt runs in machine code with
no Python per iteration; the solvers' compiled attempts (e.g.
:mod:`hydrolek_ik.solvers.lm.kernels`) all call :func:`fk_jacobian` (or its FK-only entry
:func:`fk_pose`, the same forward pass; methods that need only the tip position
:func:`fk_position`, a backward pass) and :func:`log3`. Tests check them against
Pinocchio to 1e-12, and every answer of a solver built on them is re-checked with
Pinocchio by the solver base class.

Conventions are those of :meth:`Chain.jacobian`: poses of the tip in the base frame,
Jacobian rows (linear, angular) in base-frame axes at the tip origin. Units: m, rad.
Numba compiles on first use and caches the machine code next to this file
(:mod:`~hydrolek_ik.kernels.cache` drops that cache when any kernel source changes).
"""

from __future__ import annotations

import math
import time
import types as pytypes
from typing import Any

import numba as nb
import numpy as np
from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic

from hydrolek_ik.kernels.cache import invalidate_stale
from hydrolek_ik.model import Chain, FloatArray

invalidate_stale()  # before any kernel loads from Numba's cache (see kernel_cache)

# Status codes returned by the kernels (mapped to hydrolek_ik.results.Status by callers).
CONVERGED = 0
ITERATION_LIMIT = 1
STALLED = 2
NUMERICAL_ERROR = 3

# Typed as Any: Numba dispatchers take the arrays positionally, mypy cannot see through them.
jit_kernel: Any = nb.njit(cache=True, fastmath=False, nogil=True)
#: Small helpers inlined into their callers at the Numba level: no call. Inlining keeps
#: the reference counting of their array arguments (two atomic operations per array and
#: call); loops that call them per target run in :data:`jit_counting_free`.
jit_inline: Any = nb.njit(cache=True, fastmath=False, nogil=True, inline="always")


def _counting_free_options() -> dict[str, Any]:
    """Numba options of :data:`jit_counting_free`: NRT off where this Numba has the switch."""
    from numba.core.cpu import CPUTargetOptions

    return {"_nrt": False} if hasattr(CPUTargetOptions, "_nrt") else {}


#: Loops over a batch chunk's targets, compiled without Numba's reference counting (NRT).
#: Inlining still counts references: every array handed to an inlined helper, or taken
#: from a tuple, costs an atomic increment and decrement, and one target's attempt hands
#: over some 60 arrays. Such a function must not
#: allocate (Numba refuses to compile it then): its caller allocates the scratch and holds
#: every array for the call's duration. Without the switch (a Numba lacking ``_nrt``) it is
#: an ordinary kernel, with the same results.
jit_counting_free: Any = nb.njit(cache=True, fastmath=False, nogil=True, **_counting_free_options())


def jit_called(inlined: Any) -> Any:
    """The function of an inlined kernel (:data:`jit_inline`) compiled once more as a kernel
    of its own (:data:`jit_counting_free`), for callers that run it once per solve.

    Every caller of an inlined kernel compiles a copy of it, which is what makes a first
    run slow (a Levenberg-Marquardt attempt is inlined into the single solve, the batch
    chunk and the tracking loop). A batch chunk runs it per target and keeps its copy
    (inlined, its arguments known, it is faster); the single solve and the tracking loop
    call this one, compiled once. Same code, so the same results; named
    ``<name>_called`` so that Numba's cache keeps the two apart.
    """
    py = inlined.py_func
    twin = pytypes.FunctionType(
        py.__code__, py.__globals__, py.__name__ + "_called", py.__defaults__, py.__closure__
    )
    twin.__qualname__ = py.__qualname__ + "_called"
    twin.__module__, twin.__doc__ = py.__module__, py.__doc__
    return jit_counting_free(twin)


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
        g = chain.geometry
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

    def fk_position(self, q: FloatArray) -> FloatArray:
        """Tip position ``(3,)`` at ``q`` (the position-only kernel, :func:`fk_position`)."""
        pos = np.empty(3)
        fk_position_call(
            np.ascontiguousarray(q, dtype=np.float64),
            self.rot, self.trans, self.axes, self.revolute, self.tip_trans, pos,
        )  # fmt: skip
        return pos

    def fk_pose(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Tip position ``(3,)`` and rotation ``(3, 3)`` at ``q`` (the FK-only kernel)."""
        pos = np.empty(3)
        rot = np.empty((3, 3))
        fk_pose(
            np.ascontiguousarray(q, dtype=np.float64),
            self.rot, self.trans, self.axes, self.revolute, self.tip_rot, self.tip_trans,
            fk_scratch(self.n), pos, rot,
        )  # fmt: skip
        return pos, rot


@jit_kernel
def fk_scratch(n):  # type: ignore[no-untyped-def]
    """Scratch arrays of :func:`fk_pose` for an ``n``-joint chain (allocate once per attempt).

    ``(origins, waxes, trig)``: the joint origins and world-frame joint axes, ``(n, 3)``
    each, and the cosine and sine of each joint angle, ``(n, 2)``.
    """
    return np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 2))


@jit_inline
def _acc3(acc, a0, a1, a2, b0, b1, b2):  # type: ignore[no-untyped-def]
    """``acc + a0 b0 + a1 b1 + a2 b2``, summed left to right (the kernel's one order)."""
    return ((acc + a0 * b0) + a1 * b1) + a2 * b2


@jit_inline
def _dot3(a0, a1, a2, b0, b1, b2):  # type: ignore[no-untyped-def]
    """``a0 b0 + a1 b1 + a2 b2``, summed left to right."""
    return (a0 * b0 + a1 * b1) + a2 * b2


@jit_inline
def _forward(
    q, rot, trans, axes, revolute, tip_rot, tip_trans, scratch, out_pos, out_rot, jacobian
):  # type: ignore[no-untyped-def]
    """The forward pass both entry points share: tip pose, and (``jacobian``) joint origins and world axes.

    The running placement ``(r, t)`` lives in scalars rather than arrays, and the sines
    and cosines are taken in a loop of their own before it, so that the compiler keeps
    the placement in registers instead of reloading it after every store and spilling it
    around every libm call (bit-identical to the array form); one function, because
    splitting the joint loop would spill the placement again.
    Placement of joint ``i``: ``rp = r rot_i``, origin ``t + r trans_i``; then ``r = rp
    R(q_i)`` (revolute, Rodrigues) or ``t += (rp axis_i) q_i`` (prismatic).
    """
    origins, waxes, trig = scratch
    n = q.shape[0]
    for i in range(n):
        if revolute[i] > 0.5:
            trig[i, 0] = math.cos(q[i])
            trig[i, 1] = math.sin(q[i])
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
    t0, t1, t2 = 0.0, 0.0, 0.0
    for i in range(n):
        u0, u1, u2 = trans[i, 0], trans[i, 1], trans[i, 2]
        t0 = _acc3(t0, r00, r01, r02, u0, u1, u2)
        t1 = _acc3(t1, r10, r11, r12, u0, u1, u2)
        t2 = _acc3(t2, r20, r21, r22, u0, u1, u2)
        if jacobian:
            origins[i, 0], origins[i, 1], origins[i, 2] = t0, t1, t2
        b = rot[i]
        p00 = _acc3(0.0, r00, r01, r02, b[0, 0], b[1, 0], b[2, 0])
        p01 = _acc3(0.0, r00, r01, r02, b[0, 1], b[1, 1], b[2, 1])
        p02 = _acc3(0.0, r00, r01, r02, b[0, 2], b[1, 2], b[2, 2])
        p10 = _acc3(0.0, r10, r11, r12, b[0, 0], b[1, 0], b[2, 0])
        p11 = _acc3(0.0, r10, r11, r12, b[0, 1], b[1, 1], b[2, 1])
        p12 = _acc3(0.0, r10, r11, r12, b[0, 2], b[1, 2], b[2, 2])
        p20 = _acc3(0.0, r20, r21, r22, b[0, 0], b[1, 0], b[2, 0])
        p21 = _acc3(0.0, r20, r21, r22, b[0, 1], b[1, 1], b[2, 1])
        p22 = _acc3(0.0, r20, r21, r22, b[0, 2], b[1, 2], b[2, 2])
        x, y, z = axes[i, 0], axes[i, 1], axes[i, 2]
        w0 = w1 = w2 = 0.0
        if jacobian or revolute[i] <= 0.5:  # the world axis: Jacobian column, prismatic motion
            w0 = _dot3(p00, p01, p02, x, y, z)
            w1 = _dot3(p10, p11, p12, x, y, z)
            w2 = _dot3(p20, p21, p22, x, y, z)
            if jacobian:
                waxes[i, 0], waxes[i, 1], waxes[i, 2] = w0, w1, w2
        if revolute[i] > 0.5:
            c = trig[i, 0]
            s = trig[i, 1]
            v = 1.0 - c
            m00 = c + x * x * v
            m01 = x * y * v - z * s
            m02 = x * z * v + y * s
            m10 = y * x * v + z * s
            m11 = c + y * y * v
            m12 = y * z * v - x * s
            m20 = z * x * v - y * s
            m21 = z * y * v + x * s
            m22 = c + z * z * v
            r00 = _dot3(p00, p01, p02, m00, m10, m20)
            r01 = _dot3(p00, p01, p02, m01, m11, m21)
            r02 = _dot3(p00, p01, p02, m02, m12, m22)
            r10 = _dot3(p10, p11, p12, m00, m10, m20)
            r11 = _dot3(p10, p11, p12, m01, m11, m21)
            r12 = _dot3(p10, p11, p12, m02, m12, m22)
            r20 = _dot3(p20, p21, p22, m00, m10, m20)
            r21 = _dot3(p20, p21, p22, m01, m11, m21)
            r22 = _dot3(p20, p21, p22, m02, m12, m22)
        else:
            d = q[i]
            t0 += w0 * d
            t1 += w1 * d
            t2 += w2 * d
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = (
                p00,
                p01,
                p02,
                p10,
                p11,
                p12,
                p20,
                p21,
                p22,
            )
    u0, u1, u2 = tip_trans[0], tip_trans[1], tip_trans[2]
    out_pos[0] = _acc3(t0, r00, r01, r02, u0, u1, u2)
    out_pos[1] = _acc3(t1, r10, r11, r12, u0, u1, u2)
    out_pos[2] = _acc3(t2, r20, r21, r22, u0, u1, u2)
    for cc in range(3):
        b0, b1, b2 = tip_rot[0, cc], tip_rot[1, cc], tip_rot[2, cc]
        out_rot[0, cc] = _acc3(0.0, r00, r01, r02, b0, b1, b2)
        out_rot[1, cc] = _acc3(0.0, r10, r11, r12, b0, b1, b2)
        out_rot[2, cc] = _acc3(0.0, r20, r21, r22, b0, b1, b2)


@jit_inline
def fk_pose(q, rot, trans, axes, revolute, tip_rot, tip_trans, scratch, out_pos, out_rot):  # type: ignore[no-untyped-def]
    """Tip pose only (writes ``out_pos``, ``out_rot``), bit-identical to :func:`fk_jacobian`'s.

    The same forward pass without the Jacobian columns and without allocating
    (``scratch`` from :func:`fk_scratch`), inlined into the calling kernel: for methods
    that need only poses (``ik-pid``'s trials, ``state-space``), cheaper than a call of
    :func:`fk_jacobian` by the Jacobian columns it does not form.
    """
    _forward(q, rot, trans, axes, revolute, tip_rot, tip_trans, scratch, out_pos, out_rot, False)


@jit_inline
def fk_position(q, rot, trans, axes, revolute, tip_trans, out_pos):  # type: ignore[no-untyped-def]
    """Tip position only (writes ``out_pos``), by a backward pass from the tip.

    The tip point is carried down the chain in the frame of each joint in turn: ``p =
    trans_i + rot_i R(q_i) p`` (revolute, Rodrigues' formula on the vector) or ``p =
    trans_i + rot_i (p + axis_i q_i)`` (prismatic), from ``tip_trans`` at the last joint
    to the base. A matrix-vector product per joint instead of the forward pass's two
    matrix-matrix products: what a method that needs only the tip position (``state-space``
    and ``ik-pid`` on position targets) evaluates. A point on a joint's axis is left where
    it is, without the joint's sine and cosine (the HydroLek's tool on the wrist roll);
    a ``z`` axis (URDF's default, every joint of the HydroLek, Panda and UR5) takes the
    two-component rotation, the general formula's result bit for bit. An iteration
    evaluates it on the joints the previous one produced, so its latency is what counts.
    Callers choose between the two with an ``if`` of their own rather than through a
    helper: a second inlining level costs the reference counts of every array argument
    again in kernels compiled with them. Agrees with :func:`fk_pose` to
    rounding (a different order of the same sums, so not bit for bit), and with
    Pinocchio to 1e-12 (tests).
    """
    p0, p1, p2 = tip_trans[0], tip_trans[1], tip_trans[2]
    for i in range(q.shape[0] - 1, -1, -1):
        x, y, z = axes[i, 0], axes[i, 1], axes[i, 2]
        if revolute[i] > 0.5:
            qi = q[i]
            bad = qi - qi != 0.0  # NaN or infinite: the point becomes NaN, as in fk_pose
            if x == 0.0 and y == 0.0 and z == 1.0:  # URDF's default axis, written out
                # The general formula's sums with its zero terms dropped: the same bits.
                if p0 != 0.0 or p1 != 0.0 or bad:
                    c = math.cos(qi)
                    s = math.sin(qi)
                    p0, p1 = c * p0 - s * p1, c * p1 + s * p0
            else:
                k0 = y * p2 - z * p1  # axis x p
                k1 = z * p0 - x * p2
                k2 = x * p1 - y * p0
                if k0 != 0.0 or k1 != 0.0 or k2 != 0.0 or bad:  # else p is on the axis
                    # R p = a + c (p - a) + s (axis x p), a = axis (axis . p) the part
                    # along the axis (so a joint that cannot move the point leaves it bit
                    # for bit where it was: a tool on the wrist roll's axis costs no sine,
                    # and the roll's +/- trials of ik-pid tie exactly, as in fk_pose).
                    c = math.cos(qi)
                    s = math.sin(qi)
                    d = _dot3(x, y, z, p0, p1, p2)
                    a0, a1, a2 = x * d, y * d, z * d
                    p0, p1, p2 = (
                        (a0 + c * (p0 - a0)) + s * k0,
                        (a1 + c * (p1 - a1)) + s * k1,
                        (a2 + c * (p2 - a2)) + s * k2,
                    )
        else:
            d = q[i]
            p0, p1, p2 = p0 + x * d, p1 + y * d, p2 + z * d
        b = rot[i]
        p0, p1, p2 = (
            _acc3(trans[i, 0], b[0, 0], b[0, 1], b[0, 2], p0, p1, p2),
            _acc3(trans[i, 1], b[1, 0], b[1, 1], b[1, 2], p0, p1, p2),
            _acc3(trans[i, 2], b[2, 0], b[2, 1], b[2, 2], p0, p1, p2),
        )
    out_pos[0] = p0
    out_pos[1] = p1
    out_pos[2] = p2


@jit_kernel
def fk_position_call(q, rot, trans, axes, revolute, tip_trans, out_pos):  # type: ignore[no-untyped-def]
    """:func:`fk_position` as a call (from Python: the reference attempts' kernel FK)."""
    fk_position(q, rot, trans, axes, revolute, tip_trans, out_pos)


@jit_kernel
def fk_jacobian(q, rot, trans, axes, revolute, tip_rot, tip_trans, out_pos, out_rot, out_jac):  # type: ignore[no-untyped-def]
    """Tip pose and Jacobian of a serial chain (writes ``out_pos``, ``out_rot``, ``out_jac``)."""
    fk_jacobian_work(
        q, rot, trans, axes, revolute, tip_rot, tip_trans, out_pos, out_rot, out_jac,
        fk_scratch(q.shape[0]),
    )  # fmt: skip


@jit_kernel
def fk_work(n):  # type: ignore[no-untyped-def]
    """Scratch of :func:`fk_jacobian_work` for ``n`` joints (that of :func:`fk_scratch`), for
    loops that evaluate the kinematics every iteration (allocating costs about as much as
    a 6-joint FK)."""
    return fk_scratch(n)


@jit_inline
def fk_jacobian_work(  # type: ignore[no-untyped-def]
    q, rot, trans, axes, revolute, tip_rot, tip_trans, out_pos, out_rot, out_jac, work
):  # fmt: skip
    """:func:`fk_jacobian` on scratch ``work`` from :func:`fk_work` (no allocation per call)."""
    n = q.shape[0]
    _forward(q, rot, trans, axes, revolute, tip_rot, tip_trans, work, out_pos, out_rot, True)
    origins, waxes, _ = work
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


@jit_kernel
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


@jit_inline
def rotation_error(target_rot, rot, rel, vec):  # type: ignore[no-untyped-def]
    """Angle [rad] of ``target_rot rot^T``; its rotation vector (:func:`log3`) into ``vec``.

    ``rel`` (3, 3) is scratch. The norm is ``sqrt(v0^2 + v1^2 + v2^2)``, summed left to right.
    """
    for a in range(3):
        for b in range(3):
            rel[a, b] = (
                target_rot[a, 0] * rot[b, 0]
                + target_rot[a, 1] * rot[b, 1]
                + target_rot[a, 2] * rot[b, 2]
            )
    log3(rel, vec)
    return math.sqrt(vec[0] * vec[0] + vec[1] * vec[1] + vec[2] * vec[2])


@intrinsic
def _cycle_counter(typingctx):  # type: ignore[no-untyped-def]
    """LLVM's ``readcyclecounter`` (the TSC on x86-64; 0 where the CPU has none)."""
    sig = types.uint64()

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        fnty = ir.FunctionType(ir.IntType(64), [])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.readcyclecounter")
        return builder.call(fn, [])

    return sig, codegen


@jit_kernel
def cpu_cycles():  # type: ignore[no-untyped-def]
    """A cheap monotonic tick count (one instruction) for timing single targets in a kernel.

    Ticks are CPU cycle-counter units; convert them with :class:`TickClock`, calibrated
    against ``time.perf_counter`` over the same run.
    """
    return _cycle_counter()  # type: ignore[call-arg]


class TickClock:
    """Converts kernel :func:`ticks` to seconds, calibrated against ``time.perf_counter``.

    Usage: ``clock = TickClock()`` before a compiled batch, ``clock.stop()`` after it; then
    ``clock.seconds(tick_counts)``. The rate is measured over the batch itself (no sleep)
    when it lasts at least :attr:`MIN_CALIBRATION_S`; a shorter batch uses the rate of the
    process's last long-enough window (:meth:`calibrate` measures one, busy, once), since
    the counter runs at a constant rate. When the counter is unavailable (0), or no
    window was ever long enough, :attr:`usable` is False and callers share the wall time
    equally instead.
    """

    #: Shortest run [s] over which the tick rate is trusted.
    MIN_CALIBRATION_S = 2e-3
    #: Ticks per second of the last long-enough window in this process (0.0: none yet).
    process_rate = 0.0

    def __init__(self) -> None:
        cpu_cycles()  # compiled (or loaded) before the window opens
        self._t0 = time.perf_counter()
        self._k0 = int(cpu_cycles())
        self.rate = 0.0  # ticks per second, set by stop()
        self.elapsed = 0.0

    def stop(self) -> None:
        """End the calibration window."""
        self.rate = self.rate_so_far()
        self.elapsed = time.perf_counter() - self._t0
        if self.rate > 0.0:
            TickClock.process_rate = self.rate
        else:
            self.rate = TickClock.process_rate

    def rate_so_far(self) -> float:
        """Ticks per second measured since construction (0.0 until the window is long enough)."""
        k1 = int(cpu_cycles())
        elapsed = time.perf_counter() - self._t0
        if self._k0 > 0 and k1 > self._k0 and elapsed >= self.MIN_CALIBRATION_S:
            return (k1 - self._k0) / elapsed
        return 0.0

    @classmethod
    def calibrate(cls, seconds: float = 5e-3) -> float:
        """Measure :attr:`process_rate` over a busy window of ``seconds`` if none is known yet."""
        if cls.process_rate <= 0.0 and seconds >= cls.MIN_CALIBRATION_S:
            clock = cls()
            end = clock._t0 + seconds
            while time.perf_counter() < end:
                pass
            clock.stop()
        return cls.process_rate

    @property
    def usable(self) -> bool:
        """True when tick counts can be converted to seconds."""
        return self.rate > 0.0

    def seconds(self, tick_counts: FloatArray) -> FloatArray:
        """Tick counts (any shape) in seconds."""
        return np.asarray(tick_counts, dtype=np.float64) / self.rate
