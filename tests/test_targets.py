"""Target constructors and target sets."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from hydrolek_ik.exceptions import InvalidTarget
from hydrolek_ik.targets import Target, TargetSet, matrix_to_quaternion


def test_quaternion_rpy_and_matrix_constructors_agree() -> None:
    rot = pin.rpy.rpyToMatrix(0.3, -0.2, 1.1)
    quat = matrix_to_quaternion(rot)
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = rot, [0.9, 0.1, -0.3]
    for target in (
        Target.from_quaternion([0.9, 0.1, -0.3], quat),
        Target.from_rpy([0.9, 0.1, -0.3], [0.3, -0.2, 1.1]),
        Target.from_matrix(pose),
    ):
        np.testing.assert_allclose(target.rotation, rot, atol=1e-12)
        np.testing.assert_allclose(target.position, [0.9, 0.1, -0.3])
    np.testing.assert_allclose(
        Target.from_xyz(900, 100, -300, units="mm").position, [0.9, 0.1, -0.3]
    )


def test_target_set_from_targets() -> None:
    a, b = Target(np.zeros(3)), Target(np.ones(3))
    tset = TargetSet.from_targets([a, b])
    assert len(tset) == 2 and not tset.has_orientation
    np.testing.assert_array_equal(tset[1].position, np.ones(3))
    with pytest.raises(InvalidTarget, match="mix"):
        TargetSet.from_targets([a, Target(np.ones(3), np.eye(3))])
    with pytest.raises(InvalidTarget, match="at least one"):
        TargetSet.from_targets([])


@pytest.mark.parametrize(
    "bad",
    [lambda: Target.from_quaternion([0, 0, 0], [0, 0, 0, 2]), lambda: Target(np.zeros(3), np.ones((3, 3))),
     lambda: Target.from_xyz(1, 2, 3, units="inch"), lambda: Target([np.nan, 0, 0])],
)  # fmt: skip
def test_bad_targets_raise(bad) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(InvalidTarget):
        bad()
