"""Descriptions without their meshes: kinematics loads, collision checking names the missing ones.

The description is the bundled planar arm with its link shapes replaced by meshes: a
``package://`` name for ``link_1`` and a name relative to the URDF file for ``link_2``
(visual and collision alike).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from hydrolek_ik import RobotModel, load_chain
from hydrolek_ik.cli import main
from hydrolek_ik.cli.common import EXIT_MODEL
from hydrolek_ik.collision import CollisionModel
from hydrolek_ik.description import bundled_urdf, find_mesh, mesh_references
from hydrolek_ik.exceptions import ModelError

PACKAGE_MESH = "package://nowhere_description/meshes/link_1.stl"
RELATIVE_MESH = "meshes/link_2.stl"
CHAIN = ["--base", "base_link", "--tip", "tool0"]

#: A tetrahedron, 0.1 m along each axis, as ASCII STL (what Pinocchio's mesh loader reads).
TETRAHEDRON = """solid t
facet normal 0 0 -1
outer loop
vertex 0 0 0
vertex 0 0.1 0
vertex 0.1 0 0
endloop
endfacet
facet normal 0 -1 0
outer loop
vertex 0 0 0
vertex 0.1 0 0
vertex 0 0 0.1
endloop
endfacet
facet normal -1 0 0
outer loop
vertex 0 0 0
vertex 0 0 0.1
vertex 0 0.1 0
endloop
endfacet
facet normal 1 1 1
outer loop
vertex 0.1 0 0
vertex 0 0.1 0
vertex 0 0 0.1
endloop
endfacet
endsolid t
"""


def meshed_urdf(visual_only: bool = False) -> str:
    """The planar arm with ``link_1`` and ``link_2`` drawn (and, unless ``visual_only``,
    collided) as mesh files."""
    text = bundled_urdf("planar_3dof").read_text()
    head, tail = text.split('<link name="link_2">')
    link_2, rest = tail.split("</link>", 1)
    cylinder = '<cylinder length="2.0" radius="0.05"/>'

    def meshes(block: str, name: str) -> str:
        mesh = f'<mesh filename="{name}" scale="1 1 1"/>'
        if not visual_only:
            return block.replace(cylinder, mesh)
        visual, collision = block.split("</visual>", 1)
        return visual.replace(cylinder, mesh) + "</visual>" + collision

    head_link, head_rest = head.split('<link name="link_1">')
    link_1, after_1 = head_rest.split("</link>", 1)
    return (
        head_link
        + '<link name="link_1">'
        + meshes(link_1, PACKAGE_MESH)
        + "</link>"
        + after_1
        + '<link name="link_2">'
        + meshes(link_2, RELATIVE_MESH)
        + "</link>"
        + rest
    )


@pytest.fixture
def arm(tmp_path: Path) -> Path:
    """The meshed arm in ``tmp_path/nowhere_description/urdf/arm.urdf``, no mesh on disk."""
    path = tmp_path / "nowhere_description" / "urdf" / "arm.urdf"
    path.parent.mkdir(parents=True)
    path.write_text(meshed_urdf())
    return path


def run(*args: str) -> tuple[int, str]:
    res = CliRunner().invoke(main, list(args))
    return res.exit_code, res.output


def assert_names_missing(message: str, *, package: bool = True, relative: bool = True) -> None:
    assert "\n" not in message.strip()
    assert "collision mesh file(s) not found" in message
    assert (PACKAGE_MESH in message and "'link_1'" in message) is package
    assert (RELATIVE_MESH in message and "'link_2'" in message) is relative
    assert "ROS_PACKAGE_PATH" in message and "kinematics does not" in message


# ------------------------------------------------------------------ kinematics
def test_the_description_names_its_meshes(arm: Path) -> None:
    refs = mesh_references(arm.read_text())
    assert [(r.link, r.filename) for r in refs] == [
        ("link_1", PACKAGE_MESH),
        ("link_2", RELATIVE_MESH),
    ]
    assert len(mesh_references(arm.read_text(), "visual")) == 2
    assert find_mesh(PACKAGE_MESH, arm.parent) is None


def test_load_chain_works_without_the_meshes(arm: Path) -> None:
    chain = load_chain(arm, "base_link", "tool0")
    reference = load_chain("planar_3dof", "base_link", "tool0")
    qs = chain.random_configurations(20, np.random.default_rng(0))
    np.testing.assert_allclose(chain.fk_batch(qs), reference.fk_batch(qs), atol=1e-12)
    assert chain.robot.mesh_dir == arm.parent.resolve()
    assert [path for _, path in chain.robot.meshes()] == [None, None]


def test_solve_validate_and_sweep_work_without_the_meshes(arm: Path, tmp_path: Path) -> None:
    target = load_chain(arm, "base_link", "tool0").fk_position([0.2, -0.3, 0.4])
    code, out = run("--urdf", str(arm), *CHAIN, "solve", "--target", *map(str, target))
    assert code == 0, out
    code, out = run("validate", str(arm))
    assert code == 0 and "OK" in out, out
    for element in ("collision", "visual"):  # not defects, but named
        assert f"note: 2 {element} mesh file(s) not found: {PACKAGE_MESH}, {RELATIVE_MESH}" in out
    sweep = ["sweep", "--solver", "lm", "--n", "5", "--no-plots", "--out", str(tmp_path / "s")]
    code, out = run("--urdf", str(arm), *CHAIN, *sweep)
    assert code == 0, out


def test_validate_adds_no_note_when_the_meshes_are_found() -> None:
    code, out = run("validate", str(bundled_urdf()))
    assert code == 0 and "OK" in out and "note:" not in out, out


# ------------------------------------------------------------------ collision geometry
@pytest.mark.parametrize(
    "options",
    [
        ["--collision", "solve", "--target", "3", "1", "0"],
        ["--scene", "SCENE", "solve", "--target", "3", "1", "0"],
        ["--scene", "SCENE", "sweep", "--solver", "lm", "--n", "5", "--no-plots"],
        ["srdf", "-o", "OUT", "-n", "10"],
    ],
    ids=["collision", "scene", "sweep-scene", "srdf"],
)
def test_collision_commands_name_every_missing_mesh(
    arm: Path, tmp_path: Path, options: list[str]
) -> None:
    scene = tmp_path / "scene.yaml"
    scene.write_text("obstacles:\n  - {name: ball, type: sphere, radius: 0.1, xyz: [5, 5, 5]}\n")
    out_file = tmp_path / "arm.srdf"
    words = [{"SCENE": str(scene), "OUT": str(out_file)}.get(w, w) for w in options]
    code, out = run("--urdf", str(arm), *CHAIN, *words)
    assert code == EXIT_MODEL == 3, out
    lines = out.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {arm}: 2 collision mesh"), out
    assert_names_missing(lines[0])
    assert not out_file.exists()


def test_the_collision_model_names_the_missing_meshes(arm: Path) -> None:
    robot = RobotModel.load(arm)
    with pytest.raises(ModelError) as info:
        CollisionModel(robot)
    assert_names_missing(str(info.value))
    assert str(arm.parent.resolve()) in str(info.value)


def test_only_the_missing_ones_are_named(arm: Path) -> None:
    (arm.parent / "meshes").mkdir()
    (arm.parent / RELATIVE_MESH).write_text(TETRAHEDRON)
    with pytest.raises(ModelError) as info:
        CollisionModel(RobotModel.load(arm))
    assert_names_missing(str(info.value), relative=False)
    assert "1 collision mesh" in str(info.value)


def test_text_without_a_file_looks_in_the_working_directory(arm: Path) -> None:
    robot = RobotModel(arm.read_text(), "pasted URDF")
    assert robot.mesh_dir is None
    with pytest.raises(ModelError) as info:
        CollisionModel(robot)
    assert_names_missing(str(info.value))
    assert "working directory" in str(info.value)


def test_missing_visual_meshes_do_not_stop_collision_checking(tmp_path: Path) -> None:
    path = tmp_path / "arm.urdf"
    path.write_text(meshed_urdf(visual_only=True))
    robot = RobotModel.load(path)
    assert robot.meshes() == [] and len(robot.meshes("visual")) == 2
    model = CollisionModel(robot)
    assert set(model.robot_links) == {"base_link", "link_1", "link_2", "link_3"}


# ------------------------------------------------------------------ meshes found
def _mesh_shapes(model: CollisionModel) -> dict[str, str]:
    objects = model.geometry_model.geometryObjects
    return {
        body: type(o.geometry).__name__
        for body, o in zip(model.bodies, objects, strict=True)
        if body in ("link_1", "link_2")
    }


def test_meshes_beside_and_above_the_file_are_read(arm: Path) -> None:
    package_root = arm.parent.parent  # .../nowhere_description
    (package_root / "meshes").mkdir()
    (package_root / "meshes" / "link_1.stl").write_text(TETRAHEDRON)
    (arm.parent / "meshes").mkdir()
    (arm.parent / RELATIVE_MESH).write_text(TETRAHEDRON)
    model = CollisionModel(RobotModel.load(arm))
    shapes = _mesh_shapes(model)
    assert set(shapes) == {"link_1", "link_2"}
    assert all("BVH" in kind for kind in shapes.values()), shapes
    # The robot's own text still names the meshes as written (same model hash).
    assert PACKAGE_MESH in model.robot.urdf_xml


def test_package_meshes_are_found_in_ros_package_path(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    urdf = tmp_path / "elsewhere" / "arm.urdf"
    urdf.parent.mkdir()
    urdf.write_text(meshed_urdf())
    (urdf.parent / "meshes").mkdir()
    (urdf.parent / RELATIVE_MESH).write_text(TETRAHEDRON)
    packages = tmp_path / "ros"
    (packages / "nowhere_description" / "meshes").mkdir(parents=True)
    (packages / "nowhere_description" / "meshes" / "link_1.stl").write_text(TETRAHEDRON)
    with pytest.raises(ModelError):
        CollisionModel(RobotModel.load(urdf))
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(packages))
    assert set(_mesh_shapes(CollisionModel(RobotModel.load(urdf)))) == {"link_1", "link_2"}
