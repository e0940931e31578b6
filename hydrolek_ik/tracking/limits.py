"""Joint speed limits for tracking: velocities and (optional) accelerations per chain joint.

Velocities come from the URDF's ``<limit velocity>`` (Pinocchio's ``velocityLimit``).
Accelerations, which URDF cannot express, come from a MoveIt ``joint_limits.yaml``::

    joint_limits:
      right_joint_1: {has_velocity_limits: true, max_velocity: 0.8,
                      has_acceleration_limits: true, max_acceleration: 2.0}

A file's velocity overrides the URDF's for its joint (as in MoveIt); joints of the file
that are not in the chain are ignored (one file serves both arms); a chain joint the file
does not name keeps its URDF velocity and has no acceleration limit. The bundled robot's
file is ``urdf/joint_limits.yaml`` (:func:`bundled_joint_limits_file`), used by
:func:`default_limits` for chains of the bundled robot. Units: rad/s and rad/s^2 (m/s and
m/s^2 for prismatic joints).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hydrolek_ik.description import urdf_dir
from hydrolek_ik.exceptions import JointLimitsError
from hydrolek_ik.model import Chain, FloatArray

#: The bundled robot's limits file name (in the URDF folder).
BUNDLED_LIMITS_FILE = "joint_limits.yaml"
#: Name of the bundled robot whose chains use that file by default.
BUNDLED_ROBOT = "brokk_hydrolek"
#: Keys MoveIt allows per joint; position, jerk and effort entries are refused or unused.
_JOINT_KEYS = {
    "has_velocity_limits", "max_velocity", "has_acceleration_limits", "max_acceleration",
    "has_jerk_limits", "max_jerk", "has_effort_limits", "max_effort",
    "has_position_limits", "min_position", "max_position",
}  # fmt: skip
#: Top-level keys of MoveIt's file besides ``joint_limits`` (scaling factors, not used).
_TOP_KEYS = {
    "joint_limits",
    "default_velocity_scaling_factor",
    "default_acceleration_scaling_factor",
}


@dataclass(frozen=True)
class JointSpeedLimits:
    """Speed limits of a chain's joints.

    Attributes:
        joint_names: The chain's joints, in order.
        velocity: Largest joint speed ``(n,)`` [rad/s or m/s], finite and > 0.
        acceleration: Largest joint acceleration ``(n,)`` [rad/s^2 or m/s^2], ``inf`` for
            a joint without one; None when no joint has one.
        source: Where the values came from (for reports).
    """

    joint_names: tuple[str, ...]
    velocity: FloatArray
    acceleration: FloatArray | None
    source: str

    def __post_init__(self) -> None:
        n = len(self.joint_names)
        v = np.asarray(self.velocity, dtype=float)
        if v.shape != (n,) or not np.all(np.isfinite(v)) or np.any(v <= 0):
            raise JointLimitsError(
                f"velocity limits must be {n} finite numbers > 0; got {v.tolist()}"
            )
        object.__setattr__(self, "velocity", v)
        a = self.acceleration
        if a is not None:
            a = np.asarray(a, dtype=float)
            if a.shape != (n,) or np.any(np.isnan(a)) or np.any(a <= 0):
                raise JointLimitsError(
                    f"acceleration limits must be {n} numbers > 0 (inf: none); got {a.tolist()}"
                )
            object.__setattr__(self, "acceleration", None if np.all(np.isinf(a)) else a)

    def step_bound(self, dt: float) -> FloatArray:
        """Largest joint change over a time step ``dt`` [s]: ``velocity * dt``."""
        return self.velocity * float(dt)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (per joint; a missing acceleration limit is None)."""
        acc = self.acceleration
        return {
            "source": self.source,
            "joints": {
                name: {
                    "max_velocity": float(self.velocity[i]),
                    "max_acceleration": (
                        None if acc is None or not math.isfinite(acc[i]) else float(acc[i])
                    ),
                }
                for i, name in enumerate(self.joint_names)
            },
        }


def bundled_joint_limits_file() -> Path:
    """Path of the bundled robot's ``joint_limits.yaml`` (not checked for existence)."""
    return urdf_dir() / BUNDLED_LIMITS_FILE


def urdf_limits(chain: Chain) -> JointSpeedLimits:
    """The URDF's velocity limits of the chain's joints (no accelerations).

    Raises:
        JointLimitsError: A joint without a velocity limit (0 or missing in the URDF).
    """
    velocity = np.array(chain.model.velocityLimit, dtype=float)
    _require_velocities(chain, velocity, "the URDF")
    return JointSpeedLimits(tuple(chain.joint_names), velocity, None, "URDF <limit velocity>")


def default_limits(chain: Chain) -> JointSpeedLimits:
    """The bundled robot's ``joint_limits.yaml`` for its chains, else :func:`urdf_limits`."""
    path = bundled_joint_limits_file()
    if chain.robot.name == BUNDLED_ROBOT and path.is_file():
        return read_joint_limits(path, chain)
    return urdf_limits(chain)


def read_joint_limits(path: str | os.PathLike[str], chain: Chain) -> JointSpeedLimits:
    """Limits of ``chain`` from a MoveIt ``joint_limits.yaml`` over its URDF velocities.

    Raises:
        JointLimitsError: Unreadable file, unknown keys, values that are not finite
            numbers > 0, position-limit overrides, or a chain joint left without a
            velocity limit.
    """
    p = Path(path)
    entries = _read_entries(p)
    velocity = np.array(chain.model.velocityLimit, dtype=float)
    acceleration = np.full(chain.n, math.inf)
    for i, name in enumerate(chain.joint_names):
        entry = entries.get(name)
        if entry is None:
            continue
        where = f"{p}: joint {name}"
        if entry.get("has_position_limits"):
            raise JointLimitsError(
                f"{where}: position limits come from the URDF; has_position_limits must be false"
            )
        if entry.get("has_velocity_limits"):
            velocity[i] = _positive(entry, "max_velocity", where)
        if entry.get("has_acceleration_limits"):
            acceleration[i] = _positive(entry, "max_acceleration", where)
    _require_velocities(chain, velocity, f"the URDF or {p}")
    return JointSpeedLimits(
        tuple(chain.joint_names), velocity, acceleration, f"{p} over the URDF's velocities"
    )


def _read_entries(p: Path) -> dict[str, Mapping[str, Any]]:
    """The ``joint_limits`` mapping of a file, each entry's keys checked."""
    import yaml

    try:
        document = yaml.safe_load(p.read_bytes().decode("utf-8"))
    except FileNotFoundError:
        raise JointLimitsError(f"joint limits file not found: {p}") from None
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise JointLimitsError(f"{p}: cannot read joint limits: {exc}".replace("\n", " ")) from exc
    if not isinstance(document, dict) or not isinstance(document.get("joint_limits"), dict):
        raise JointLimitsError(f"{p}: expected a mapping 'joint_limits: {{<joint>: {{...}}}}'")
    unknown = sorted(set(map(str, document)) - _TOP_KEYS)
    if unknown:
        raise JointLimitsError(f"{p}: unknown top-level key(s) {', '.join(unknown)}")
    out: dict[str, Mapping[str, Any]] = {}
    for name, entry in document["joint_limits"].items():
        if not isinstance(entry, dict):
            raise JointLimitsError(f"{p}: joint {name}: expected a mapping of limits")
        bad = sorted(set(map(str, entry)) - _JOINT_KEYS)
        if bad:
            raise JointLimitsError(
                f"{p}: joint {name}: unknown key(s) {', '.join(bad)}; valid: "
                f"{', '.join(sorted(_JOINT_KEYS))}"
            )
        for flag in ("has_velocity_limits", "has_acceleration_limits", "has_position_limits"):
            if flag in entry and not isinstance(entry[flag], bool):
                raise JointLimitsError(f"{p}: joint {name}: {flag} must be true or false")
        out[str(name)] = entry
    return out


def _positive(entry: Mapping[str, Any], key: str, where: str) -> float:
    value = entry.get(key)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise JointLimitsError(f"{where}: {key} must be a number > 0; got {value!r}")
    if not math.isfinite(value) or value <= 0:
        raise JointLimitsError(f"{where}: {key} must be finite and > 0; got {value!r}")
    return float(value)


def _require_velocities(chain: Chain, velocity: FloatArray, where: str) -> None:
    missing = [
        name
        for name, v in zip(chain.joint_names, velocity, strict=True)
        if not (math.isfinite(v) and v > 0)
    ]
    if missing:
        raise JointLimitsError(
            f"no velocity limit for joint(s) {', '.join(missing)} in {where}: give them "
            f"<limit velocity> or a MoveIt joint_limits.yaml (--joint-limits FILE)"
        )


__all__ = [
    "BUNDLED_LIMITS_FILE",
    "JointSpeedLimits",
    "bundled_joint_limits_file",
    "default_limits",
    "read_joint_limits",
    "urdf_limits",
]
