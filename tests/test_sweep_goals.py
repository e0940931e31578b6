"""Goal sweeps: ``sweep --targets`` with ``<frame>.x`` columns, one row per goal set."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from hydrolek_ik.cli import main
from hydrolek_ik.collision import CollisionChecker, CollisionModel, bundled_srdf
from hydrolek_ik.model import RobotModel
from hydrolek_ik.multi import GoalSet, read_goal_sets, sample_goal_sets, write_goal_sets
from hydrolek_ik.sweep import GOAL_RUN_FORMAT, SweepConfig, read_solutions, run_goal_sweep

JOINTS = [f"left_joint_{i}" for i in range(1, 7)] + [f"right_joint_{i}" for i in range(1, 7)]


def run(*args: str) -> tuple[int, str, str]:
    result = CliRunner().invoke(main, list(args))
    return result.exit_code, result.stdout, result.stderr


@pytest.fixture(scope="module")
def bare(hydrolek: RobotModel) -> CollisionModel:
    return CollisionModel(hydrolek, None, bundled_srdf())


@pytest.fixture(scope="module")
def goal_sets(hydrolek: RobotModel, bare: CollisionModel) -> GoalSet:
    chains = [hydrolek.chain("base_link", f"{side}_tool0") for side in ("left", "right")]
    return sample_goal_sets(chains, 12, seed=5, checker=CollisionChecker(bare, chains))


@pytest.fixture()
def goal_file(goal_sets: GoalSet, tmp_path: Path) -> Path:
    path = tmp_path / "goals.csv"
    write_goal_sets(path, goal_sets)
    return path


def test_run_goal_sweep_rows(
    hydrolek: RobotModel, bare: CollisionModel, goal_sets: GoalSet
) -> None:
    summary = run_goal_sweep(
        hydrolek, ["lm"], goal_sets, [1e-3], SweepConfig(attempts=3), collision=bare
    )
    assert len(summary.rows) == len(goal_sets)
    checker = CollisionChecker(
        bare, [hydrolek.chain("base_link", f"{s}_tool0") for s in ("left", "right")]
    )
    for row in summary.rows:
        assert len(row.q) == 12
        if row.success:
            d = bare.all_distances(checker.full_configuration(np.array(row.q)))
            assert np.all(d > 0.0)
    assert summary.results.entries[0].successes >= len(goal_sets) - 1
    assert summary.run["problem"]["joint_names"] == JOINTS


def test_cli_goal_sweep_folder(goal_file: Path, tmp_path: Path) -> None:
    out = tmp_path / "run"
    code, stdout, err = run("--collision", "sweep", "--targets", str(goal_file), "--solver", "lm",
                            "--attempts", "3", "--out", str(out), "--json")  # fmt: skip
    assert code == 0, err
    doc = json.loads(stdout)
    assert doc["results"][0]["solver"] == "lm" and doc["results"][0]["n"] == 12
    header = (out / "solutions.csv").read_text().splitlines()[0].split(",")
    assert header[8:20] == [f"q_{name}" for name in JOINTS]
    rows = read_solutions(out / "solutions.csv", JOINTS)
    assert [r.index for r in rows] == list(range(12))
    assert json.loads((out / "run.json").read_text())["format"] == GOAL_RUN_FORMAT
    assert read_goal_sets(out / "targets.csv").frames == ("left_tool0", "right_tool0")
    assert (out / "summary.json").exists()
    code, _, err = run("sweep", "--out", str(out), "--resume")
    assert code == 2 and "holds a goal sweep" in err and "--targets FILE" in err
    code, _, err = run(
        "sweep", "--targets", str(goal_file), "--solver", "lm", "--out", str(out), "--overwrite"
    )
    assert code == 0, err


def test_cli_goal_sweep_resume(goal_file: Path, tmp_path: Path) -> None:
    out = tmp_path / "run"
    args = ["--collision", "sweep", "--targets", str(goal_file), "--solver", "lm", "--tol", "0.001",
            "--tol", "0.002", "--out", str(out)]  # fmt: skip
    code, _, err = run(*args)
    assert code == 0, err
    lines = (out / "solutions.csv").read_text().splitlines(keepends=True)
    (out / "solutions.csv").write_text("".join(lines[:7]) + lines[7][:20])  # interrupted
    code, stdout, err = run(*args, "--resume", "--json")
    assert code == 0, err
    assert json.loads(stdout)["rows_skipped"] == 6
    rows = read_solutions(out / "solutions.csv", JOINTS)
    assert [(r.tolerance_m, r.index) for r in rows] == [
        (t, i) for t in (0.001, 0.002) for i in range(12)
    ]
    code, _, err = run(*args[:-4], "--tol", "0.003", "--out", str(out), "--resume")
    assert code == 2 and "different" in err
    code, _, err = run(*args[1:], "--resume")  # without --collision: another setting
    assert code == 2 and "different" in err


def test_cli_goal_sweep_refusals(goal_file: Path, tmp_path: Path) -> None:
    single = tmp_path / "single"
    code, _, _ = run("sweep", "--solver", "lm", "--n", "3", "--out", str(single), "--no-plots")
    assert code == 0
    code, _, err = run(
        "sweep", "--targets", str(goal_file), "--solver", "lm", "--out", str(single), "--resume"
    )
    assert code == 2 and "single-chain sweep" in err
    code, _, err = run("--tip", "right_link_6", "sweep", "--targets", str(goal_file))
    assert code == 2 and "--tip" in err
    bad = tmp_path / "bad.csv"
    bad.write_text("left_tool0.x,left_tool0.y\n1,2\n")
    code, _, err = run("sweep", "--targets", str(bad), "--solver", "lm")
    assert code == 2 and "needs columns" in err
    code, _, err = run("sweep", "--targets", str(goal_file), "--solver", "lm", "--q0", "0,0")
    assert code == 2 and "12 values" in err


def test_cli_goal_sweep_in_memory_text(goal_file: Path) -> None:
    code, stdout, _ = run("sweep", "--targets", str(goal_file), "--solver", "lm", "--solver", "dls")
    assert code == 0
    assert "lm" in stdout and "dls" in stdout and "/12" in stdout


def test_cli_goal_sweep_interrupt_says_how_to_resume(
    goal_file: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import hydrolek_ik.sweep as sweep_module

    def interrupted(*args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(sweep_module, "run_goal_sweep", interrupted)
    out = tmp_path / "run"
    code, _, err = run("sweep", "--targets", str(goal_file), "--solver", "lm", "--out", str(out))
    assert code == 130
    lines = err.strip().splitlines()
    assert len(lines) == 1 and str(out / "solutions.csv") in lines[0] and "--resume" in lines[0]
