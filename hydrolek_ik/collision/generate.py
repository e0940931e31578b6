"""Generating an SRDF's self-collision matrix by sampling, as MoveIt's Setup Assistant does.

Every pair of links that both carry collision geometry is classified in this order (a
pair takes the first reason that applies):

1. ``Adjacent``: joined by a joint, geometry-less links in between being transparent
   (:func:`~hydrolek_ik.collision.topology.adjacent_links`);
2. ``Always``: in collision in at least :data:`ALWAYS_FRACTION` of the samples (e.g.
   ``{side}_link_2`` against ``{side}_base``, which overlap by construction);
3. ``Never``: in collision in none of the samples.

Pairs in collision in some samples only stay enabled (arm against arm, gripper against
chassis). Samples draw *every* configuration coordinate of the robot (both arms and both
grippers) uniformly within its limits, from ``numpy.random.default_rng(seed)``; a link
pair counts as in collision in a sample when any of its geometry pairs is (coal's
``collide``: touching or penetrating). Same robot, samples and seed: same SRDF, byte for
byte. "Never" is a statistical verdict: a pair that collides in a tiny corner of the
joint space can be missed, as in MoveIt; more samples make that less likely.

The output also holds the planning groups (``left_arm``, ``right_arm``: ``{side}_base``
to ``{side}_tool0``, for robots that have those links) and their ``home`` group state
(:data:`HYDROLEK_HOME`).
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from hydrolek_ik.collision.geometry import build_geometry
from hydrolek_ik.collision.srdf import SRDF, DisabledPair, Group, GroupState
from hydrolek_ik.collision.topology import adjacent_links, link_edges
from hydrolek_ik.exceptions import InvalidOption
from hydrolek_ik.model import RobotModel

__all__ = [
    "ALWAYS_FRACTION",
    "HYDROLEK_HOME",
    "CollisionStatistics",
    "GroupSpec",
    "default_groups",
    "generate_srdf",
    "sample_collisions",
]

#: A pair in collision in at least this fraction of the samples is disabled as "Always".
ALWAYS_FRACTION = 0.95

#: The HydroLek arms' ``home`` (folded) pose [rad], joint_1 .. joint_6, both arms alike:
#: no swing (the arms parallel, 0.4 m apart), upper arm raised 1.0 rad, forearm folded
#: down 0.6 rad, wrist pitched down 1.2 rad: tool0 0.69 m in front of its arm base at
#: the base's height, pointing 46 deg below the horizontal. Every joint is at least
#: 0.13 rad inside its limits; the pose is clear of the chassis (> 4 cm), the other arm
#: (0.4 m) and itself.
HYDROLEK_HOME: tuple[float, ...] = (0.0, 1.0, -0.6, 0.0, -1.2, 0.0)


@dataclass(frozen=True)
class GroupSpec:
    """A planning group to write: a chain and the joint values of its ``home`` state."""

    name: str
    base: str
    tip: str
    home: Mapping[str, float] = field(default_factory=dict)


def default_groups(robot: RobotModel) -> list[GroupSpec]:
    """``left_arm`` and ``right_arm`` with :data:`HYDROLEK_HOME`, for the arms the robot has."""
    frames = set(robot.frame_names)
    joints = set(robot.joint_names)
    groups = []
    for side in ("left", "right"):
        names = [f"{side}_joint_{k}" for k in range(1, len(HYDROLEK_HOME) + 1)]
        if {f"{side}_base", f"{side}_tool0"} <= frames and set(names) <= joints:
            home = dict(zip(names, HYDROLEK_HOME, strict=True))
            groups.append(GroupSpec(f"{side}_arm", f"{side}_base", f"{side}_tool0", home))
    return groups


@dataclass(frozen=True)
class CollisionStatistics:
    """Link-pair collision counts over random samples.

    Attributes:
        samples: Number of samples drawn.
        seed: Seed of ``numpy.random.default_rng``.
        adjacent: Adjacent link pairs (not sampled).
        counts: Samples in collision per non-adjacent pair of links with geometry.
        seconds: Wall-clock time of the sampling.
    """

    samples: int
    seed: int
    adjacent: frozenset[frozenset[str]]
    counts: Mapping[frozenset[str], int]
    seconds: float


def sample_collisions(robot: RobotModel, samples: int, seed: int) -> CollisionStatistics:
    """Count, for every non-adjacent link pair, the random samples it collides in.

    Raises:
        InvalidOption: ``samples`` < 1 or ``seed`` < 0.
    """
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise InvalidOption(f"samples must be an integer >= 1, got {samples!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InvalidOption(f"seed must be an integer >= 0, got {seed!r}")
    started = time.perf_counter()
    geometry = build_geometry(robot)
    geom, bodies = geometry.model, geometry.bodies
    adjacent = frozenset(adjacent_links(link_edges(robot.urdf_xml), set(geometry.robot_links)))
    link_pairs: list[frozenset[str]] = []
    index: dict[frozenset[str], int] = {}
    pair_link = []
    for i, j in itertools.combinations(range(len(bodies)), 2):
        key = frozenset((bodies[i], bodies[j]))
        if bodies[i] == bodies[j] or key in adjacent:
            continue
        geom.addCollisionPair(pin.CollisionPair(i, j))
        if key not in index:
            index[key] = len(link_pairs)
            link_pairs.append(key)
        pair_link.append(index[key])
    counts = _count(
        robot.pin_model, geom, np.array(pair_link, dtype=np.intp), len(link_pairs), samples, seed
    )
    return CollisionStatistics(
        samples=samples,
        seed=seed,
        adjacent=adjacent,
        counts={key: int(counts[k]) for k, key in enumerate(link_pairs)},
        seconds=time.perf_counter() - started,
    )


def _count(
    model: pin.Model,
    geom: pin.GeometryModel,
    pair_link: np.ndarray,
    n_links: int,
    samples: int,
    seed: int,
) -> np.ndarray:
    """Per link pair, the number of samples in which any of its geometry pairs collides."""
    data = model.createData()
    gdata = pin.GeometryData(geom)
    lower = np.where(np.isfinite(model.lowerPositionLimit), model.lowerPositionLimit, -np.pi)
    upper = np.where(np.isfinite(model.upperPositionLimit), model.upperPositionLimit, np.pi)
    rng = np.random.default_rng(seed)
    counts = np.zeros(n_links, dtype=np.int64)
    results = gdata.collisionResults
    for _ in range(samples):
        q = lower + (upper - lower) * rng.random(model.nq)
        pin.computeCollisions(model, data, geom, gdata, q, False)
        hits = [p for p, result in enumerate(results) if result.isCollision()]
        if hits:
            counts[np.unique(pair_link[hits])] += 1
    return counts


def generate_srdf(
    robot: RobotModel,
    samples: int = 10_000,
    seed: int = 0,
    groups: Sequence[GroupSpec] | None = None,
    command: str | None = None,
) -> tuple[SRDF, CollisionStatistics]:
    """An SRDF for ``robot``: adjacent/always/never pairs disabled, groups and home states.

    Args:
        robot: The whole robot.
        samples: Random configurations sampled.
        seed: Seed of the sampling.
        groups: Planning groups to write (default: :func:`default_groups`).
        command: The command line recorded in the file's comment (default: the library
            call).

    Returns:
        The SRDF and the sampling statistics it was made from.
    """
    stats = sample_collisions(robot, samples, seed)
    disabled = [_disabled(pair, "Adjacent") for pair in stats.adjacent]
    for pair, count in stats.counts.items():
        if count >= ALWAYS_FRACTION * samples:
            disabled.append(_disabled(pair, "Always"))
        elif count == 0:
            disabled.append(_disabled(pair, "Never"))
    specs = default_groups(robot) if groups is None else list(groups)
    states = tuple(
        GroupState("home", g.name, tuple((name, float(v)) for name, v in g.home.items()))
        for g in specs
        if g.home
    )
    srdf = SRDF(
        robot=robot.name,
        disabled=tuple(disabled),
        groups=tuple(Group(g.name, (g.base, g.tip)) for g in specs),
        group_states=states,
    )
    comment = _comment(robot, srdf, samples, seed, command)
    return SRDF(srdf.robot, srdf.disabled, srdf.groups, srdf.group_states, comment), stats


def _disabled(pair: frozenset[str], reason: str) -> DisabledPair:
    first, second = sorted(pair)
    return DisabledPair(first, second, reason)


def _comment(robot: RobotModel, srdf: SRDF, samples: int, seed: int, command: str | None) -> str:
    reasons = srdf.reasons()
    counts = ", ".join(f"{reasons.get(r, 0)} {r}" for r in ("Adjacent", "Always", "Never"))
    call = command or f"hydrolek_ik.collision.generate_srdf(robot, samples={samples}, seed={seed})"
    text = (
        " GENERATED FILE - do not edit by hand. Regenerate with:\n"
        f"       {call}\n"
        f"     Robot {robot.name!r}, URDF sha256 {robot.model_hash}.\n"
        f"     Self-collision matrix from {samples} configurations of every joint of the robot,\n"
        f"     drawn uniformly within the limits (numpy default_rng, seed {seed}).\n"
        f"     Disabled link pairs: {counts}.\n"
        "       Adjacent: joined by a joint (links without collision geometry are transparent);\n"
        f"       Always: in collision in at least {ALWAYS_FRACTION:.0%} of the samples;\n"
        "       Never: in collision in none of the samples.\n"
    )
    if srdf.group_states:
        groups = ", ".join(state.group for state in srdf.group_states)
        text += f"     Group states 'home' ({groups}): see hydrolek_ik.collision.HYDROLEK_HOME.\n"
    if "--" in text:  # "--" cannot appear inside an XML comment
        text = (
            text.replace("--", "- -")
            + "     ('- -' stands for two dashes: XML comments cannot hold them.)\n"
        )
    return text
