"""pytest plugin for the kernel mutation runs: makes the kernels run as plain Python.

Loaded with ``-p mutation.nojit_plugin`` (``mutation/kernels*.toml``), together with
``NUMBA_DISABLE_JIT=1`` in the test command: Numba then returns every ``@njit`` function
undecorated, so a mutant of a kernel costs no recompilation (10-20 s per kernel), and
``nb.prange`` is ``range``. Two pieces of the kernels are Numba
intrinsics (LLVM code), which cannot be called from Python; this plugin replaces them:

- ``llvm.readcyclecounter`` behind :func:`hydrolek_ik.solvers.kinematics.ticks`: by
  ``time.perf_counter_ns`` (a tick is then a nanosecond;
  :class:`~hydrolek_ik.solvers.kinematics.TickClock` calibrates its rate as usual);
- ``llvm.fma.f64`` (:data:`hydrolek_ik.solvers.blas_order.fma`, ``a * b + c`` rounded
  once): by the same single rounding in exact rational arithmetic, so the state-space
  kernel stays bit-identical to its NumPy reference.

Without ``NUMBA_DISABLE_JIT`` it does nothing.
"""

from __future__ import annotations

import math
import time
from fractions import Fraction

import numba


def exact_fma(a: float, b: float, c: float) -> float:
    """``a * b + c`` with one rounding (what ``llvm.fma.f64`` computes)."""
    a, b, c = float(a), float(b), float(c)
    if not (math.isfinite(a) and math.isfinite(b) and math.isfinite(c)):
        return a * b + c
    exact = Fraction(a) * Fraction(b) + Fraction(c)
    if exact == 0:
        return a * b + c  # the sign of a zero result, as IEEE fma gives it
    return float(exact)


def pytest_configure(config: object) -> None:
    if not numba.config.DISABLE_JIT:  # type: ignore[attr-defined]
        return
    from hydrolek_ik.solvers import blas_order, kinematics, state_space_kernels

    kinematics._cycle_counter = time.perf_counter_ns  # type: ignore[assignment]
    blas_order.fma = exact_fma
    state_space_kernels.fma = exact_fma
