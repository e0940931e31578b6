"""Goal sets (hydrolek_ik.multi.goal_sets): CSV round trip, bad files, collision-free sampling."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hydrolek_ik.collision import CollisionChecker, CollisionModel, bundled_srdf
from hydrolek_ik.exceptions import InvalidTarget
from hydrolek_ik.model import RobotModel
from hydrolek_ik.multi import (
    GoalSet,
    goal_sets_csv_text,
    is_goal_header,
    parse_goal_sets_csv,
    read_goal_sets,
    sample_goal_sets,
    write_goal_sets,
)
from hydrolek_ik.targets import TargetSet


@pytest.fixture(scope="module")
def chains(hydrolek: RobotModel) -> list:
    return [hydrolek.chain("base_link", "left_tool0"), hydrolek.chain("base_link", "right_tool0")]


def test_sampled_rows_are_collision_free_and_round_trip(
    hydrolek: RobotModel, chains: list, tmp_path: Path
) -> None:
    checker = CollisionChecker(CollisionModel(hydrolek, None, bundled_srdf()), chains)
    sets = sample_goal_sets(chains, 20, seed=3, checker=checker)
    assert len(sets) == 20 and sets.frames == ("left_tool0", "right_tool0")
    assert sets.configurations is not None and sets.configurations.shape == (20, 12)
    for q in sets.configurations:
        assert not checker.check(q).in_collision
    np.testing.assert_allclose(
        sets.targets[1].positions[0], chains[1].fk_position(sets.configurations[0, 6:])
    )
    path = tmp_path / "goals.csv"
    write_goal_sets(path, sets)
    header = path.read_text().splitlines()[0]
    assert header == ",".join(f"{f}.{a}" for f in sets.frames for a in "xyz")
    back = read_goal_sets(path)
    for a, b in zip(back.targets, sets.targets, strict=True):
        np.testing.assert_array_equal(a.positions, b.positions)  # shortest round-trip floats
    goals = back[4]
    assert [g.frame for g in goals] == list(sets.frames)


def test_pose_columns(chains: list) -> None:
    sets = sample_goal_sets(chains, 3, seed=1, orientation=True)
    text = goal_sets_csv_text(sets)
    assert text.splitlines()[0].count(".qw") == 2
    back = parse_goal_sets_csv(text, "mem")
    for a, b in zip(back.targets, sets.targets, strict=True):
        assert a.rotations is not None and b.rotations is not None
        np.testing.assert_allclose(a.rotations, b.rotations, atol=1e-12)
    mixed = GoalSet(
        ("a", "b"), (TargetSet(np.zeros((1, 3))), TargetSet(np.ones((1, 3)), np.eye(3)[None]))
    )
    back = parse_goal_sets_csv(goal_sets_csv_text(mixed), "m")
    assert back.targets[0].rotations is None and back.targets[1].rotations is not None


def test_goal_header_detection() -> None:
    assert is_goal_header(["left_tool0.x", "left_tool0.y", "left_tool0.z"])
    assert not is_goal_header(["x", "y", "z"])
    assert not is_goal_header(["a.x", "b.w"])


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "empty"),
        ("a.x,a.y,a.z\n", "no goal rows"),
        ("a.x,a.y\n1,2\n", "needs columns"),
        ("a.x,a.y,a.z,a.qx\n1,2,3,0\n", "needs columns"),
        ("a.x,a.y,a.z,a.x\n1,2,3,4\n", "given twice"),
        ("a.x,a.y,a.z\n1,2\n", "expected 3 values"),
        ("a.x,a.y,a.z\n1,2,nan\n", "finite"),
        ("a.x,a.y,a.z\n1,2,b\n", "could not convert"),
        ("a.x,a.y,a.z,a.qx,a.qy,a.qz,a.qw\n1,2,3,0,0,0,2\n", "unit norm"),
        ("x,y,z\n1,2,3\n", "goal-set header"),
    ],
)
def test_bad_goal_files(text: str, message: str) -> None:
    with pytest.raises(InvalidTarget, match=message):
        parse_goal_sets_csv(text, "bad.csv")


def test_bad_sets_and_sampling(chains: list, tmp_path: Path) -> None:
    with pytest.raises(InvalidTarget, match="as many targets"):
        GoalSet(("a", "b"), (TargetSet(np.zeros((1, 3))), TargetSet(np.zeros((2, 3)))))
    with pytest.raises(InvalidTarget, match="twice"):
        GoalSet(("a", "a"), (TargetSet(np.zeros((1, 3))), TargetSet(np.zeros((1, 3)))))
    with pytest.raises(InvalidTarget, match="positive integer"):
        sample_goal_sets(chains, 0)
    with pytest.raises(InvalidTarget, match="not found"):
        read_goal_sets(tmp_path / "missing.csv")
