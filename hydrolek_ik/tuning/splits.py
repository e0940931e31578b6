"""The target sets of a tuning run: training (uniform, optionally plus boundary) and held-out.

The training and held-out sets come from independent seeds and are checked to be
disjoint; boundary targets put one tip-moving joint next to a limit.
"""

from __future__ import annotations

import numpy as np

from hydrolek_ik.exceptions import InvalidOption
from hydrolek_ik.model import Chain
from hydrolek_ik.targets import TargetSet, sample_targets
from hydrolek_ik.tuning.model_gain import schedule_layout

#: Held-out seed = training seed + this offset (a large prime).
HOLDOUT_SEED_OFFSET = 1000003

#: Width of the band next to a limit that :func:`sample_boundary_targets` samples in,
#: as a fraction of the joint's range.
BOUNDARY_BAND = 0.05

#: Second word of the seed of :func:`sample_boundary_targets` (an independent stream).
BOUNDARY_STREAM = 1
#: Second word of the seed of the uniform training targets: ``default_rng((seed, 2))`` is
#: independent of ``default_rng(seed)``, so training never contains the standard
#: ``sample_targets(chain, n, seed=0)`` workload that sweeps and reports are measured on.
TRAIN_STREAM = 2


def split_targets(
    chain: Chain, train: int, holdout: int, seed: int, boundary: int = 0
) -> tuple[TargetSet, TargetSet]:
    """Training targets (stream ``(seed, TRAIN_STREAM)``), held-out (``seed + HOLDOUT_SEED_OFFSET``).

    With ``boundary > 0``, that many :func:`sample_boundary_targets` (seeded from
    ``seed``, an independent stream) are appended to the ``train`` uniform ones; the
    held-out set is never changed by it.

    Raises:
        InvalidOption: Non-positive counts, negative ``boundary`` or negative seed.
        RuntimeError: The two sets share a target (never expected; checked anyway).
    """
    for name, value in (("train", train), ("holdout", holdout)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
            raise InvalidOption(f"{name} must be a positive integer; got {value!r}")
    if isinstance(boundary, bool) or not isinstance(boundary, (int, np.integer)) or boundary < 0:
        raise InvalidOption(f"boundary must be an integer >= 0; got {boundary!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InvalidOption(f"seed must be an integer >= 0; got {seed!r}")
    training = sample_targets(chain, int(train), int(seed), stream=TRAIN_STREAM)
    if boundary:
        extra = sample_boundary_targets(chain, int(boundary), int(seed))
        sampled = [t.configurations for t in (training, extra)]
        training = TargetSet(
            np.vstack([training.positions, extra.positions]),
            configurations=np.vstack([q for q in sampled if q is not None]),
            seed=int(seed),
        )
    held_out = sample_targets(chain, int(holdout), int(seed) + HOLDOUT_SEED_OFFSET)
    assert_disjoint(training, held_out)
    return training, held_out


def sample_boundary_targets(chain: Chain, count: int, seed: int) -> TargetSet:
    """Targets near the workspace boundary: one joint next to one of its limits.

    Uniform joint samples, then one joint per sample (drawn among the joints that move
    the tip, :func:`schedule_layout`) is moved into the outer :data:`BOUNDARY_BAND` of
    its range at its lower or upper end (equally likely). These are the configurations
    a constant or scheduled gain fails on (its failures end with joints pinned at
    limits), far rarer among uniform samples; the rng is
    ``numpy.random.default_rng((seed, BOUNDARY_STREAM))``.
    """
    rng = np.random.default_rng((int(seed), BOUNDARY_STREAM))
    joints, _ = schedule_layout(chain)
    qs = chain.random_configurations(int(count), rng)
    pick = np.asarray(joints)[rng.integers(0, len(joints), int(count))]
    at_upper = rng.random(int(count)) < 0.5
    depth = BOUNDARY_BAND * rng.random(int(count))
    lower, span = chain.lower[pick], (chain.upper - chain.lower)[pick]
    rows = np.arange(int(count))
    qs[rows, pick] = np.where(at_upper, lower + (1.0 - depth) * span, lower + depth * span)
    poses = chain.fk_batch(qs)
    return TargetSet(poses[:, :3, 3].copy(), None, qs, int(seed))


def assert_disjoint(a: TargetSet, b: TargetSet, atol: float = 1e-9) -> None:
    """Raise ``RuntimeError`` when a target of ``a`` is also in ``b`` (within ``atol`` m)."""
    pa, pb = a.positions, b.positions
    for start in range(0, len(pa), 256):
        d = np.abs(pa[start : start + 256, None, :] - pb[None, :, :]).max(axis=2)
        if np.any(d <= atol):
            raise RuntimeError("training and held-out targets overlap")
