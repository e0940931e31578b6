"""example_robots: URDF paths inside the example-robot-data wheel and the known arms."""

from __future__ import annotations

import sys

import pytest

from hydrolek_ik.example_robots import EXAMPLE_ROBOTS, example_robot_urdf, example_robots_dir
from hydrolek_ik.exceptions import ModelError, ModelFileNotFound
from hydrolek_ik.model import RobotModel

#: Joint count of each known arm's chain, as documented in the module docstring.
JOINTS = {"panda": 7, "ur3": 6, "ur5": 6, "ur10": 6, "z1": 6}


def test_every_known_arm_has_a_documented_joint_count() -> None:
    assert set(EXAMPLE_ROBOTS) == set(JOINTS)


@pytest.mark.parametrize("name", sorted(JOINTS))
def test_known_arm_loads_as_its_chain(name: str) -> None:
    robot = EXAMPLE_ROBOTS[name]
    path = example_robot_urdf(name)
    assert path.is_file() and path == example_robots_dir() / robot.urdf
    assert example_robot_urdf(robot.urdf) == path  # the relative path gives the same file
    chain = RobotModel.load(path).chain(robot.base, robot.tip)
    assert chain.n == JOINTS[name]
    assert (chain.base_frame, chain.tip_frame) == (robot.base, robot.tip)


def test_entries_unpack_as_path_base_tip() -> None:
    urdf, base, tip = EXAMPLE_ROBOTS["ur5"]
    assert (urdf, base, tip) == (
        "ur_description/urdf/ur5_joint_limited_robot.urdf",
        "base_link",
        "tool0",
    )


def test_unknown_name_lists_the_known_names() -> None:
    with pytest.raises(ModelFileNotFound, match="ur7") as info:
        example_robot_urdf("ur7")
    assert isinstance(info.value, ModelError)
    for name in EXAMPLE_ROBOTS:
        assert name in str(info.value)


def test_missing_file_says_how_to_install() -> None:
    with pytest.raises(ModelFileNotFound, match="pip install example-robot-data") as info:
        example_robot_urdf("panda_description/urdf/absent.urdf")
    assert info.value.path.endswith("panda_description/urdf/absent.urdf")
    assert isinstance(info.value, FileNotFoundError)  # what the tests' old helper raised


def test_missing_wheel_says_how_to_install(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "cmeel", None)  # makes `import cmeel` fail
    with pytest.raises(ModelFileNotFound, match="pip install example-robot-data"):
        example_robot_urdf("panda")
