"""Tracking tool-axis paths: the tip's z axis along a direction per waypoint, spin free.

The arm is the bundled HydroLek right arm with a disc cutter mounted across the flange (a
fixed ``cutter`` frame whose z axis is at 90 deg to the wrist roll, as in
``tests/test_goal_kinds.py``), so that a free spin is a real five-constraint goal. The path
is the forward kinematics of a smooth joint-space motion within the joints' speeds. Every
tracked waypoint is re-checked here with ``chain.fk`` and the axis rule written again, and
every step against the chain's own velocity limits (the URDF's), not the tracker's.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from hydrolek_ik.cli import main
from hydrolek_ik.description import bundled_urdf
from hydrolek_ik.exceptions import InvalidOption, PathError
from hydrolek_ik.model import Chain, RobotModel
from hydrolek_ik.solvers import SolveOptions, create_solver
from hydrolek_ik.targets import TargetSet
from hydrolek_ik.tracking import TargetPath, line_path, read_path, track, write_path
from hydrolek_ik.tracking.anticipation import predicted_target
from hydrolek_ik.tracking.start_search import sub_path

CUTTER = """<link name="cutter"/>
<joint name="cutter_mount" type="fixed"><parent link="right_tool0"/><child link="cutter"/>
<origin xyz="0 0.05 0.12" rpy="1.5707963267948966 0 0"/></joint>
</robot>"""
TOL, ANGLE_TOL = 1e-3, 1e-3  # the defaults: 1 mm, 1e-3 rad
HEADER = "t,x,y,z,ax,ay,az"
#: Columns of a position path's trajectory.csv; an axis path appends axis_error_rad.
PLACES = ["target_x", "target_y", "target_z", "tip_x", "tip_y", "tip_z"]


@pytest.fixture(scope="module")
def cutter_urdf(tmp_path_factory: pytest.TempPathFactory) -> Path:
    file = tmp_path_factory.mktemp("cutter") / "cutter.urdf"
    file.write_text(bundled_urdf().read_text().replace("</robot>", CUTTER))
    return file


@pytest.fixture(scope="module")
def cutter_arm(cutter_urdf: Path) -> Chain:
    return RobotModel(cutter_urdf.read_text(), str(cutter_urdf)).chain("right_base", "cutter")


def _velocity(chain: Chain) -> np.ndarray:
    return np.array(chain.model.velocityLimit, dtype=float)


def _motion(chain: Chain, seed: int, count: int = 301, fraction: float = 0.7) -> np.ndarray:
    """Each joint a sine about a point near mid-range, its peak speed ``fraction`` of the
    URDF velocity limit, 100 Hz; well inside the joint limits."""
    rng = np.random.default_rng(seed)
    times = np.arange(count) / 100.0
    span = chain.upper - chain.lower
    amp = rng.uniform(0.1, 0.25, chain.n) * span
    omega = np.minimum(fraction * _velocity(chain) / amp, 2.0)
    centre = chain.mid_configuration + rng.uniform(-0.1, 0.1, chain.n) * span
    q = centre + amp * np.sin(omega * times[:, None] + rng.uniform(0, 2 * math.pi, chain.n))
    assert np.all(q > chain.lower) and np.all(q < chain.upper)
    return q


def _axis_path(chain: Chain, seed: int = 0) -> TargetPath:
    q = _motion(chain, seed)
    tips = np.array([chain.fk(row) for row in q])
    times = np.arange(len(q)) / 100.0
    return TargetPath.from_arrays(times, tips[:, :3, 3], None, {}, directions=tips[:, :3, 2])


def _axis_angle(z: np.ndarray, d: np.ndarray) -> float:
    return math.atan2(float(np.linalg.norm(np.cross(z, d))), float(z @ d))


def _check_trajectory(chain: Chain, path: TargetPath, trajectory) -> int:  # type: ignore[no-untyped-def]
    """Re-check every tracked waypoint and every step; returns the tracked count."""
    tracked = 0
    for k, status in enumerate(trajectory.status):
        tip = chain.fk(trajectory.q[k])
        d = path.targets.directions[k]
        angle = _axis_angle(tip[:3, 2], d)
        pos = float(np.linalg.norm(tip[:3, 3] - path.targets.positions[k]))
        assert trajectory.axis_error[k] == pytest.approx(angle, abs=1e-9)
        assert trajectory.position_error[k] == pytest.approx(pos, abs=1e-9)
        if status.value == "tracked":
            tracked += 1
            assert pos <= TOL and angle <= ANGLE_TOL, k
        else:
            assert pos > TOL or angle > ANGLE_TOL, k  # no waypoint called untracked wrongly
    steps = np.abs(np.diff(trajectory.q, axis=0))
    allowed = np.diff(path.times)[:, None] * _velocity(chain)[None, :]
    assert np.all(steps <= allowed * (1 + 1e-9)), float((steps / allowed).max())
    assert np.all(trajectory.q >= chain.lower) and np.all(trajectory.q <= chain.upper)
    return tracked


# ------------------------------------------------------------------------------ tracking
def test_lm_tracks_a_seam_with_the_tool_axis(cutter_arm: Chain) -> None:
    path = _axis_path(cutter_arm)
    assert path.kind == "axis" and not path.has_orientation
    trajectory = track(create_solver("lm", cutter_arm), path, retime=False)
    assert _check_trajectory(cutter_arm, path, trajectory) == len(path) == 301
    assert trajectory.orientation_error is None  # no target orientation: no pose column
    summary = trajectory.summary()
    assert summary["axis_error_rad"]["max"] <= ANGLE_TOL
    assert summary["orientation_tolerance_rad"] == ANGLE_TOL


def test_the_start_search_takes_axis_paths(cutter_arm: Chain) -> None:
    # On this motion the posture carried from waypoint 0 lags for a while; the search
    # (guides tracked backwards and forwards on sub-paths of the same kind) finds one
    # that tracks the whole path.
    path = _axis_path(cutter_arm, seed=1)
    solver = create_solver("lm", cutter_arm)
    plain = track(solver, path, retime=False)
    searched = track(solver, path, retime=False, start_search=True)
    assert _check_trajectory(cutter_arm, path, plain) == plain.tracked
    assert _check_trajectory(cutter_arm, path, searched) == len(path)
    assert searched.metadata["start_search"]["tracked_after"] == len(path)


def test_anticipation_turns_the_axis_at_the_same_rate() -> None:
    # A direction turning at a constant rate about a fixed axis is extrapolated exactly.
    angles = 0.01 * np.arange(5)
    d = np.stack([[math.cos(a), math.sin(a) * 0.6, math.sin(a) * 0.8] for a in angles])
    path = TargetPath.from_arrays(np.arange(5) * 0.01, np.zeros((5, 3)), None, {}, d)
    ahead = predicted_target(path, 2, 2)
    assert ahead.kind == "axis"
    np.testing.assert_allclose(ahead.direction, d[4], atol=1e-12)


def test_sub_paths_keep_the_axes(cutter_arm: Chain) -> None:
    path = _axis_path(cutter_arm)
    back = sub_path(path, np.arange(10, -1, -1))
    assert back.kind == "axis"
    np.testing.assert_allclose(back.targets.directions, path.targets.directions[10::-1])


def test_generated_line_with_a_constant_axis() -> None:
    path = line_path((0.9, -0.1, -0.2), (0.9, 0.1, -0.2), 1.0, 10.0, axis=(1.0, 0.0, -1.0))
    assert path.kind == "axis" and len(path) == 11
    np.testing.assert_allclose(path.targets.directions, [[2**-0.5, 0.0, -(2**-0.5)]] * 11)
    assert path.metadata["axis"] == pytest.approx([2**-0.5, 0.0, -(2**-0.5)])
    with pytest.raises(PathError, match="nonzero"):
        line_path((0.9, -0.1, -0.2), (0.9, 0.1, -0.2), 1.0, 10.0, axis=(0.0, 0.0, 0.0))
    with pytest.raises(PathError, match="not both"):
        line_path((0, 0, 0), (1, 0, 0), 1.0, 10.0, rotation=np.eye(3), axis=(0, 0, 1))


def test_a_solver_without_axis_goals_is_refused(cutter_arm: Chain) -> None:
    path = _axis_path(cutter_arm)
    with pytest.raises(InvalidOption, match="not axis goals"):
        track(create_solver("ik-pid", cutter_arm), path, retime=False)


def test_bounded_pose_paths_are_refused(cutter_arm: Chain) -> None:
    bounds = np.tile([1e-3, 1e-3, 1e-3, 1e-3, 1e-3, np.inf], (2, 1))
    targets = TargetSet(np.zeros((2, 3)), np.stack([np.eye(3)] * 2), bounds=bounds)
    path = TargetPath(np.array([0.0, 0.1]), targets)
    with pytest.raises(PathError, match="not bounded goals"):
        track(create_solver("lm", cutter_arm), path, SolveOptions(), retime=False)


# ------------------------------------------------------------------------------ files
def test_axis_path_files_round_trip(cutter_arm: Chain, tmp_path: Path) -> None:
    path = _axis_path(cutter_arm)
    file = tmp_path / "seam.csv"
    write_path(file, path)
    assert file.read_text().splitlines()[0] == HEADER
    back = read_path(file)
    assert back.kind == "axis"
    np.testing.assert_array_equal(back.targets.positions, path.targets.positions)
    np.testing.assert_allclose(back.targets.directions, path.targets.directions, atol=1e-15)
    (tmp_path / "long.csv").write_text(f"{HEADER}\n0,0.9,0,-0.2,0,0,-4\n")
    np.testing.assert_array_equal(read_path(tmp_path / "long.csv").targets.directions, [[0, 0, -1]])


def _run(*args: str) -> tuple[int, str, str]:
    result = CliRunner().invoke(main, list(args))
    return result.exit_code, result.stdout, result.stderr


def test_track_cli_writes_the_axis_column(
    cutter_arm: Chain, cutter_urdf: Path, tmp_path: Path
) -> None:
    path = _axis_path(cutter_arm)
    file = tmp_path / "seam.csv"
    write_path(
        file,
        TargetPath(
            path.times[:101],
            TargetSet(path.targets.positions[:101], directions=path.targets.directions[:101]),
        ),
    )
    out = tmp_path / "run"
    code, stdout, stderr = _run(
        "--urdf", str(cutter_urdf), "--tip", "cutter", "track", "--path", str(file),
        "--no-retime", "--out", str(out),
    )  # fmt: skip
    assert code == 0, stdout + stderr
    assert "101 of 101 waypoints tracked" in stdout and "axis error max" in stdout
    with (out / "trajectory.csv").open(newline="") as f:
        rows = list(csv.reader(f))
    head = ["t", *(f"q_{n}" for n in cutter_arm.joint_names), "position_error_m", "status"]
    assert rows[0] == [*head, *PLACES, "axis_error_rad"]  # today's columns, then the axis
    q = np.array([[float(v) for v in row[1 : 1 + cutter_arm.n]] for row in rows[1:]])
    for k, row in enumerate(rows[1:]):
        tip = cutter_arm.fk(q[k])
        angle = _axis_angle(tip[:3, 2], path.targets.directions[k])
        assert float(row[-1]) == pytest.approx(angle, abs=1e-9) and angle <= ANGLE_TOL
        assert row[len(head) - 1] == "tracked"


def test_track_cli_line_with_a_constant_axis(cutter_urdf: Path) -> None:
    # A seam along y on a horizontal surface, the cutter's axis straight down (normal to it).
    code, stdout, stderr = _run(
        "--urdf", str(cutter_urdf), "--tip", "cutter", "track",
        "--line", "1.0", "-0.05", "0.0", "1.0", "0.05", "0.0", "--axis", "0", "0", "-2",
        "--duration", "1", "--rate", "20", "--no-retime", "--json",
    )  # fmt: skip
    assert code == 0, stdout + stderr
    doc = json.loads(stdout)
    assert doc["all_tracked"] and doc["waypoints"] == 21 and doc["path"]["axis"] == [0, 0, -1]
    assert doc["axis_error_rad"]["max"] <= ANGLE_TOL and doc["jumps"] == 0


@pytest.mark.parametrize(
    ("rows", "message"),
    [
        ("0,0.9,0,-0.2,0,0,1\n0.1,0.9,0,-0.2,0,0,0\n", "waypoint 1 (data row 2)"),
        ("0,0.9,0,-0.2,0,0,1\n0.1,0.9,0,-0.2,nan,0,1\n", "finite"),
        ("0,0.9,0,-0.2,0,inf,1\n", "finite"),
    ],
)
def test_bad_axis_files_exit_2(tmp_path: Path, rows: str, message: str) -> None:
    file = tmp_path / "bad.csv"
    file.write_text(f"{HEADER}\n{rows}")
    code, _, stderr = _run("track", "--path", str(file), "--no-retime")
    assert code == 2 and message in stderr, stderr
    assert len(stderr.strip().splitlines()) == 1, stderr


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--line", "0.9", "0", "-0.2", "0.9", "0.1", "-0.2", "--duration", "1", "--axis", "0", "0", "0"], "nonzero"),
        (["--line", "0.9", "0", "-0.2", "0.9", "0.1", "-0.2", "--duration", "1", "--axis", "nan", "0", "1"], "finite"),
        (["--line", "0.9", "0", "-0.2", "0.9", "0.1", "-0.2", "--duration", "1", "--axis", "0", "0", "1", "--solver", "ik-pid"], "ik-pid supports position and pose goals"),
    ],
)  # fmt: skip
def test_bad_axis_options_exit_2(args: list[str], message: str) -> None:
    code, _, stderr = _run("track", *args, "--no-retime")
    assert code == 2 and message in stderr, stderr
    assert len(stderr.strip().splitlines()) == 1, stderr


def test_axis_with_a_path_file_exit_2(tmp_path: Path) -> None:
    file = tmp_path / "seam.csv"
    file.write_text(f"{HEADER}\n0,0.9,0,-0.2,0,0,1\n0.1,0.9,0.01,-0.2,0,0,1\n")
    code, _, stderr = _run("track", "--path", str(file), "--axis", "0", "0", "1")
    assert code == 2 and "--axis applies to --line and --circle" in stderr, stderr
    code, _, stderr = _run("track", "--path", str(file), "--solver", "state-space", "--no-retime")
    assert code == 2 and "not axis goals" in stderr and len(stderr.strip().splitlines()) == 1


def test_a_hydraulic_plant_checks_the_axis_of_every_waypoint(cutter_arm: Chain) -> None:
    # Under the plant the measured joints trail the commands: a waypoint counts as tracked
    # only when the measured tip meets the axis rule too (none is claimed on position alone).
    path = _axis_path(cutter_arm, seed=2)
    trajectory = track(create_solver("lm", cutter_arm), path, retime=False, plant="hydraulic")
    tracked = 0
    for k, status in enumerate(trajectory.status):  # the measured joints, re-checked here
        tip = cutter_arm.fk(trajectory.q[k])
        angle = _axis_angle(tip[:3, 2], path.targets.directions[k])
        pos = float(np.linalg.norm(tip[:3, 3] - path.targets.positions[k]))
        assert trajectory.axis_error[k] == pytest.approx(angle, abs=1e-9)
        assert (status.value == "tracked") == (pos <= TOL and angle <= ANGLE_TOL), k
        tracked += status.value == "tracked"
    assert tracked < len(path)  # the plant's lag costs waypoints: the axis rule was applied
    steps = np.abs(np.diff(trajectory.commanded_q, axis=0))  # the commands keep the limits
    allowed = np.diff(path.times)[:, None] * _velocity(cutter_arm)[None, :]
    assert np.all(steps <= allowed * (1 + 1e-9))


def test_an_unreachable_axis_path_is_a_result_not_an_error(tmp_path: Path) -> None:
    """The HydroLek's own tool0 cannot point straight down at these points (its wrist
    pitch limits): no waypoint is reached, the command says so and exits 1, with no
    timing (there is no joint path to time), instead of failing on the empty path."""
    out = tmp_path / "run"
    line = ["--line", "0.9", "0.1", "-0.3", "0.9", "0.3", "-0.3", "--duration", "1"]
    result = CliRunner().invoke(main, ["track", *line, "--axis", "0", "0", "-1", "--out", str(out)])
    assert result.exit_code == 1, result.output
    assert "0 of 101 waypoints tracked (101 not_reached)" in result.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["timing"] is None
