"""The kernels' matrix-vector product rounds exactly as numpy's np.dot (OpenBLAS) does.

The compiled state-space attempt is bit-identical to its Python reference only while this
holds; on another BLAS or CPU family it may not, and this test is the one that says so.
"""

from __future__ import annotations

import numba as nb
import numpy as np
import pytest

from hydrolek_ik.solvers.blas_order import diagonal_gemv, fma, gemv


@nb.njit(cache=False)
def _gemv(a, x, out):  # type: ignore[no-untyped-def]
    gemv(a, x, out)


@nb.njit(cache=False)
def _fma(a, b, c):  # type: ignore[no-untyped-def]
    return fma(a, b, c)


def test_fma_rounds_once() -> None:
    # (1 + 2^-30)^2 - 1 - 2^-29 = 2^-60 exactly; the unfused expression gives 0.
    a = 1.0 + 2.0**-30
    assert _fma(a, a, -(1.0 + 2.0**-29)) == 2.0**-60
    assert a * a - (1.0 + 2.0**-29) == 0.0


@pytest.mark.parametrize("rows", range(1, 13))
def test_gemv_equals_numpy_dot_bitwise(rows: int) -> None:
    rng = np.random.default_rng(rows)
    bad = []
    for m in range(1, 21 if rows > 1 else 16):
        for _ in range(60):
            a = rng.standard_normal((rows, m)) * rng.choice([1e-3, 1.0, 1e3])
            x = rng.standard_normal(m)
            expected = np.empty(rows)
            np.dot(a, x, out=expected)
            got = np.empty(rows)
            _gemv(a, x, got)
            if not np.array_equal(expected, got):
                bad.append(m)
                break
    assert bad == [], (
        f"np.dot rounds differently from blas_order.gemv for ({rows}, m) matrices, m in {bad}: "
        f"this BLAS / CPU is not the one the kernels mirror (see hydrolek_ik/solvers/blas_order.py)"
    )


@nb.njit(cache=False)
def _diagonal_gemv(a, diagonal, x, out):  # type: ignore[no-untyped-def]
    diagonal_gemv(a, diagonal, x, out)


@pytest.mark.parametrize("n", [1, 2, 3, 6, 7, 9])
def test_diagonal_shortcut_equals_numpy_dot_bitwise(n: int) -> None:
    rng = np.random.default_rng(n)
    for trial in range(200):
        a = np.diag(rng.standard_normal(n) * rng.choice([0.0, 1.0, -1e-3], size=n))
        x = rng.standard_normal(n) * rng.choice([0.0, 1.0, -0.0], size=n)
        if trial % 20 == 0:
            x[trial % n] = np.inf
        expected = np.empty(n)
        with np.errstate(invalid="ignore"):  # 0 * inf
            np.dot(a, x, out=expected)
        got = np.empty(n)
        _diagonal_gemv(a, True, x, got)
        assert np.array_equal(expected, got, equal_nan=True), (a, x)
        if n > 1:  # one row: numpy keeps a product's -0.0 (the sign of a zero, nothing else)
            assert np.array_equal(np.signbit(expected), np.signbit(got)), (a, x)
