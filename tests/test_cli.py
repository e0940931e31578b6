"""CLI contracts: exit codes, one-line errors, JSON keys, the urdf and validate commands."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from hydrolek_ik.cli import main
from hydrolek_ik.description import bundled_urdf, bundled_xacro
from hydrolek_ik.model import load_chain


def run(*args: str) -> tuple[int, str, str]:
    result = CliRunner().invoke(main, list(args))
    return result.exit_code, result.stdout, result.stderr


def test_solve_json_contract() -> None:
    code, out, _ = run(
        "solve", "--solver", "lm", "--target", "900", "100", "-300", "--units", "mm", "--json"
    )
    assert code == 0
    doc = json.loads(out)
    for key in (
        "solver",
        "success",
        "status",
        "q",
        "joint_names",
        "iterations",
        "position_error_m",
        "time_s",
    ):
        assert key in doc
    assert doc["joint_names"] == [f"right_joint_{i}" for i in range(1, 7)]
    chain = load_chain()
    reached = chain.fk(np.array(doc["q"]))[:3, 3]
    assert np.linalg.norm(reached - [0.9, 0.1, -0.3]) <= 1e-3
    assert doc["target_m"] == pytest.approx([0.9, 0.1, -0.3])


def test_solve_with_orientation_and_start() -> None:
    chain = load_chain()
    q = chain.mid_configuration + 0.1
    pose = chain.fk(q)
    import pinocchio as pin

    rpy = pin.rpy.matrixToRpy(pose[:3, :3])
    code, out, _ = run(
        "solve", "--solver", "lm", "--target", *map(str, pose[:3, 3]), "--rpy", *map(str, rpy),
        "--q0", ",".join(map(str, chain.mid_configuration)), "--attempts", "5", "--json",
    )  # fmt: skip
    assert code == 0, out
    doc = json.loads(out)
    assert doc["orientation_error_rad"] <= 1e-3


def test_unsolved_exits_1() -> None:
    code, out, _ = run("solve", "--target", "5", "5", "5")
    assert code == 1 and "NOT solved" in out


@pytest.mark.parametrize(
    ("args", "code", "fragment"),
    [
        (["--tip", "right_tol0", "solve", "--target", "1", "0", "0"], 2, "right_tool0"),
        (["--urdf", "missing.urdf", "solve", "--target", "1", "0", "0"], 3, "not found"),
        (["solve", "--solver", "nope", "--target", "1", "0", "0"], 2, "available solvers"),
        (["solve", "--target", "1", "0", "0", "--q0", "1,2"], 2, "6 values"),
        (["solve", "--target", "1", "0", "0", "--tol", "-1"], 2, "'--tol'"),
        (["solve", "--target", "1", "0", "0", "--preset", "nope"], 2, "available presets"),
        (["solve", "--target", "1", "0", "0", "--attempts", "0"], 2, "attempts"),
    ],
)
def test_errors_are_one_line_with_exit_codes(args: list[str], code: int, fragment: str) -> None:
    exit_code, _, err = run(*args)
    assert exit_code == code, err
    lines = [line for line in err.splitlines() if line.strip()]
    if lines and lines[0].startswith("error:"):
        assert len(lines) == 1
    assert fragment in err
    assert "Traceback" not in err


def test_urdf_command_reproduces_committed_file(tmp_path: Path) -> None:
    out = tmp_path / "robot.urdf"
    code, _, _ = run("urdf", str(bundled_xacro()), "-o", str(out))
    assert code == 0
    assert out.read_text() == bundled_urdf().read_text()
    code, stdout, _ = run("urdf")
    assert code == 0 and stdout == bundled_urdf().read_text()


def test_urdf_command_mappings(tmp_path: Path) -> None:
    code, stdout, _ = run("urdf", str(bundled_xacro()), "right_mount_xyz:=0.5 -0.4 1.0")
    assert code == 0 and 'xyz="0.5 -0.4 1.0"' in stdout
    code, _, err = run("urdf", str(bundled_xacro()), "not-a-mapping")
    assert code == 2 and "not-a-mapping" in err


@pytest.mark.parametrize("name", ["brokk_hydrolek", "planar_3dof"])
def test_validate_bundled(name: str) -> None:
    code, out, _ = run("validate", str(bundled_urdf(name)))
    assert code == 0 and "OK" in out


def test_validate_reports_each_defect(tmp_path: Path) -> None:
    text = bundled_urdf().read_text()
    broken = text.replace('<child link="right_link_3"/>', '<child link="right_link_9"/>', 1)
    broken = broken.replace('name="left_link_2"', 'name="left_link_1"', 1)
    path = tmp_path / "broken.urdf"
    path.write_text(broken)
    code, _, err = run("validate", str(path))
    assert code == 3
    assert "right_link_9" in err and "left_link_1" in err
    (tmp_path / "junk.urdf").write_text("<robot name='x'><link name='a'>")
    code, _, err = run("validate", str(tmp_path / "junk.urdf"))
    assert code == 3 and "XML" in err.upper()


def test_urdf_mapping_without_xacro_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The README line: `hydrolek-ik urdf -o brokk.urdf right_mount_xyz:="0.45 -0.3 0.9"`."""
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(
        main, ["urdf", "-o", "brokk.urdf", "right_mount_xyz:=0.45 -0.3 0.9"]
    )
    assert result.exit_code == 0, result.output
    text = (tmp_path / "brokk.urdf").read_text()
    assert 'xyz="0.45 -0.3 0.9"' in text
    assert text != bundled_urdf().read_text()
    # Several mappings, none of them a file, on stdout.
    code, stdout, err = run("urdf", "right_mount_xyz:=0.5 -0.4 1.0", "left_mount_xyz:=0.5 0.4 1.0")
    assert code == 0, err
    assert 'xyz="0.5 -0.4 1.0"' in stdout and 'xyz="0.5 0.4 1.0"' in stdout


def test_urdf_out_creates_parents_or_fails_in_one_line(tmp_path: Path) -> None:
    nested = tmp_path / "a" / "b" / "robot.urdf"
    code, _, err = run("urdf", "-o", str(nested))
    assert code == 0, err
    assert nested.read_text() == bundled_urdf().read_text()
    blocker = tmp_path / "a_file"
    blocker.write_text("not a directory")
    code, _, err = run("urdf", "-o", str(blocker / "robot.urdf"))
    assert code == 2
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: cannot write "), err
    assert "Traceback" not in err
