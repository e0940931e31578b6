"""IK targets: a tip position, full pose, tool axis or bounded pose, single or in sets.

Targets are expressed in the chain's base frame, in metres; orientations are rotation
matrices (constructors accept quaternions ``(qx, qy, qz, qw)`` and roll-pitch-yaw angles
in radians). :class:`Target` is one goal (:mod:`~hydrolek_ik.targets.target`),
:class:`TargetSet` many of one kind (:mod:`~hydrolek_ik.targets.target_set`), their files
are read and written by :mod:`~hydrolek_ik.targets.target_files`, and each kind's success
rule is :mod:`~hydrolek_ik.targets.rules`.
"""

from hydrolek_ik.targets.rules import (
    axis_angle,
    axis_errors,
    goal_errors,
    target_twist,
    within,
)
from hydrolek_ik.targets.target import (
    BOUND_NAMES,
    GOAL_KINDS,
    LENGTH_UNITS,
    Target,
    check_bounds,
    length_scale,
    matrix_to_quaternion,
    quaternion_to_matrix,
    unit_direction,
)
from hydrolek_ik.targets.target_files import (
    AXIS_HEADER,
    BOUNDED_HEADER,
    HEADERS,
    POSE_HEADER,
    POSITION_HEADER,
    QUATERNIONS_KEY,
    parse_targets_csv,
    read_targets,
    targets_csv_text,
    write_targets,
)
from hydrolek_ik.targets.target_set import TargetSet, sample_targets

__all__ = [
    "AXIS_HEADER",
    "BOUNDED_HEADER",
    "BOUND_NAMES",
    "GOAL_KINDS",
    "HEADERS",
    "LENGTH_UNITS",
    "POSE_HEADER",
    "POSITION_HEADER",
    "QUATERNIONS_KEY",
    "Target",
    "TargetSet",
    "axis_angle",
    "axis_errors",
    "check_bounds",
    "goal_errors",
    "length_scale",
    "matrix_to_quaternion",
    "parse_targets_csv",
    "quaternion_to_matrix",
    "read_targets",
    "sample_targets",
    "target_twist",
    "targets_csv_text",
    "unit_direction",
    "within",
    "write_targets",
]
