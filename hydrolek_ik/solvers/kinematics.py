"""The compiled (Numba) serial-chain kinematics kernel shared by every compiled solver.

Pinocchio is the reference kinematics of the project; this kernel re-implements FK and
the tip Jacobian of a *serial* chain from the joint geometry that Pinocchio extracted
(:class:`hydrolek_ik.model.Chain`), so that a whole IK attempt runs in machine code with
no Python per iteration; the solvers' compiled attempts (e.g.
:mod:`hydrolek_ik.solvers.lm_kernels`) all call :func:`fk_jacobian` and :func:`log3`. Tests check them against Pinocchio to 1e-12, and every answer
of a solver built on them is re-checked with Pinocchio by the solver base class.

Conventions are those of :meth:`Chain.jacobian`: poses of the tip in the base frame,
Jacobian rows (linear, angular) in base-frame axes at the tip origin. Units: m, rad.
Numba compiles on first use and caches the machine code next to this file.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numba as nb
import numpy as np
from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic

from hydrolek_ik.model import Chain, FloatArray

# Status codes returned by the kernels (mapped to hydrolek_ik.results.Status by callers).
CONVERGED = 0
ITERATION_LIMIT = 1
STALLED = 2
NUMERICAL_ERROR = 3

# Typed as Any: Numba dispatchers take the arrays positionally, mypy cannot see through them.
jit_kernel: Any = nb.njit(cache=True, fastmath=False, nogil=True)
jit_parallel_kernel: Any = nb.njit(cache=True, parallel=True, nogil=True)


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


@jit_kernel
def fk_jacobian(q, rot, trans, axes, revolute, tip_rot, tip_trans, out_pos, out_rot, out_jac):  # type: ignore[no-untyped-def]
    """Tip pose and Jacobian of a serial chain (writes ``out_pos``, ``out_rot``, ``out_jac``)."""
    fk_jacobian_work(
        q, rot, trans, axes, revolute, tip_rot, tip_trans, out_pos, out_rot, out_jac,
        fk_work(q.shape[0]),
    )  # fmt: skip


@jit_kernel
def fk_work(n):  # type: ignore[no-untyped-def]
    """Scratch of :func:`fk_jacobian_work` for ``n`` joints, for loops that evaluate the
    kinematics every iteration (allocating costs about as much as a 6-joint FK)."""
    return np.empty((2 * n + 10, 3))


@jit_kernel
def fk_jacobian_work(  # type: ignore[no-untyped-def]
    q, rot, trans, axes, revolute, tip_rot, tip_trans, out_pos, out_rot, out_jac, work
):  # fmt: skip
    """:func:`fk_jacobian` on scratch ``work`` from :func:`fk_work` (no allocation per call)."""
    n = q.shape[0]
    r = work[0:3]
    rp = work[3:6]
    m = work[6:9]
    t = work[9]
    origins = work[10 : 10 + n]
    waxes = work[10 + n : 10 + 2 * n]
    for a in range(3):
        t[a] = 0.0
        for b in range(3):
            r[a, b] = 1.0 if a == b else 0.0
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
def ticks():  # type: ignore[no-untyped-def]
    """A cheap (~10 ns) monotonic tick count for timing single targets inside a kernel.

    Ticks are CPU cycle-counter units; convert them with :class:`TickClock`, calibrated
    against ``time.perf_counter`` over the same run.
    """
    return _cycle_counter()  # type: ignore[call-arg]


class TickClock:
    """Converts kernel :func:`ticks` to seconds, calibrated against ``time.perf_counter``.

    Usage: ``clock = TickClock()`` before a compiled batch, ``clock.stop()`` after it; then
    ``clock.seconds(tick_counts)``. The rate is measured over the batch itself (no sleep);
    when the counter is unavailable (0) or the run too short to calibrate, :attr:`usable`
    is False and callers share the wall time equally instead.
    """

    #: Shortest run [s] over which the tick rate is trusted.
    MIN_CALIBRATION_S = 2e-3

    def __init__(self) -> None:
        ticks()  # compiled (or loaded) before the window opens
        self._t0 = time.perf_counter()
        self._k0 = int(ticks())
        self.rate = 0.0  # ticks per second, set by stop()
        self.elapsed = 0.0

    def stop(self) -> None:
        """End the calibration window."""
        k1 = int(ticks())
        self.elapsed = time.perf_counter() - self._t0
        if self._k0 > 0 and k1 > self._k0 and self.elapsed >= self.MIN_CALIBRATION_S:
            self.rate = (k1 - self._k0) / self.elapsed

    @property
    def usable(self) -> bool:
        """True when tick counts can be converted to seconds."""
        return self.rate > 0.0

    def seconds(self, tick_counts: FloatArray) -> FloatArray:
        """Tick counts (any shape) in seconds."""
        return np.asarray(tick_counts, dtype=np.float64) / self.rate
