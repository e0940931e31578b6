"""Broad phase: cheap lower bounds on the distance between two shapes (compiled kernels).

Every shape is held in a capsule (segment ``[a, b]`` and radius ``r``, see
:func:`~hydrolek_ik.collision.geometry.bounding_capsule`). For two shapes in capsules
``(a1, b1, r1)`` and ``(a2, b2, r2)``::

    distance(shape1, shape2) >= |segment1 - segment2| - r1 - r2

where ``|segment1 - segment2|`` is the exact distance between the segments. The bound is
exact for capsules and spheres, tight for the arm's long thin cylinders (where bounding
spheres are very loose), and a valid under-estimate for penetrating shapes too. The
checker computes exact coal distances only for pairs whose bound can still beat the best
distance found so far.

The kernels are compiled with Numba (cached next to this file; a few pairs' worth of
NumPy calls would cost more than the whole bound computation) and release the GIL.
"""

from __future__ import annotations

import math
from typing import Any

import numba as nb
import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
IndexArray = npt.NDArray[np.intp]

__all__ = ["ROUND_OFF", "candidates", "pair_lower_bounds", "place_capsules", "segment_distance"]

#: Subtracted from every bound: a safety allowance for round-off [m].
ROUND_OFF = 1e-9
_EPS = 1e-18

# Typed as Any: mypy cannot see through Numba dispatchers.
_jit: Any = nb.njit(cache=True, nogil=True)


@_jit
def _segment_distance(a0, a1, a2, b0, b1, b2, c0, c1, c2, d0, d1, d2):  # type: ignore[no-untyped-def]
    """Distance between segments [a, b] and [c, d] given by coordinates."""
    u0, u1, u2 = b0 - a0, b1 - a1, b2 - a2  # direction of segment 1
    v0, v1, v2 = d0 - c0, d1 - c1, d2 - c2  # direction of segment 2
    w0, w1, w2 = a0 - c0, a1 - c1, a2 - c2
    a = u0 * u0 + u1 * u1 + u2 * u2
    e = v0 * v0 + v1 * v1 + v2 * v2
    bb = u0 * v0 + u1 * v1 + u2 * v2
    c = u0 * w0 + u1 * w1 + u2 * w2
    f = v0 * w0 + v1 * w1 + v2 * w2
    if a <= _EPS and e <= _EPS:  # two points
        s = 0.0
        t = 0.0
    elif a <= _EPS:  # first segment is a point
        s = 0.0
        t = min(max(f / e, 0.0), 1.0)
    elif e <= _EPS:  # second segment is a point
        t = 0.0
        s = min(max(-c / a, 0.0), 1.0)
    else:
        denom = a * e - bb * bb
        # Closest point of the infinite lines, clamped (s = 0 for parallel segments).
        s = min(max((bb * f - c * e) / denom, 0.0), 1.0) if denom > _EPS * a * e else 0.0
        t = (bb * s + f) / e
        if t < 0.0:
            t = 0.0
            s = min(max(-c / a, 0.0), 1.0)
        elif t > 1.0:
            t = 1.0
            s = min(max((bb - c) / a, 0.0), 1.0)
    x0 = w0 + s * u0 - t * v0
    x1 = w1 + s * u1 - t * v1
    x2 = w2 + s * u2 - t * v2
    return math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)


@_jit
def _pair_bounds(caps, slot1, slot2, out):  # type: ignore[no-untyped-def]
    for k in range(slot1.shape[0]):
        p = caps[slot1[k]]
        q = caps[slot2[k]]
        dist = _segment_distance(
            p[0], p[1], p[2], p[3], p[4], p[5], q[0], q[1], q[2], q[3], q[4], q[5]
        )
        out[k] = dist - p[6] - q[6] - ROUND_OFF


@_jit
def _place(local, poses, index, out):  # type: ignore[no-untyped-def]
    for g in range(local.shape[0]):
        pose = poses[index[g]]
        for end in range(2):
            o = 3 * end
            for i in range(3):
                out[g, o + i] = (
                    pose[i, 0] * local[g, o]
                    + pose[i, 1] * local[g, o + 1]
                    + pose[i, 2] * local[g, o + 2]
                    + pose[i, 3]
                )
        out[g, 6] = local[g, 6]


@_jit
def _candidates(caps, slot1, slot2, limit, bounds, order):  # type: ignore[no-untyped-def]
    """Pairs whose bound is below ``limit``, sorted by bound: writes ``order``, returns count."""
    count = 0
    for k in range(slot1.shape[0]):
        p = caps[slot1[k]]
        q = caps[slot2[k]]
        bound = (
            _segment_distance(
                p[0], p[1], p[2], p[3], p[4], p[5], q[0], q[1], q[2], q[3], q[4], q[5]
            )
            - p[6]
            - q[6]
            - ROUND_OFF
        )
        if bound < limit:
            # insertion into the sorted prefix (few candidates pass: usually a handful)
            i = count
            while i > 0 and bounds[i - 1] > bound:
                bounds[i] = bounds[i - 1]
                order[i] = order[i - 1]
                i -= 1
            bounds[i] = bound
            order[i] = k
            count += 1
    return count


def segment_distance(a: FloatArray, b: FloatArray, c: FloatArray, d: FloatArray) -> float:
    """Distance between the segments ``[a, b]`` and ``[c, d]`` (points of shape ``(3,)``)."""
    return float(_segment_distance(*map(float, (*a, *b, *c, *d))))


def place_capsules(
    local: FloatArray,
    poses: FloatArray,
    index: IndexArray | None = None,
    out: FloatArray | None = None,
) -> FloatArray:
    """Capsules ``(G, 7)`` given in their parents' frames, moved by their parents' poses.

    Args:
        local: Capsules in the frames they are attached to.
        poses: Homogeneous poses ``(A, 4, 4)`` of those frames.
        index: Row of ``poses`` for each capsule (default: one pose per capsule).
        out: Where to write (default: a new array).
    """
    if index is None:
        index = np.arange(local.shape[0], dtype=np.intp)
    if out is None:
        out = np.empty_like(local)
    _place(local, poses, index, out)
    return out


def pair_lower_bounds(
    capsules: FloatArray, slot1: IndexArray, slot2: IndexArray, out: FloatArray | None = None
) -> FloatArray:
    """Lower bounds ``(P,)`` on the distances of the shapes in rows ``slot1``/``slot2``."""
    if out is None:
        out = np.empty(slot1.shape[0])
    _pair_bounds(capsules, slot1, slot2, out)
    return out


def candidates(
    capsules: FloatArray,
    slot1: IndexArray,
    slot2: IndexArray,
    limit: float,
    bounds: FloatArray,
    order: IndexArray,
) -> int:
    """Pairs whose lower bound is below ``limit``, in increasing order of the bound.

    Writes the first ``count`` entries of ``bounds`` (the bounds) and ``order`` (the pair
    rows, indices into ``slot1``/``slot2``), both of length ``len(slot1)``; returns ``count``.
    """
    return int(_candidates(capsules, slot1, slot2, limit, bounds, order))
