"""Locate the robot descriptions shipped inside the ``example-robot-data`` wheel.

That wheel (a cmeel package, installed with the ``test`` extra) puts its URDFs under
``cmeel.prefix/share/example-robot-data/robots/`` next to the ``cmeel`` package in
site-packages. :func:`example_robot_urdf` returns the path of one of them, by a name of
:data:`EXAMPLE_ROBOTS` or by its path relative to that folder, and raises
:class:`~hydrolek_ik.exceptions.ModelFileNotFound` saying how to install the wheel when
the file is absent.

:data:`EXAMPLE_ROBOTS` lists the arms known to load as a hydrolek-ik chain, with their
usual base and tip frames:

=====  =================================================  ===========  ==============  ======
name   URDF (relative to ``robots/``)                     base         tip             joints
=====  =================================================  ===========  ==============  ======
panda  panda_description/urdf/panda.urdf                  panda_link0  panda_hand_tcp  7
ur3    ur_description/urdf/ur3_joint_limited_robot.urdf   base_link    tool0           6
ur5    ur_description/urdf/ur5_joint_limited_robot.urdf   base_link    tool0           6
ur10   ur_description/urdf/ur10_joint_limited_robot.urdf  base_link    tool0           6
z1     z1_description/urdf/z1.urdf                        link00       link06          6
=====  =================================================  ===========  ==============  ======

Every entry is in example-robot-data 4.1 and later (the lower bound in ``pyproject.toml``).
The UR entries are the joint-limited variants (every joint within +-pi).

Example::

    from hydrolek_ik import RobotModel
    from hydrolek_ik.example_robots import EXAMPLE_ROBOTS, example_robot_urdf

    panda = EXAMPLE_ROBOTS["panda"]
    chain = RobotModel.load(example_robot_urdf("panda")).chain(panda.base, panda.tip)
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import NamedTuple

from hydrolek_ik.exceptions import ModelFileNotFound

__all__ = ["EXAMPLE_ROBOTS", "ExampleRobot", "example_robot_urdf", "example_robots_dir"]

INSTALL_HINT = "pip install example-robot-data"


class ExampleRobot(NamedTuple):
    """An arm of example-robot-data with the chain it is usually solved on.

    Attributes:
        urdf: Path of the URDF relative to the wheel's ``robots/`` folder.
        base: Base frame of the chain.
        tip: Tip frame of the chain.
    """

    urdf: str
    base: str
    tip: str


#: Known arms by name: (relative URDF path, base frame, tip frame).
EXAMPLE_ROBOTS: Mapping[str, ExampleRobot] = MappingProxyType(
    {
        "panda": ExampleRobot("panda_description/urdf/panda.urdf", "panda_link0", "panda_hand_tcp"),
        "ur3": ExampleRobot(
            "ur_description/urdf/ur3_joint_limited_robot.urdf", "base_link", "tool0"
        ),
        "ur5": ExampleRobot(
            "ur_description/urdf/ur5_joint_limited_robot.urdf", "base_link", "tool0"
        ),
        "ur10": ExampleRobot(
            "ur_description/urdf/ur10_joint_limited_robot.urdf", "base_link", "tool0"
        ),
        "z1": ExampleRobot("z1_description/urdf/z1.urdf", "link00", "link06"),
    }
)


def example_robots_dir() -> Path:
    """The wheel's ``robots/`` folder (whether or not it exists).

    Raises:
        ModelFileNotFound: The ``cmeel`` package that hosts the wheel's files is not
            installed.
    """
    try:
        import cmeel  # installed with example-robot-data (and pin)
    except ImportError:
        raise ModelFileNotFound(
            "example-robot-data robots/ folder (the cmeel package is not installed)",
            INSTALL_HINT,
        ) from None
    root = Path(cmeel.__file__).resolve().parents[1] / "cmeel.prefix"
    return root / "share" / "example-robot-data" / "robots"


def example_robot_urdf(name_or_relative_path: str) -> Path:
    """Path of a URDF shipped inside the example-robot-data wheel.

    Args:
        name_or_relative_path: A name of :data:`EXAMPLE_ROBOTS` (``"panda"``), or a path
            relative to the wheel's ``robots/`` folder
            (``"panda_description/urdf/panda.urdf"``): anything containing ``/`` or
            ending in ``.urdf``.

    Raises:
        ModelFileNotFound: The name is not in :data:`EXAMPLE_ROBOTS` (the message lists
            the known names), or the file is not there (the message says
            ``pip install example-robot-data``).
    """
    robot = EXAMPLE_ROBOTS.get(name_or_relative_path)
    if robot is not None:
        relative = robot.urdf
    elif "/" in name_or_relative_path or name_or_relative_path.endswith(".urdf"):
        relative = name_or_relative_path
    else:
        raise ModelFileNotFound(
            name_or_relative_path,
            f"not an example robot: known names are {', '.join(sorted(EXAMPLE_ROBOTS))} "
            "(or give a URDF path relative to example-robot-data's robots/ folder)",
        )
    path = example_robots_dir() / relative
    if not path.is_file():
        raise ModelFileNotFound(str(path), INSTALL_HINT)
    return path
