"""A minimal scene-file reader for ``hydrolek-ik view --scene FILE``.

TEMPORARY: to be replaced by ``hydrolek_ik.collision.load_scene`` (being written at the
same time, with full validation). Until then this reads the same format, YAML or JSON::

    frame: base_link            # frame the poses are given in (default: the root link)
    margin: 0.02                # clearance [m]; shown, not used by the viewer
    obstacles:
      - {name: drum, type: box, size: [0.6, 0.6, 0.9], xyz: [1.6, -0.4, -0.3], rpy: [0, 0, 0]}
      - {name: pipe, type: cylinder, radius: 0.08, length: 2.0, xyz: [1.2, 0, 0.5]}
      - {name: ball, type: sphere, radius: 0.15, xyz: [1.0, -0.8, 0.2]}

and returns plain dicts; :func:`hydrolek_ik.viewer.obstacles.primitive` validates each
obstacle (and accepts ``hydrolek_ik.collision``'s obstacle objects just as well).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml  # installed with xacro, a core dependency

from hydrolek_ik.exceptions import UsageError


@dataclass(frozen=True)
class SceneFile:
    """What a scene file holds: obstacle dicts, the frame they are posed in, the margin."""

    obstacles: list[dict[str, Any]] = field(default_factory=list)
    frame: str | None = None
    margin: float = 0.0


def read_scene_file(path: str | Path) -> SceneFile:
    """Read a YAML (``.yaml``/``.yml``) or JSON scene file.

    Raises:
        UsageError: Missing or unreadable file, not a mapping, ``obstacles`` not a list of
            mappings, ``frame`` not a string.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise UsageError(f"cannot read scene file {p}: {exc}") from exc
    data = _parse(text, p)
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise UsageError(f"scene file {p}: a mapping with 'obstacles' expected")
    obstacles = data.get("obstacles") or []
    if not isinstance(obstacles, list) or not all(isinstance(o, dict) for o in obstacles):
        raise UsageError(f"scene file {p}: 'obstacles' must be a list of mappings")
    frame = data.get("frame")
    if frame is not None and not isinstance(frame, str):
        raise UsageError(f"scene file {p}: 'frame' must be a frame name; got {frame!r}")
    margin = data.get("margin", 0.0)
    if isinstance(margin, bool) or not isinstance(margin, (int, float)) or margin < 0:
        raise UsageError(f"scene file {p}: 'margin' must be a number >= 0; got {margin!r}")
    return SceneFile([dict(o) for o in obstacles], frame, float(margin))


def _parse(text: str, path: Path) -> Any:
    if path.suffix.lower() in (".yaml", ".yml"):
        try:
            return yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise UsageError(f"scene file {path}: not YAML: {str(exc).splitlines()[0]}") from exc
    try:
        return json.loads(text)
    except ValueError as exc:
        raise UsageError(f"scene file {path}: not JSON: {exc}") from exc
