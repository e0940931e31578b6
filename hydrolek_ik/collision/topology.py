"""Kinematic topology for collision checking: adjacent links, and which joints move what.

**Adjacent links** (the SRDF ``reason="Adjacent"`` rule, as MoveIt's Setup Assistant):
take the URDF's link tree as an undirected graph with one edge per ``<joint>`` (of any
type, fixed joints included). Links without collision geometry (``tool0``, ``flange``,
``tcp``...) are transparent: two links *with* geometry are adjacent when a path joins
them whose inner links all lack geometry. So ``{side}_link_6`` and
``{side}_gripper_body`` are adjacent through the geometry-less ``{side}_flange``, while
the two fingers (siblings under the gripper body) are not.

**Driving joints**: a body moves when a configuration coordinate moves one of the joints
between it and the root. Two bodies whose sets of driving coordinates (restricted to the
coordinates that vary) are equal keep their relative placement, so their distance needs
computing only once. Mimic joints count as driven by the coordinate they copy (in
Pinocchio they share its ``idx_q``).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Collection, Iterable

import pinocchio as pin

from hydrolek_ik.exceptions import ModelError

__all__ = ["adjacent_links", "driving_coordinates", "link_edges"]


def link_edges(urdf_xml: str) -> list[tuple[str, str]]:
    """``(parent, child)`` link names of every URDF joint, in file order."""
    try:
        root = ET.fromstring(urdf_xml)
    except ET.ParseError as exc:  # RobotModel validated it already; kept for direct callers
        raise ModelError(f"URDF is not well-formed XML: {exc}") from exc
    edges = []
    for joint in root.iter("joint"):
        parent, child = joint.find("parent"), joint.find("child")
        if parent is not None and child is not None:
            edges.append((str(parent.get("link")), str(child.get("link"))))
    return edges


def adjacent_links(
    edges: Iterable[tuple[str, str]], with_geometry: Collection[str]
) -> set[frozenset[str]]:
    """Adjacent pairs among ``with_geometry`` links, geometry-less links being transparent."""
    neighbours: dict[str, set[str]] = {}
    for parent, child in edges:
        neighbours.setdefault(parent, set()).add(child)
        neighbours.setdefault(child, set()).add(parent)
    pairs: set[frozenset[str]] = set()
    for start in with_geometry:
        # Walk through geometry-less links only; stop at (and record) links with geometry.
        seen, stack = {start}, list(neighbours.get(start, ()))
        while stack:
            link = stack.pop()
            if link in seen:
                continue
            seen.add(link)
            if link in with_geometry:
                pairs.add(frozenset((start, link)))
            else:
                stack.extend(neighbours.get(link, ()))
    return pairs


def driving_coordinates(
    model: pin.Model, joint_id: int, varying: Collection[int]
) -> frozenset[int]:
    """Indices in ``q`` among ``varying`` that move joint ``joint_id`` (0 = the root)."""
    out = set()
    for j in model.supports[joint_id]:
        j = int(j)
        if j == 0:
            continue
        idx = int(model.joints[j].idx_q)
        if idx in varying:
            out.add(idx)
    return frozenset(out)
