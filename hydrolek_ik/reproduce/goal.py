"""The paper's single goal (-10, 50, -20): a dense reachability search over its readings,
and the documented reachable substitute used by Figs. 4 and 5."""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from hydrolek_ik.model import Chain, FloatArray
from hydrolek_ik.reproduce.paper import PAPER_GOAL, SUBSTITUTE_FRACTION

#: Configurations sampled and forward-solved at a time.
_CHUNK = 100_000


def _readings() -> list[tuple[str, tuple[int, ...], tuple[int, ...]]]:
    """Every signed axis permutation: (description, permutation, signs)."""
    names = ("a", "b", "c")
    out = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1, -1), repeat=3):
            parts = [
                f"{axis}={'-' if s < 0 else ''}{names[p]}"
                for axis, p, s in zip("xyz", perm, signs, strict=True)
            ]
            out.append((", ".join(parts), perm, signs))
    return out


def _refine(chain: Chain, goal: FloatArray, q0: FloatArray) -> tuple[float, FloatArray]:
    """Bounded least squares ``min |fk(q) - goal|`` from ``q0``; (distance [m], q)."""
    lo, hi = np.asarray(chain.lower), np.asarray(chain.upper)
    span = np.maximum(hi - lo, 1e-12)

    def residual(q: FloatArray) -> FloatArray:
        return np.asarray(chain.fk_position(q) - goal)

    def jac(q: FloatArray) -> FloatArray:
        return np.asarray(chain.jacobian(q)[:3])

    x0 = np.clip(q0, lo + 1e-9 * span, hi - 1e-9 * span)
    sol = least_squares(
        residual, x0, jac=jac, bounds=(lo, hi), xtol=1e-14, ftol=1e-14, gtol=1e-14, max_nfev=2000
    )
    q = np.clip(sol.x, lo, hi)
    return float(np.linalg.norm(residual(q))), q


def _sample_tips(chain: Chain, samples: int, seed: int) -> tuple[FloatArray, FloatArray]:
    """``samples`` configurations uniform within the limits and their tip positions."""
    rng = np.random.default_rng(seed)
    qs_parts, ps_parts = [], []
    left = samples
    while left > 0:
        m = min(_CHUNK, left)
        q = chain.random_configurations(m, rng)
        qs_parts.append(q)
        ps_parts.append(chain.fk_batch(q)[:, :3, 3])
        left -= m
    return np.concatenate(qs_parts), np.concatenate(ps_parts)


def _closest(
    chain: Chain, qs: FloatArray, ps: FloatArray, goal: FloatArray, refine_starts: int
) -> tuple[float, FloatArray]:
    """Closest tip distance to ``goal`` [m] and its q: the nearest samples, then refined."""
    d2 = np.einsum("ij,ij->i", ps - goal, ps - goal)
    k = min(refine_starts, len(d2))
    nearest = np.argpartition(d2, k - 1)[:k]
    best_d, best_q = (
        math.sqrt(float(d2[nearest].min())),
        qs[nearest[np.argmin(d2[nearest])]],
    )
    for i in nearest:
        dist, q = _refine(chain, goal, qs[i])
        if dist < best_d:
            best_d, best_q = dist, q
    return best_d, best_q


def search_goal_readings(
    chain: Chain,
    goal: Sequence[float] = PAPER_GOAL,
    units: Sequence[tuple[str, float]] = (("mm", 1e-3), ("cm", 1e-2)),
    samples: int = 1_000_000,
    refine_starts: int = 8,
    seed: int = 1,
) -> list[dict[str, Any]]:
    """Closest approach of the tip to every reading of the paper's single goal.

    Samples ``samples`` configurations uniformly within the limits, and for each reading
    (unit x signed axis permutation of ``goal`` = (a, b, c)) refines the ``refine_starts``
    nearest samples by bounded least squares.

    Returns:
        One dictionary per reading, nearest first: ``unit``, ``reading``, ``goal_m``,
        ``distance_m``, ``q_nearest`` [rad], ``paper_frame`` (True for the y-up frame
        reading x=a, y=-c, z=b, i.e. paper axes = (x, z, -y) of the DH base frame).
    """
    qs, ps = _sample_tips(chain, samples, seed)
    g = np.asarray(goal, dtype=float)
    out = []
    for unit, scale in units:
        for desc, perm, signs in _readings():
            v = np.array([signs[j] * g[perm[j]] for j in range(3)]) * scale
            best_d, best_q = _closest(chain, qs, ps, v, refine_starts)
            out.append(
                {
                    "unit": unit,
                    "reading": desc,
                    "goal_m": v.tolist(),
                    "distance_m": best_d,
                    "q_nearest": np.asarray(best_q).tolist(),
                    "paper_frame": perm == (0, 2, 1) and signs == (1, -1, 1),
                }
            )
    out.sort(key=lambda r: r["distance_m"])
    return out


def substitute_goal(chain: Chain, nearest_q: Sequence[float]) -> tuple[FloatArray, FloatArray]:
    """The documented reachable stand-in for the paper's goal: ``(position [m], q)``.

    ``q = q* + SUBSTITUTE_FRACTION (q_mid - q*)`` where ``q*`` is the configuration closest
    to the nearest reading of the goal (on the joint-limit boundary): a point near the
    paper's goal but strictly inside the limits.
    """
    q_star = np.asarray(nearest_q, dtype=float)
    q = q_star + SUBSTITUTE_FRACTION * (chain.mid_configuration - q_star)
    return np.asarray(chain.fk_position(q)).copy(), q
