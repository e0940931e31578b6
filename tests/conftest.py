"""Shared fixtures: the bundled chains and the Panda/UR5 from example-robot-data."""

from __future__ import annotations

import os

import pytest

from hydrolek_ik.example_robots import EXAMPLE_ROBOTS, example_robot_urdf
from hydrolek_ik.model import Chain, RobotModel

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


# tests/test_tuning.py imports these two names from here.
PANDA_URDF = EXAMPLE_ROBOTS["panda"].urdf
example_robot_data_urdf = example_robot_urdf


@pytest.fixture(scope="session")
def hydrolek() -> RobotModel:
    """The bundled Brokk-HydroLek robot."""
    return RobotModel.load()


@pytest.fixture(scope="session")
def right_arm(hydrolek: RobotModel) -> Chain:
    """Right HydroLek arm, right_base -> right_tool0 (the default chain)."""
    return hydrolek.chain("right_base", "right_tool0")


@pytest.fixture(scope="session")
def left_arm(hydrolek: RobotModel) -> Chain:
    """Left HydroLek arm, left_base -> left_tool0."""
    return hydrolek.chain("left_base", "left_tool0")


@pytest.fixture(scope="session")
def planar() -> Chain:
    """The 3-DOF planar arm of Table III, base_link -> tool0."""
    from hydrolek_ik.description import bundled_urdf

    return RobotModel.load(bundled_urdf("planar_3dof")).chain("base_link", "tool0")


@pytest.fixture(scope="session")
def panda() -> Chain:
    """Franka Panda from example-robot-data, panda_link0 -> panda_hand_tcp."""
    return _example_chain("panda")


@pytest.fixture(scope="session")
def ur5() -> Chain:
    """UR5 (joint-limited) from example-robot-data, base_link -> tool0."""
    return _example_chain("ur5")


def _example_chain(name: str) -> Chain:
    robot = EXAMPLE_ROBOTS[name]
    return RobotModel.load(example_robot_urdf(name)).chain(robot.base, robot.tip)
