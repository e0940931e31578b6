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

import math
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
def _head_fused(a, j, x, head):  # type: ignore[no-untyped-def]
    """First ``head`` (a multiple of 4) terms of row ``j``: 4 fused lanes (the 4x4 kernel)."""
    l0 = 0.0
    l1 = 0.0
    l2 = 0.0
    l3 = 0.0
    for c in range(0, head, 4):
        l0 = fma(a[j, c], x[c], l0)
        l1 = fma(a[j, c + 1], x[c + 1], l1)
        l2 = fma(a[j, c + 2], x[c + 2], l2)
        l3 = fma(a[j, c + 3], x[c + 3], l3)
    return 0.0 + ((l0 + l2) + (l1 + l3))


@jit_inline
def _head_pair(a, j, x, head):  # type: ignore[no-untyped-def]
    """First ``head`` terms of row ``j``: 2 plain lanes (the 4x2 kernel of rows 4k, 4k+1)."""
    even = 0.0
    odd = 0.0
    for c in range(0, head, 2):
        even = even + a[j, c] * x[c]
        odd = odd + a[j, c + 1] * x[c + 1]
    return 0.0 + (even + odd)


@jit_inline
def _head_plain(a, j, x, head):  # type: ignore[no-untyped-def]
    """First ``head`` terms of the last row: 4 plain lanes (the 4x1 kernel)."""
    l0 = 0.0
    l1 = 0.0
    l2 = 0.0
    l3 = 0.0
    for c in range(0, head, 4):
        l0 = l0 + a[j, c] * x[c]
        l1 = l1 + a[j, c + 1] * x[c + 1]
        l2 = l2 + a[j, c + 2] * x[c + 2]
        l3 = l3 + a[j, c + 3] * x[c + 3]
    return 0.0 + ((l0 + l2) + (l1 + l3))


@jit_inline
def gemv(a, x, out):  # type: ignore[no-untyped-def]
    """``out = a @ x`` for ``a`` of shape ``(rows, m)``, rounded as ``np.dot(a, x)`` is.

    The branches on the shape stand outside the row loops, so that the rows pipeline.
    """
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
    pairs = quads + (rows & 2)
    if head > 0:
        for j in range(quads):
            out[j] = _head_fused(a, j, x, head)
        for j in range(quads, pairs):
            out[j] = _head_pair(a, j, x, head)
        for j in range(pairs, rows):
            out[j] = _head_plain(a, j, x, head)
    else:
        for j in range(rows):
            out[j] = 0.0
    if tail == 3:
        x0, x1, x2 = x[head], x[head + 1], x[head + 2]
        for j in range(rows):
            out[j] = out[j] + fma(a[j, head + 2], x2, fma(a[j, head], x0, a[j, head + 1] * x1))
    elif tail == 2:
        x0, x1 = x[head], x[head + 1]
        for j in range(rows):
            out[j] = out[j] + fma(a[j, head], x0, a[j, head + 1] * x1)
    elif tail == 1:
        x0 = x[head]
        for j in range(rows):
            out[j] = fma(a[j, head], x0, out[j])


@jit_inline
def diagonal_gemv(a, diagonal, x, out):  # type: ignore[no-untyped-def]
    """:func:`gemv`, faster when the caller knows ``a`` is diagonal (square).

    With finite ``x`` every off-diagonal product is an exact zero and every sum with it
    exact, so ``np.dot`` returns the rounded diagonal products (``+0.0`` for a zero, as
    its sums start from ``+0.0``); a non-finite ``x`` (``0 * inf = nan``) takes the full
    product.
    """
    if diagonal:
        n = x.shape[0]
        finite = True
        for j in range(n):
            if not math.isfinite(x[j]):
                finite = False
        if finite:
            for j in range(n):
                out[j] = 0.0 + a[j, j] * x[j]
            return
    gemv(a, x, out)


__all__ = ["diagonal_gemv", "fma", "gemv"]
