"""Model-derived ``state-space`` search spaces: ``jacobian``, ``scheduled``, ``scheduled-limits``.

``B`` is a weighted damped pseudo-inverse of the position Jacobian (one matrix at a
searched reference configuration, or a table of them over a joint-space grid); the
optimiser searches the few numbers that shape it (gain, momentum, joint weights, damping,
reference, and for ``scheduled-limits`` cell edges and limit-bin weights).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from hydrolek_ik.model import Chain, FloatArray
from hydrolek_ik.solvers.state_space import model_gain_params
from hydrolek_ik.tuning.model_gain import (
    schedule_layout,
    weighted_pinv_batch,
    weighted_pinv_matrix,
)
from hydrolek_ik.tuning.space import SearchSpace


def jacobian_state_space(chain: Chain) -> SearchSpace:
    n = chain.n
    lower, upper = chain.lower, chain.upper
    names = (
        ["log10 gain", "a"]
        + [f"log10 w[{i}]" for i in range(n)]
        + ["log10 damping"]
        + [f"q_ref[{i}] (fraction of range)" for i in range(n)]
    )

    def decode(u: FloatArray) -> dict[str, Any]:
        u = np.clip(u, -1.0, 1.0)
        gain = 10.0 ** (math.log10(0.5) + 0.6 * float(u[0]))
        a = 0.9 * float(u[1])
        weights = 10.0 ** (1.5 * u[2 : 2 + n])
        damping = 10.0 ** (-3.0 + 2.0 * float(u[2 + n]))
        frac = 0.5 + 0.5 * u[3 + n : 3 + 2 * n]
        q_ref = lower + frac * (upper - lower)
        b = gain * (1.0 - a) * weighted_pinv_matrix(chain, q_ref, weights, damping)
        return model_gain_params(b, leak=a)

    return SearchSpace(
        "state-space",
        "jacobian",
        "jacobian",
        names,
        decode,
        f"B = g(1-a) W J(q_ref)^T (J W J^T + lambda)^-1, A = aI, C = I; searched: gain, a, "
        f"joint weights, damping, q_ref ({len(names)} numbers)",
    )


#: Largest shift of a schedule edge in the ``scheduled-limits`` strategy, as a fraction
#: of the uniform bin width (0.8: neighbouring bins may shrink to 0.2 of the width).
EDGE_SHIFT = 0.8

#: Decades by which the ``scheduled-limits`` strategy may scale a joint's weight in its
#: lowest and in its highest bin.
LIMIT_WEIGHT_DECADES = 1.0

#: ``stall_iterations`` of the ``scheduled-limits`` tables (the solver's default is 25).
LIMIT_STALL_ITERATIONS = 200


def _bin_fractions(bins: int, shifts: FloatArray | None) -> FloatArray:
    """Inner edges of ``bins`` bins as fractions of the range, optionally shifted.

    ``shifts`` in ``[-1, 1]`` moves edge ``k`` (uniformly at ``k / bins``) by up to
    :data:`EDGE_SHIFT` bin widths; the edges are then sorted and kept strictly increasing.
    """
    frac = np.arange(1, bins) / bins
    if shifts is None:
        return frac
    frac = np.sort(frac + EDGE_SHIFT / bins * np.clip(shifts, -1.0, 1.0))
    for i in range(1, frac.size):
        frac[i] = max(frac[i], frac[i - 1] + 1e-3)
    return frac


def scheduled_state_space(chain: Chain, limits: bool = False) -> SearchSpace:
    n = chain.n
    lower, upper = chain.lower, chain.upper
    span = upper - lower
    joints, bins = schedule_layout(chain)
    k = len(joints)
    free = [j for j in range(n) if j not in joints]
    names = (
        ["log10 gain", "a"]
        + [f"log10 w[{i}]" for i in range(n)]
        + ["log10 damping"]
        + [f"q_ref[{j}] (fraction of range)" for j in free]
    )
    head = len(names)
    if limits:
        names += [f"edge[{j},{e}] shift" for j in joints for e in range(1, bins)]
        names += [f"log10 w_{side}[{j}]" for j in joints for side in ("low", "high")]
    bin_index = np.array(np.meshgrid(*[np.arange(bins)] * k, indexing="ij")).reshape(k, -1).T
    # (cells, k), C order: the last scheduled joint varies fastest

    def decode(u: FloatArray) -> dict[str, Any]:
        u = np.clip(u, -1.0, 1.0)
        gain = 10.0 ** (math.log10(0.5) + 0.6 * float(u[0]))
        a = 0.9 * float(u[1])
        weights = 10.0 ** (1.5 * u[2 : 2 + n])
        damping = 10.0 ** (-3.0 + 2.0 * float(u[2 + n]))
        q_ref = chain.mid_configuration.copy()
        for i, j in enumerate(free):
            q_ref[j] = lower[j] + (0.5 + 0.5 * float(u[3 + n + i])) * span[j]
        m = bins - 1
        fracs = [
            _bin_fractions(bins, u[head + i * m : head + (i + 1) * m] if limits else None)
            for i in range(k)
        ]
        edges = [lower[j] + f * span[j] for j, f in zip(joints, fracs, strict=True)]
        mids = []
        for j, f in zip(joints, fracs, strict=True):
            b = np.concatenate([[0.0], f, [1.0]])
            mids.append(lower[j] + 0.5 * (b[1:] + b[:-1]) * span[j])
        qs = np.tile(q_ref, (bin_index.shape[0], 1))
        for i, j in enumerate(joints):
            qs[:, j] = mids[i][bin_index[:, i]]
        if limits:
            # Weighted least norm by cell: each joint's weight scaled in its own lowest
            # and highest bin (the cells where it sits next to a limit).
            lw = u[head + k * m : head + k * m + 2 * k].reshape(k, 2)
            cell_w = np.tile(weights, (bin_index.shape[0], 1))
            for i, j in enumerate(joints):
                scale = np.ones(bins)
                scale[0] *= 10.0 ** (LIMIT_WEIGHT_DECADES * lw[i, 0])
                scale[-1] *= 10.0 ** (LIMIT_WEIGHT_DECADES * lw[i, 1])
                cell_w[:, j] *= scale[bin_index[:, i]]
            table = weighted_pinv_batch(chain, qs, cell_w, damping)
        else:
            table = weighted_pinv_batch(chain, qs, weights, damping)
        table = np.round(gain * (1.0 - a) * table, 6)  # keeps the parameter file compact
        mid = chain.mid_configuration
        mid_cell = 0
        for i, j in enumerate(joints):
            mid_cell = mid_cell * bins + int(np.searchsorted(edges[i], mid[j], side="right"))
        out = model_gain_params(table[mid_cell], leak=a)
        out["schedule"] = {"joints": joints, "edges": [e.tolist() for e in edges], "B": table}
        if limits:
            out["stall_iterations"] = LIMIT_STALL_ITERATIONS
        return out

    cells = bin_index.shape[0]
    if limits:
        description = (
            f"B table over joints {joints} ({bins} bins each, {cells} cells, edges searched) "
            f"from g(1-a) W_cell J^T (J W_cell J^T + lambda)^-1 at the cell centres, W_cell = "
            f"W scaled per joint in its lowest/highest bin, A = aI, C = I, stall_iterations "
            f"{LIMIT_STALL_ITERATIONS}; searched: gain, a, joint weights, damping, reference "
            f"of the other joints, edge shifts, limit-bin weight scales ({len(names)} numbers)"
        )
    else:
        description = (
            f"B table over joints {joints} ({bins} bins each, {cells} cells) from "
            f"g(1-a) W J^T (J W J^T + lambda)^-1 at the cell centres, A = aI, C = I; searched: "
            f"gain, a, joint weights, damping, reference of the other joints ({len(names)} "
            f"numbers)"
        )
    return SearchSpace(
        "state-space",
        "scheduled-limits" if limits else "scheduled",
        "jacobian",
        names,
        decode,
        description,
        stage_dimension=head if limits else None,
    )
