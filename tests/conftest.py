"""Shared fixtures: the bundled chains and the Panda/UR5 from example-robot-data."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from hydrolek_ik.model import Chain, RobotModel

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


def example_robot_data_urdf(relative: str) -> Path:
    """Path of a URDF shipped inside the example-robot-data wheel."""
    import cmeel  # installed with example-robot-data

    root = Path(cmeel.__file__).resolve().parents[1] / "cmeel.prefix"
    path = root / "share" / "example-robot-data" / "robots" / relative
    if not path.is_file():
        raise FileNotFoundError(f"{path} not found: pip install example-robot-data")
    return path


PANDA_URDF = "panda_description/urdf/panda.urdf"
UR5_URDF = "ur_description/urdf/ur5_joint_limited_robot.urdf"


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
    return RobotModel.load(example_robot_data_urdf(PANDA_URDF)).chain(
        "panda_link0", "panda_hand_tcp"
    )


@pytest.fixture(scope="session")
def ur5() -> Chain:
    """UR5 (joint-limited) from example-robot-data, base_link -> tool0."""
    return RobotModel.load(example_robot_data_urdf(UR5_URDF)).chain("base_link", "tool0")
