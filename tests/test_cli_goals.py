"""``hydrolek-ik solve --goal``: several tips together, its JSON keys, exit codes, usage errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from hydrolek_ik.cli import main
from hydrolek_ik.collision import CollisionModel, bundled_srdf, load_scene
from hydrolek_ik.model import RobotModel

EXAMPLE = Path(__file__).resolve().parents[1] / "docs" / "examples" / "scene.yaml"
# Targets (base_link) whose independent lm answers make the arms collide (tests/test_multi_goal.py).
LEFT = ["left_tool0", "1.498", "0.223", "0.582"]
RIGHT = ["right_tool0", "1.434", "0.4", "0.448"]
JOINTS = [f"left_joint_{i}" for i in range(1, 7)] + [f"right_joint_{i}" for i in range(1, 7)]


def run(*args: str) -> tuple[int, str, str]:
    result = CliRunner().invoke(main, list(args))
    return result.exit_code, result.stdout, result.stderr


def independent_check(model: CollisionModel, q_by_joint: dict[str, float]) -> bool:
    """Every pair's distance at the full configuration (home for the other joints)."""
    pin_model = model.robot.pin_model
    q = np.array(model.home)
    for name, value in q_by_joint.items():
        q[pin_model.joints[pin_model.getJointId(name)].idx_q] = value
    d = model.all_distances(q)
    obstacle = np.array(model.pair_is_obstacle)
    return not (np.any(d[obstacle] < model.margin) or np.any(d[~obstacle] <= 0.0))


def test_goal_json_contract_and_joint_clearance(hydrolek: RobotModel) -> None:
    # A budget far above the run time: on a fresh clone the first collision check compiles
    # its kernels inside this solve.
    code, out, err = run(
        "--collision", "solve", "--goal", *LEFT, "--goal", *RIGHT, "--json", "--timeout", "120"
    )
    assert code == 0, err
    doc = json.loads(out)
    assert doc["success"] is True and doc["status"] == "converged"
    assert doc["joint_names"] == JOINTS and list(doc["q_by_joint"]) == JOINTS
    assert doc["q"] == [doc["q_by_joint"][n] for n in JOINTS]
    assert doc["base"] == "base_link" and doc["collision_checked"] is True
    assert doc["min_clearance_m"] > 0 and len(doc["closest_pair"]) == 2
    assert [g["frame"] for g in doc["goals"]] == ["left_tool0", "right_tool0"]
    for goal in doc["goals"]:
        assert goal["status"] == "converged" and goal["position_error_m"] <= 1e-3
        assert {"target_m", "target_rpy_rad", "q", "joint_names", "attempts"} <= set(goal)
    assert doc["goals"][1]["target_m"] == pytest.approx([1.434, 0.4, 0.448])
    assert independent_check(CollisionModel(hydrolek, None, bundled_srdf()), doc["q_by_joint"])


def test_goal_order_sets_the_joint_order() -> None:
    code, out, _ = run("solve", "--goal", *RIGHT, "--goal", *LEFT, "--json")
    assert code == 0
    doc = json.loads(out)
    assert doc["joint_names"] == JOINTS[6:] + JOINTS[:6]
    assert "min_clearance_m" not in doc and doc["collision_checked"] is False


def test_goal_in_the_scene_with_units_and_text(hydrolek: RobotModel) -> None:
    left = ["left_tool0", *(str(float(v) * 1000) for v in LEFT[1:])]
    right = ["right_tool0", *(str(float(v) * 1000) for v in RIGHT[1:])]
    args = ["--scene", str(EXAMPLE), "solve", "--goal", *left, "--goal", *right, "--units", "mm"]
    code, out, _ = run(*args, "--json")
    assert code == 0
    doc = json.loads(out)
    model = CollisionModel(hydrolek, load_scene(EXAMPLE), bundled_srdf())
    assert independent_check(model, doc["q_by_joint"])
    code, out, _ = run(*args)
    assert code == 0
    assert "lm: solved, 2 goals from base_link" in out and "clearance" in out
    assert "left_tool0: solved" in out and "right_joint_6 =" in out


def test_unsolved_goal_exits_1() -> None:
    code, out, _ = run("solve", "--goal", "left_tool0", "9", "9", "9", "--goal", *RIGHT, "--json")
    assert code == 1
    doc = json.loads(out)
    assert doc["success"] is False and doc["goals"][0]["success"] is False
    assert doc["goals"][1]["success"] is True and doc["status"] == doc["goals"][0]["status"]


def test_goal_rpy_orients_its_goal() -> None:
    q = np.array([0.1, 0.9, -0.5, 0.2, -1.0, 0.3])
    import pinocchio as pin

    from hydrolek_ik.model import load_chain

    chain = load_chain(base="base_link", tip="left_tool0")
    pose = chain.fk(q)
    rpy = pin.rpy.matrixToRpy(pose[:3, :3])
    code, out, _ = run(
        "solve", "--goal", "left_tool0", *map(str, pose[:3, 3]), "--goal-rpy", "left_tool0",
        *map(str, rpy), "--goal", *RIGHT, "--attempts", "10", "--json",
    )  # fmt: skip
    assert code == 0
    doc = json.loads(out)
    assert doc["goals"][0]["orientation_error_rad"] <= 1e-3
    assert doc["goals"][0]["target_rpy_rad"] == pytest.approx(list(rpy))
    assert doc["goals"][1]["orientation_error_rad"] is None


def test_explicit_base_wins() -> None:
    code, out, _ = run(
        "--base", "right_base", "solve", "--goal", "right_tool0", "0.9", "0.1", "-0.3", "--json"
    )
    assert code == 0
    assert json.loads(out)["base"] == "right_base"
    code, _, err = run("--base", "left_link_2", "solve", "--goal", *RIGHT)
    assert code == 2 and err.startswith("error:") and "upstream" in err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--target", "0.9", "0.1", "-0.3", "--goal", *RIGHT], "either --target"),
        ([], "--target X Y Z"),
        (["--goal", *RIGHT, "--rpy", "0", "0", "0"], "--goal-rpy"),
        (["--goal", *RIGHT, "--goal-rpy", "left_tool0", "0", "0", "0"], "no --goal for that frame"),
        (["--goal", *RIGHT, "--goal", *RIGHT], "given twice"),
        (["--goal", *RIGHT, "--goal", "right_link_4", "1", "0", "1"], "share joints"),
        (["--goal", "right_tool9", "1", "0", "1"], "unknown frame"),
        (["--goal", *RIGHT, "--q0", "0,0,0"], "6 values"),
        (["--target", "0.9", "0.1", "-0.3", "--goal-rpy", "right_tool0", "0", "0", "0"], "--rpy"),
    ],
)
def test_usage_errors_exit_2(args: list[str], message: str) -> None:
    code, _, err = run("solve", *args)
    assert code == 2, err
    assert message in err and err.startswith("error:")


def test_tip_and_hold_on_a_goal_joint_exit_2() -> None:
    code, _, err = run("--tip", "right_link_6", "solve", "--goal", *RIGHT)
    assert code == 2 and "--tip" in err
    code, _, err = run("--collision", "--hold", "right_joint_1=0", "solve", "--goal", *RIGHT)
    assert code == 2 and "moved by the chains" in err
