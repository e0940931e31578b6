"""The goals of a multi-goal solve, (tip frame, Target) pairs, and the chains they define.

Every goal's chain runs from one common base frame to the goal's tip frame; the chains
must not share a joint (:class:`~hydrolek_ik.exceptions.ChainsShareJoints`), so that the
joint vector of the whole problem is the chains' vectors side by side: goals in the order
given, each chain's joints in chain order (base to tip).
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from hydrolek_ik.exceptions import ChainsShareJoints, InvalidConfiguration, InvalidTarget
from hydrolek_ik.model import Chain, FloatArray, RobotModel
from hydrolek_ik.targets import Target

__all__ = ["Goal", "as_goals", "goal_chains", "split_configuration"]


@dataclass(frozen=True)
class Goal:
    """One tip's target in a multi-goal solve.

    Attributes:
        frame: The tip frame (a link of the robot), e.g. ``"left_tool0"``.
        target: Its target, in the common base frame [m].
    """

    frame: str
    target: Target

    def __post_init__(self) -> None:
        if not isinstance(self.frame, str) or not self.frame:
            raise InvalidTarget(f"a goal's frame must be a frame name; got {self.frame!r}")
        if not isinstance(self.target, Target):
            object.__setattr__(self, "target", Target(self.target))  # validates a position


def as_goals(goals: Any) -> tuple[Goal, ...]:
    """Goals from :class:`Goal` objects, ``(frame, target)`` pairs or a ``{frame: target}``
    mapping (a target may be a :class:`Target` or a position ``(3,)`` [m]).

    Raises:
        InvalidTarget: No goal, a malformed one, or two goals for the same frame.
    """
    items = list(goals.items()) if isinstance(goals, Mapping) else goals
    if isinstance(items, (str, bytes)) or not isinstance(items, Sequence) or not items:
        raise InvalidTarget(
            "goals must be a non-empty sequence of (frame, target) pairs or a mapping "
            f"frame -> target; got {type(goals).__name__}"
        )
    out = []
    for item in items:
        if isinstance(item, Goal):
            out.append(item)
            continue
        if not isinstance(item, (tuple, list)) or len(item) != 2:
            raise InvalidTarget(f"a goal is a (frame, target) pair; got {item!r}")
        out.append(Goal(item[0], item[1]))
    frames = [g.frame for g in out]
    repeated = sorted({f for f in frames if frames.count(f) > 1})
    if repeated:
        raise InvalidTarget(f"one goal per tip frame; repeated: {', '.join(repeated)}")
    return tuple(out)


def goal_chains(robot: RobotModel, base: str, frames: Sequence[str]) -> tuple[Chain, ...]:
    """The chain from ``base`` to each frame, checked to share no joint.

    Raises:
        FrameNotFound, ChainError: A frame is unknown or not downstream of ``base``.
        ChainsShareJoints: Two chains move the same joint.
    """
    chains = tuple(robot.chain(base, frame) for frame in frames)
    movers: dict[str, list[str]] = {}
    for chain in chains:
        for name in chain.joint_names:
            movers.setdefault(name, []).append(chain.tip_frame)
    shared = {name: tips for name, tips in movers.items() if len(tips) > 1}
    if shared:
        raise ChainsShareJoints(shared, base)
    return chains


def split_configuration(
    chains: Sequence[Chain], q: npt.ArrayLike | Sequence[npt.ArrayLike], what: str = "q0"
) -> list[FloatArray]:
    """One vector per chain from all joints concatenated (goal order) or one per chain.

    Raises:
        InvalidConfiguration: Wrong sizes or non-finite values.
    """
    sizes = [c.n for c in chains]
    parts: list[Any] | None = None
    if isinstance(q, (list, tuple)) and len(q) == len(chains) and len(chains) > 1:
        try:
            arrays = [np.asarray(p, dtype=float).reshape(-1) for p in q]
        except (TypeError, ValueError):
            arrays = []
        if [a.size for a in arrays] == sizes:
            parts = arrays
    if parts is None:
        try:
            flat = np.asarray(q, dtype=float).reshape(-1)
        except (TypeError, ValueError) as exc:
            raise InvalidConfiguration(f"{what} is not numeric: {exc}") from exc
        if flat.size != sum(sizes):
            raise InvalidConfiguration(
                f"{what} must have {sum(sizes)} values (the goals' joints, goal by goal), or "
                f"one vector per goal of sizes {sizes}; got {flat.size} values"
            )
        bounds = np.cumsum([0, *sizes])
        parts = [flat[a:b] for a, b in itertools.pairwise(bounds)]
    return [c.check_configuration(p, what) for c, p in zip(chains, parts, strict=True)]
