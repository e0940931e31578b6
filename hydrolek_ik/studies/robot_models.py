"""The arms of the cross-robot study and the treatment of joints a chain cannot take.

:data:`STUDY_ROBOTS` are the five arms of :data:`~hydrolek_ik.example_robots.EXAMPLE_ROBOTS`
(Panda, UR3, UR5, UR10, Unitree Z1) and the Kinova Jaco 2 (``j2s6s200``), also shipped by
example-robot-data, whose URDF has **continuous** joints (1, 4 and 6).

**Continuous joints.** A :class:`~hydrolek_ik.model.Chain` takes 1-DOF joints with finite
limits (Pinocchio models a continuous joint with two coordinates, ``cos`` and ``sin``).
:func:`limited_urdf` rewrites each continuous joint as a revolute joint with limits
``[-pi, pi]``: one full turn, so every angle, and so every pose the arm can reach, is
still represented exactly once; what is lost is the wrap-around (a solver at ``+pi``
cannot step to ``-pi + epsilon``; it must turn the long way, or a restart must land on
the other side). Fixed joints whose ``<axis>`` is the zero vector (meaningless on a fixed
joint, refused by the project's URDF validator) lose that element. Both changes are
listed in the study's output. The UR entries are already the joint-limited variants
(every joint within ``+-pi``).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from types import MappingProxyType
from typing import NamedTuple

from hydrolek_ik.example_robots import EXAMPLE_ROBOTS, example_robot_urdf
from hydrolek_ik.exceptions import InvalidOption
from hydrolek_ik.model import Chain, RobotModel


class StudyRobot(NamedTuple):
    """An arm of the study: URDF relative to example-robot-data's ``robots/``, base, tip."""

    urdf: str
    base: str
    tip: str


#: Arms in report order.
STUDY_ROBOTS: Mapping[str, StudyRobot] = MappingProxyType(
    {
        **{
            name: StudyRobot(*EXAMPLE_ROBOTS[name])
            for name in ("panda", "ur3", "ur5", "ur10", "z1")
        },
        "kinova": StudyRobot(
            "kinova_description/robots/kinova.urdf", "j2s6s200_link_base", "j2s6s200_end_effector"
        ),
    }
)


def limited_urdf(xml: str, limit: float = math.pi) -> tuple[str, list[str]]:
    """``xml`` with continuous joints made revolute in ``[-limit, limit]``; the changes made.

    Also drops ``<axis xyz="0 0 0">`` from fixed joints. Returns the document unchanged
    (and no changes) when there is nothing to rewrite.
    """
    root = ET.fromstring(xml)
    changes: list[str] = []
    for joint in root.iter("joint"):
        kind = joint.get("type")
        name = joint.get("name", "?")
        if kind == "continuous":
            joint.set("type", "revolute")
            lim = joint.find("limit")
            if lim is None:
                lim = ET.SubElement(joint, "limit", {"effort": "0", "velocity": "0"})
            lim.set("lower", repr(-limit))
            lim.set("upper", repr(limit))
            changes.append(f"{name}: continuous -> revolute, limits +-{limit:.6g} rad")
        elif kind == "fixed":
            axis = joint.find("axis")
            if axis is not None and all(
                float(v) == 0.0 for v in (axis.get("xyz") or "0 0 0").split()
            ):
                joint.remove(axis)
                changes.append(f"{name}: fixed joint's zero <axis> dropped")
    if not changes:
        return xml, []
    return ET.tostring(root, encoding="unicode"), changes


def load_study_chain(name: str) -> tuple[Chain, list[str]]:
    """The chain of study robot ``name`` and the URDF changes :func:`limited_urdf` made.

    Raises:
        InvalidOption: ``name`` is not in :data:`STUDY_ROBOTS`.
        ModelFileNotFound: example-robot-data is not installed.
    """
    robot = STUDY_ROBOTS.get(name)
    if robot is None:
        raise InvalidOption(f"unknown study robot {name!r}; robots: {', '.join(STUDY_ROBOTS)}")
    path = example_robot_urdf(robot.urdf)
    xml, changes = limited_urdf(path.read_text())
    model = RobotModel(xml, str(path) + (" (continuous joints limited)" if changes else ""))
    return model.chain(robot.base, robot.tip), changes
