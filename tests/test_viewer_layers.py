"""The viewer's layers beyond the live IK: a reachability map's voxels, the machine parked at
a placement with each goal's configuration, and the axis goal whose spin is free.

The map is a tiny one made here with the library's own writer; its voxels are checked
against the file read again with h5py. The placement folder is written here as `place`
writes one (placement.json, solutions.csv, a task in the world frame); the parked robot is
checked against Pinocchio's forward kinematics of a URDF given a ``world`` link with the
placement as a fixed joint (no code of the viewer's in between).
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
from click.testing import CliRunner

from hydrolek_ik.cli import main
from hydrolek_ik.model import RobotModel
from tests.test_reach_place import world_robot

#: A box in front of the right arm where some poses are reachable [m, right_base frame].
EXTENT = (0.6, 1.1, -0.5, 0.1, 0.0, 0.6)
#: The placement written below: the root link at (x, y, 0), turned by yaw [m, rad].
PARKED = (1.25, -0.4, 0.5236)
TIPS = ["right_tool0", "left_tool0", "right_tool0"]


def write_tiny_map(folder: Path) -> Path:
    """A 27-voxel, 4-orientation map of the right arm, written by the library's writer."""
    from hydrolek_ik.reach import MapSettings, plan_map
    from hydrolek_ik.reach.mapfile import write_map
    from hydrolek_ik.reach.store import MapFolder
    from hydrolek_ik.reach.worker import solve_chunk

    plan, _, _ = plan_map(MapSettings(resolution=0.2, count=4, extent=EXTENT))
    store = MapFolder(folder)
    layout = store.open(plan, False, "test")
    for i in range(layout.count):
        store.write_chunk(plan, layout, i, solve_chunk(plan, layout.poses(i)))
    return write_map(store.map_path, plan, layout, lambda i: store.read_chunk(plan, layout, i))


def _configurations(model: Any) -> list[np.ndarray]:
    """Three whole configurations (Pinocchio q of ``model``), within the limits."""
    rng = np.random.default_rng(7)
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    mid = 0.5 * (lo + hi)
    return [mid + rng.uniform(-0.25, 0.25, model.nq) * (hi - lo) for _ in TIPS]


def write_placement(folder: Path) -> tuple[Path, Path]:
    """A `place` folder (placement.json, solutions.csv) and its axis task (task.csv), the
    goals the world-frame tips of its configurations; goal 2 is a miss (0.3 m off).
    Returns ``(folder, task file)``."""
    folder.mkdir(parents=True, exist_ok=True)
    x, y, yaw = PARKED
    robot = world_robot(x, y, yaw)
    model, data = robot.pin_model, robot.pin_model.createData()
    movable = [j for j in range(1, model.njoints) if model.nqs[j] == 1]
    mimic = [j for j in range(1, model.njoints) if model.joints[j].shortname() == "JointModelMimic"]
    header = ["index", "frame", "success", "position_error_m", "orientation_error_rad"]
    header += ["clearance_m", *(f"q_{model.names[j]}" for j in sorted(movable + mimic))]
    rows, task = [header], [["frame", "x", "y", "z", "ax", "ay", "az"]]
    for k, (tip, q) in enumerate(zip(TIPS, _configurations(model), strict=True)):
        pin.framesForwardKinematics(model, data, q)
        pose = data.oMf[model.getFrameId(tip)]
        goal = pose.translation + (np.array([0.0, 0.0, 0.3]) if k == 2 else 0.0)
        task.append([tip, *map(repr, goal.tolist()), *map(repr, pose.rotation[:, 2].tolist())])
        values = {}
        for j in movable:
            values[j] = float(q[model.idx_qs[j]])
        for j in mimic:
            m = model.joints[j].extract()
            values[j] = float(m.scaling * q[model.joints[j].idx_q] + m.offset)
        ok = k != 2
        rows.append([str(k), tip, "true" if ok else "false", "0.0" if ok else "0.3", "0.0",
                     "0.05", *(repr(values[j]) for j in sorted(values))])  # fmt: skip
    with open(folder / "solutions.csv", "w", newline="") as f:
        csv.writer(f).writerows(rows)
    (folder / "placement.json").write_text(json.dumps({
        "best": {"x": x, "y": y, "yaw_rad": yaw, "score": 2.05, "goals_reached": 2,
                 "min_clearance_m": 0.05},
        "goals": 3, "failed_rows": [2], "all_reached": False,
    }))  # fmt: skip
    task_file = folder.parent / "task.csv"
    with open(task_file, "w", newline="") as f:
        csv.writer(f).writerows(task)
    return folder, task_file


@pytest.fixture(scope="module")
def tiny_map(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_tiny_map(tmp_path_factory.mktemp("map"))


@pytest.fixture(scope="module")
def parked(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    return write_placement(tmp_path_factory.mktemp("park") / "out")


# ---------------------------------------------------------------------------- reach map
def test_voxels_are_the_files_reachable_voxels_in_the_base_frame(
    tiny_map: Path, hydrolek: RobotModel
) -> None:
    import h5py
    from matplotlib import colormaps

    from hydrolek_ik.viewer.reach_view import load_map, map_line, voxels_in_scene

    with h5py.File(tiny_map) as f:
        centres = f["/voxels/centres"][()]
        reach = f["/voxels/reachability"][()]
        reached = f["/poses/reached"][()]
        resolution = float(f.attrs["resolution"])
    keep = reach > 0
    assert 0 < keep.sum() < len(reach)  # some voxels drawn, some not
    data = hydrolek.pin_model.createData()
    pin.framesForwardKinematics(hydrolek.pin_model, data, pin.neutral(hydrolek.pin_model))
    world_t_base = data.oMf[hydrolek.pin_model.getFrameId("right_base")].homogeneous
    loaded = load_map(tiny_map.parent)  # the folder works as well as the file
    points, colours = voxels_in_scene(loaded.reach_map, world_t_base)
    expected = (world_t_base[:3, :3] @ centres[keep].T).T + world_t_base[:3, 3]
    np.testing.assert_allclose(points, expected, atol=1e-12)
    viridis = np.round(colormaps["viridis"](reach[keep])[:, :3] * 255)
    np.testing.assert_array_equal(colours, viridis.astype(np.uint8))
    above = voxels_in_scene(loaded.reach_map, world_t_base, threshold=0.5)[0]
    assert len(above) == int((reach > 0.5).sum())
    line = map_line(loaded)
    assert line == (
        f"reach map right_base -> right_tool0: resolution {1e3 * resolution:g} mm, "
        f"{len(reach)} voxels ({int(keep.sum())} reachable), {100 * reached.mean():.1f} % of "
        f"{len(reached)} pose goals reached"
    )


def test_viewer_draws_the_map_in_the_chains_base_frame(
    tiny_map: Path, hydrolek: RobotModel
) -> None:
    from hydrolek_ik.viewer import Viewer
    from hydrolek_ik.viewer.reach_view import map_line

    with Viewer(hydrolek, port=0, reach=tiny_map, environment_map=False) as viewer:
        layer = viewer.reach_layer
        assert layer is not None and map_line(layer.loaded) in layer.info.content
        base = viewer.live.state.frame_pose("right_base")
        back = (layer.points - base[:3, 3]) @ base[:3, :3]  # into right_base again
        lower = np.array(EXTENT[0::2])
        assert np.all(back >= lower) and np.all(back <= lower + 0.6 + 1e-9)
        drawn = len(layer.points)
        layer.threshold.value = 0.7  # a programmatic change acts like a user's
        assert len(layer.points) < drawn


def test_reach_of_a_file_that_is_not_a_map_is_one_line_exit_2(tmp_path: Path) -> None:
    import h5py

    text = tmp_path / "notes.h5"
    text.write_text("not a map\n")
    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as f:
        f["x"] = [1.0]
    for path, words in ((text, "cannot read the map"), (other, "not a reach map")):
        result = CliRunner().invoke(main, ["view", "--port", "0", "--reach", str(path)])
        assert result.exit_code == 2, result.output
        assert words in result.stderr and len(result.stderr.strip().splitlines()) == 1


# ---------------------------------------------------------------------------- placement
def test_parked_robot_is_where_the_placement_says(
    parked: tuple[Path, Path], hydrolek: RobotModel
) -> None:
    from hydrolek_ik.viewer import Viewer

    folder, task = parked
    record = json.loads((folder / "placement.json").read_text())["best"]
    x, y, yaw = record["x"], record["y"], record["yaw_rad"]
    reference = world_robot(x, y, yaw)
    model, data = reference.pin_model, reference.pin_model.createData()
    with open(folder / "solutions.csv") as f:
        rows = list(csv.DictReader(f))
    with open(task) as f:
        goals = list(csv.DictReader(f))
    with Viewer(hydrolek, port=0, placement=folder, task=task, environment_map=False) as viewer:
        root = viewer.live.state.frame_pose("base_link")
        c, s = math.cos(yaw), math.sin(yaw)
        np.testing.assert_allclose(
            root, [[c, -s, 0, x], [s, c, 0, y], [0, 0, 1, 0], [0, 0, 0, 1]], atol=1e-12
        )
        player = viewer.parked
        assert player is not None
        assert "parked at x 1.250 m, y -0.400 m, yaw 30.0 deg: 2 of 3 goals" in player.line.content
        for k, (row, goal) in enumerate(zip(rows, goals, strict=True)):
            player.step.value = k
            q = pin.neutral(model)
            for j in range(1, model.njoints):
                if model.nqs[j] == 1:
                    q[model.idx_qs[j]] = float(row[f"q_{model.names[j]}"])
            pin.framesForwardKinematics(model, data, q)
            for tip in ("right_tool0", "left_tool0", "right_base"):
                want = data.oMf[model.getFrameId(tip)].homogeneous
                np.testing.assert_allclose(viewer.live.state.frame_pose(tip), want, atol=1e-9)
            wanted = np.array([float(goal[a]) for a in "xyz"])
            np.testing.assert_allclose(player._marker.position, wanted, atol=1e-9)
            assert player._arrow.visible
            axis = np.array([float(goal[a]) for a in ("ax", "ay", "az")])
            arrow = np.asarray(player._arrow.points)[0, 1]
            np.testing.assert_allclose(arrow / np.linalg.norm(arrow), axis, atol=1e-6)
            verdict = "NOT REACHED" if k == 2 else "reached"
            assert f"goal {k} ({row['frame']}, axis): {verdict}" in player.info.content
            np.testing.assert_allclose(viewer._gizmos[0].position, viewer.tip_pose(0)[:3, 3])


def test_without_the_task_the_markers_are_the_tips_reached(parked: tuple[Path, Path]) -> None:
    from hydrolek_ik.viewer import Viewer

    folder, _ = parked
    with Viewer(RobotModel.load(), port=0, placement=folder, environment_map=False) as viewer:
        player = viewer.parked
        assert player is not None
        player.step.value = 1
        tip = viewer.live.state.frame_pose("left_tool0")
        np.testing.assert_allclose(player._marker.position, tip[:3, 3], atol=1e-12)
        assert "no --task" in player.info.content and not player._arrow.visible


def test_view_placement_command(
    parked: tuple[Path, Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from hydrolek_ik.viewer.app import Viewer

    started: list[Viewer] = []

    def once(self: Viewer) -> None:  # serve_forever without the forever
        started.append(self)
        self.stop()

    monkeypatch.setattr(Viewer, "serve_forever", once)
    folder, task = parked
    x, y, _ = PARKED
    scene = tmp_path / "cell.yaml"
    scene.write_text(  # one box on the parked chassis, one far away
        "frame: world\nobstacles:\n"
        f"  - {{name: on_chassis, type: box, size: [0.3, 0.3, 0.3], xyz: [{x}, {y}, 0.4]}}\n"
        "  - {name: far, type: sphere, radius: 0.2, xyz: [-6, 5, 1]}\n"
    )
    args = ["--scene", str(scene), "view", "--port", "0", "--placement", str(folder)]
    result = CliRunner().invoke(main, [*args, "--task", str(task)])
    assert result.exit_code == 0, result.output
    viewer = started[0]
    np.testing.assert_allclose(viewer.obstacles[0].pose[:3, 3], [x, y, 0.4])  # the world's
    assert "on_chassis" in viewer.collisions and "far" not in viewer.collisions
    bad = [
        (["view", "--port", "0", "--task", str(task)], "--task goes with --placement"),
        (["view", "--port", "0", "--placement", str(tmp_path)], "no placement.json"),
        (["--scene", str(scene), "view", "--port", "0"], "placement scene"),
        (["view", "--port", "0", "--placement", str(folder), "--play", str(folder)], "not both"),
    ]
    for argv, words in bad:
        result = CliRunner().invoke(main, argv)
        assert result.exit_code == 2, (argv, result.output)
        assert words in result.stderr and len(result.stderr.strip().splitlines()) == 1, argv


# ---------------------------------------------------------------------------- axis goals
@pytest.fixture(scope="module")
def live_viewer(hydrolek: RobotModel) -> Iterator[Any]:
    from hydrolek_ik.viewer import Viewer

    with Viewer(hydrolek, port=0, environment_map=False) as viewer:
        yield viewer


def test_axis_mode_solves_the_gizmo_axis_whatever_its_spin(live_viewer: Any) -> None:
    viewer = live_viewer
    arm = viewer.live.labels.index("right_tool0")
    chain = viewer.live.chains[arm]
    q = chain.mid_configuration + np.array([0.2, -0.15, 0.2, 0.3, -0.3, 0.0])
    goal = viewer.live.state.frame_pose(chain.base_frame) @ chain.fk(q)
    viewer.set_goal_kind("axis")
    assert viewer.panel.goal_kind.value == "axis"
    assert all(m.visible for m in viewer.gizmos.markers)  # the free-spin ring and arrow
    for spin in (0.0, 1.2, -2.5):
        spun = goal.copy()
        spun[:3, :3] = goal[:3, :3] @ pin.rpy.rpyToMatrix(0.0, 0.0, spin)
        report = viewer.drag(arm, spun)
        assert report is not None and report.success and report.kind == "axis"
        tip = viewer.tip_pose(arm)
        assert np.linalg.norm(tip[:3, 3] - goal[:3, 3]) <= 1e-3
        assert math.acos(min(1.0, float(tip[:3, 2] @ goal[:3, 2]))) <= 1e-3
        assert "axis target" in viewer.panel.readouts[arm].content
    viewer.set_goal_kind("pose")
    assert not any(m.visible for m in viewer.gizmos.markers)
    report = viewer.drag(arm, goal)
    assert report is not None and report.kind == "pose" and report.success
