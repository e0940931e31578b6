"""Gains derived from the model: the weighted damped pseudo-inverse of the position Jacobian.

Also the layout of a gain schedule (which joints it is scheduled on, how many bins
each), which the scheduled search spaces and the boundary targets share.
"""

from __future__ import annotations

import numpy as np

from hydrolek_ik.model import Chain, FloatArray

#: Upper bound on the number of cells of a gain schedule.
MAX_CELLS = 1024


def weighted_pinv_matrix(
    chain: Chain,
    q_ref: FloatArray,
    weights: FloatArray,
    damping: float,
) -> FloatArray:
    """``W J^T (J W J^T + damping s^2 I)^-1`` for the position Jacobian ``J`` at ``q_ref``.

    ``s`` is the largest singular value of ``J W^1/2`` (so ``damping`` is relative).
    Shape ``(n, 3)``, SI units (rad or m per m).
    """
    jac = chain.jacobian(np.asarray(q_ref, dtype=float))[:3].copy()
    w = np.asarray(weights, dtype=float)
    jw = jac * w[None, :]
    s = float(np.linalg.norm(jac * np.sqrt(w)[None, :], 2))
    m = jw @ jac.T + damping * max(s * s, 1e-12) * np.eye(3)
    return np.asarray(jw.T @ np.linalg.inv(m), dtype=float)


def schedule_layout(chain: Chain, max_cells: int = MAX_CELLS) -> tuple[list[int], int]:
    """Joints to schedule on and bins per joint.

    The scheduled joints are those whose position-Jacobian column is not negligible
    (some joint, e.g. a final roll about the tool axis, may not move the tip at all);
    the bins per joint are the largest ``b <= 4`` with ``b^k <= max_cells``.
    """
    qs = chain.random_configurations(64, np.random.default_rng(0))
    cols = np.linalg.norm(chain.jacobian_batch(qs)[:, :3, :], axis=1).max(axis=0)
    joints = [int(j) for j in np.flatnonzero(cols > 1e-6 * max(float(cols.max()), 1e-12))]
    bins = 4
    while bins > 2 and bins ** len(joints) > max_cells:
        bins -= 1
    while len(joints) > 1 and bins ** len(joints) > max_cells:
        joints = joints[:-1]  # drop the joint nearest the tip
    return joints, bins


def weighted_pinv_batch(
    chain: Chain, qs: FloatArray, weights: FloatArray, damping: float
) -> FloatArray:
    """:func:`weighted_pinv_matrix` at many configurations ``(K, n)`` -> ``(K, n, 3)``.

    ``weights`` is one weight vector ``(n,)`` for every configuration, or one per
    configuration ``(K, n)``.
    """
    jac = chain.jacobian_batch(qs)[:, :3, :]
    w = np.asarray(weights, dtype=float)
    w = np.broadcast_to(w[None, :] if w.ndim == 1 else w, (jac.shape[0], jac.shape[2]))
    jw = jac * w[:, None, :]
    s = np.linalg.norm(jac * np.sqrt(w)[:, None, :], ord=2, axis=(1, 2))
    m = jw @ np.swapaxes(jac, 1, 2) + (damping * np.maximum(s * s, 1e-12))[:, None, None] * np.eye(
        3
    )
    return np.asarray(np.swapaxes(jw, 1, 2) @ np.linalg.inv(m), dtype=float)
