"""Matrix-vector products in the exact rounding order of numpy's OpenBLAS, for kernels.

A compiled attempt that must reproduce a Python reference bit for bit has to round its
matrix-vector products the way the reference's ``np.dot(matrix, vector)`` does. numpy
hands a C-contiguous ``(rows, m)`` float64 matrix times a vector to OpenBLAS's
``dgemv`` (transposed kernel, one dot product of length ``m`` per row) and a single row to
``ddot``. On x86-64 CPUs with FMA (OpenBLAS's Haswell kernels, also chosen for Zen,
Skylake-X and later), those kernels round as :func:`gemv` does here:

* the first ``m - m % 4`` terms of a row go to a 4-lane accumulator, lane ``l`` taking
  terms ``l, l + 4, ...``: fused multiply-adds for the rows in groups of four, plain
  products and sums for the last one to three rows (the pair kernel of rows ``4k, 4k+1``
  keeps 2 lanes); the lanes are reduced as ``(l0 + l2) + (l1 + l3)`` (or ``l0 + l1``);
* the last ``m % 4`` terms are added as ``fma(a2, x2, fma(a0, x0, a1 x1))`` (three),
  ``fma(a0, x0, a1 x1)`` (two) or ``fma(a0, x0, y)`` (one): the C compiler's contraction of
  ``y += a0 x0 + a1 x1 + a2 x2``;
* a single row (``ddot``, lengths below 16) is ``fma`` accumulated left to right.

This was established by measurement against ``np.dot`` (tests/test_blas_order.py checks it
for every shape up to 12 rows and 20 columns; it holds for ``m < 2048``); a different BLAS
or CPU family may round otherwise, and that test then says so. The kernels use it only to
stay bit-identical to their Python references; the answers do not depend on it.
"""

from __future__ import annotations

from typing import Any

from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic

from hydrolek_ik.solvers.kinematics import jit_inline


def _fma(typingctx, a, b, c):  # type: ignore[no-untyped-def]
    """``a * b + c`` with a single rounding (LLVM's ``fma``; a hardware instruction on x86-64)."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        double = ir.DoubleType()
        fnty = ir.FunctionType(double, [double, double, double])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.fma.f64")
        return builder.call(fn, args)

    return sig, codegen


#: ``fma(a, b, c)`` inside kernels (typed Any: mypy cannot see through Numba intrinsics).
fma: Any = intrinsic(_fma)


@jit_inline
def _row_head(a, j, x, head, lanes):  # type: ignore[no-untyped-def]
    """Sum of the first ``head`` (a multiple of 4) terms of row ``j`` in OpenBLAS's lanes.

    ``lanes``: 4 = fused 4-lane kernel, 2 = plain 2-lane pair kernel, 1 = plain 4-lane.
    """
    if lanes == 2:
        even = 0.0
        odd = 0.0
        for c in range(0, head, 2):
            even = even + a[j, c] * x[c]
            odd = odd + a[j, c + 1] * x[c + 1]
        return 0.0 + (even + odd)
    l0 = 0.0
    l1 = 0.0
    l2 = 0.0
    l3 = 0.0
    for c in range(0, head, 4):
        if lanes == 4:
            l0 = fma(a[j, c], x[c], l0)
            l1 = fma(a[j, c + 1], x[c + 1], l1)
            l2 = fma(a[j, c + 2], x[c + 2], l2)
            l3 = fma(a[j, c + 3], x[c + 3], l3)
        else:
            l0 = l0 + a[j, c] * x[c]
            l1 = l1 + a[j, c + 1] * x[c + 1]
            l2 = l2 + a[j, c + 2] * x[c + 2]
            l3 = l3 + a[j, c + 3] * x[c + 3]
    return 0.0 + ((l0 + l2) + (l1 + l3))


@jit_inline
def gemv(a, x, out):  # type: ignore[no-untyped-def]
    """``out = a @ x`` for ``a`` of shape ``(rows, m)``, rounded as ``np.dot(a, x)`` is."""
    rows, m = a.shape
    if rows == 1:
        s = 0.0
        for c in range(m):
            s = fma(a[0, c], x[c], s)
        out[0] = s
        return
    tail = m & 3
    head = m - tail
    quads = rows & -4
    for j in range(rows):
        y = 0.0
        if head > 0:
            lanes = 4 if j < quads else (2 if (rows & 2) and j < quads + 2 else 1)
            y = _row_head(a, j, x, head, lanes)
        if tail == 3:
            y = y + fma(
                a[j, head + 2], x[head + 2], fma(a[j, head], x[head], a[j, head + 1] * x[head + 1])
            )
        elif tail == 2:
            y = y + fma(a[j, head], x[head], a[j, head + 1] * x[head + 1])
        elif tail == 1:
            y = fma(a[j, head], x[head], y)
        out[j] = y


__all__ = ["fma", "gemv"]
