"""Obstacles in the viewer: primitive shapes (box, cylinder, sphere) placed and drawn.

A :class:`Primitive` is one shape with a name and a 4x4 pose in the scene (root) frame:
a box by its full extents, a cylinder by radius and length along its local z, a sphere by
its radius. :func:`primitive` accepts what a scene file describes, duck-typed: objects
(such as ``hydrolek_ik.collision``'s obstacles) or plain dicts with the fields ``name``,
``type`` (``box | cylinder | sphere``), ``size`` or ``radius``/``length``, and either
``xyz``/``rpy`` (URDF convention) or a ``pose`` matrix. :func:`draw_obstacles` adds them
to a viser scene (anything with ``add_box``, ``add_cylinder`` and ``add_icosphere``).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from hydrolek_ik.exceptions import UsageError
from hydrolek_ik.model import FloatArray, RobotModel
from hydrolek_ik.viewer.poses import to_wxyz_position

KINDS = ("box", "cylinder", "sphere")

#: Default obstacle colour (RGB 0-255) and the colour of one in collision.
OBSTACLE_COLOR = (90, 140, 210)
COLLISION_COLOR = (230, 30, 30)


@dataclass(frozen=True)
class Primitive:
    """One obstacle shape posed in the scene frame.

    Attributes:
        name: Unique name (also the scene node's last path element).
        kind: ``"box"``, ``"cylinder"`` or ``"sphere"``.
        size: Box full extents ``(x, y, z)`` [m], else None.
        radius: Cylinder or sphere radius [m], else None.
        length: Cylinder length along its local z [m], else None.
        pose: Pose of the shape's centre ``(4, 4)`` in the scene frame.
    """

    name: str
    kind: str
    size: tuple[float, float, float] | None
    radius: float | None
    length: float | None
    pose: FloatArray


def _get(obstacle: Any, key: str) -> Any:
    if isinstance(obstacle, Mapping):
        return obstacle.get(key)
    return getattr(obstacle, key, None)


def _positive(value: Any, what: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = math.nan
    if isinstance(value, bool) or not math.isfinite(number) or number <= 0:
        raise UsageError(f"{what} must be a finite number > 0; got {value!r}")
    return number


def _vector(value: Any, what: str, default: float = 0.0) -> FloatArray:
    if value is None:
        return np.full(3, default)
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        arr = np.full(1, math.nan)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise UsageError(f"{what} must be 3 finite numbers; got {value!r}")
    return arr


def _pose(obstacle: Any, label: str) -> FloatArray:
    given = _get(obstacle, "pose")
    if given is not None:
        m = np.asarray(given, dtype=float)
        if m.shape != (4, 4) or not np.all(np.isfinite(m)):
            raise UsageError(f"{label}: pose must be a finite (4, 4) matrix")
        return m.copy()
    out = np.eye(4)
    out[:3, :3] = pin.rpy.rpyToMatrix(_vector(_get(obstacle, "rpy"), f"{label}: rpy"))
    out[:3, 3] = _vector(_get(obstacle, "xyz"), f"{label}: xyz")
    return out


def primitive(obstacle: Any, frame_pose: npt.ArrayLike | None = None) -> Primitive:
    """The :class:`Primitive` of one obstacle (object, dict or Primitive).

    Args:
        obstacle: Its fields as described in the module docstring.
        frame_pose: Pose ``(4, 4)`` in the scene frame of the frame the obstacle is given
            in (see :func:`frame_pose`); None = the scene frame itself.

    Raises:
        UsageError: No name, an unknown type, or a missing or non-positive dimension.
    """
    name = _get(obstacle, "name")
    if not isinstance(name, str) or not name or "/" in name:
        raise UsageError(f"an obstacle needs a non-empty name without '/'; got {name!r}")
    kind = _get(obstacle, "type") or _get(obstacle, "kind")
    if kind not in KINDS:
        raise UsageError(f"obstacle {name!r}: unknown type {kind!r}; types: {', '.join(KINDS)}")
    size = radius = length = None
    if kind == "box":
        raw = _get(obstacle, "size")
        vec = _vector(raw, f"obstacle {name!r}: size", default=math.nan)
        size = tuple(_positive(v, f"obstacle {name!r}: size") for v in vec)
    else:
        radius = _positive(_get(obstacle, "radius"), f"obstacle {name!r}: radius")
    if kind == "cylinder":
        length = _positive(_get(obstacle, "length"), f"obstacle {name!r}: length")
    pose = _pose(obstacle, f"obstacle {name!r}")
    if frame_pose is not None:
        pose = np.asarray(frame_pose, dtype=float) @ pose
    return Primitive(name, str(kind), size, radius, length, pose)  # type: ignore[arg-type]


def primitives(
    obstacles: Iterable[Any], frame_pose: npt.ArrayLike | None = None
) -> list[Primitive]:
    """:func:`primitive` of each obstacle; raises :class:`UsageError` on a repeated name."""
    out = [primitive(o, frame_pose) for o in obstacles]
    names = [p.name for p in out]
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise UsageError(f"obstacle names must be unique; repeated: {', '.join(dupes)}")
    return out


def frame_pose(robot: RobotModel, frame: str | None) -> FloatArray:
    """Pose in the root frame of the frame a scene is given in (None = the root itself).

    Raises:
        FrameNotFound: No such frame.
        UsageError: The frame moves with a joint (a scene frame is fixed to the root).
    """
    if frame is None:
        return np.eye(4)
    f = robot.pin_model.frames[robot.frame_id(frame)]
    if f.parentJoint != 0:
        joint = robot.pin_model.names[f.parentJoint]
        raise UsageError(
            f"scene frame {frame!r} moves with joint {joint!r}; pose obstacles in a frame "
            "fixed to the robot's root (e.g. the root link)"
        )
    return np.array(f.placement.homogeneous)


def draw_obstacles(
    scene: Any,
    shapes: Iterable[Primitive],
    prefix: str = "/obstacles",
    color: tuple[int, int, int] = OBSTACLE_COLOR,
    opacity: float = 0.75,
) -> dict[str, Any]:
    """Add each primitive to a viser scene under ``prefix``; returns the handles by name."""
    handles: dict[str, Any] = {}
    for p in shapes:
        wxyz, position = to_wxyz_position(p.pose)
        common = {"color": color, "opacity": opacity, "wxyz": wxyz, "position": position}
        node = f"{prefix}/{p.name}"
        if p.kind == "box":
            handles[p.name] = scene.add_box(node, dimensions=p.size, **common)
        elif p.kind == "cylinder":
            handles[p.name] = scene.add_cylinder(node, radius=p.radius, height=p.length, **common)
        else:
            handles[p.name] = scene.add_icosphere(node, radius=p.radius, **common)
    return handles
