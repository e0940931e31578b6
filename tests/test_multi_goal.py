"""Multi-goal solving (hydrolek_ik.multi): both HydroLek arms together, jointly collision-free.

Collision-freeness is verified independently of the checkers: every pair's coal distance
from ``CollisionModel.all_distances`` on the full configuration.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from hydrolek_ik.collision import CollisionChecker, CollisionModel, bundled_srdf, load_scene
from hydrolek_ik.exceptions import (
    ChainError,
    ChainsShareJoints,
    FrameNotFound,
    InvalidConfiguration,
    InvalidTarget,
    UsageError,
)
from hydrolek_ik.model import RobotModel
from hydrolek_ik.multi import Goal, MultiGoalSolver, solve_goals
from hydrolek_ik.results import Status
from hydrolek_ik.solvers import SolveOptions, create_solver
from hydrolek_ik.targets import Target

EXAMPLE = Path(__file__).resolve().parents[1] / "docs" / "examples" / "scene.yaml"
TIPS = ["left_tool0", "right_tool0"]
# Targets (base_link) of a collision-free configuration of both arms whose independent lm
# answers (each arm from mid-range, the other ignored) collide: left_link_5 with
# right_link_4, 4 cm deep.
CROSSING = ([1.498, 0.223, 0.582], [1.434, 0.4, 0.448])


@pytest.fixture(scope="module")
def bare(hydrolek: RobotModel) -> CollisionModel:
    """The robot alone: arm-arm and chassis pairs (the `--collision` case)."""
    return CollisionModel(hydrolek, None, bundled_srdf())


@pytest.fixture(scope="module")
def cluttered(hydrolek: RobotModel) -> CollisionModel:
    return CollisionModel(hydrolek, load_scene(EXAMPLE), bundled_srdf())


@pytest.fixture(scope="module")
def both(hydrolek: RobotModel, bare: CollisionModel) -> MultiGoalSolver:
    return MultiGoalSolver(hydrolek, TIPS, collision=bare)


def clear_by_all_pairs(model: CollisionModel, full_q: np.ndarray) -> bool:
    """The independent check: no enabled pair in contact, every obstacle beyond the margin."""
    d = model.all_distances(full_q)
    obstacle = np.array(model.pair_is_obstacle)
    return not (np.any(d[obstacle] < model.margin) or np.any(d[~obstacle] <= 0.0))


def test_independent_answers_collide_joint_ones_do_not(
    hydrolek: RobotModel, bare: CollisionModel, both: MultiGoalSolver
) -> None:
    left, right = both.chains
    alone = [create_solver("lm", c).solve(t) for c, t in zip(both.chains, CROSSING, strict=True)]
    assert all(r.success for r in alone)
    assert both.checker is not None
    assert both.checker.check(np.concatenate([r.q for r in alone])).in_collision  # premise
    res = both.solve([Target(np.array(t)) for t in CROSSING])
    assert res.success and res.status is Status.CONVERGED
    assert clear_by_all_pairs(bare, both.checker.full_configuration(res.q))
    for chain, target, goal_result in zip(both.chains, CROSSING, res.results, strict=True):
        assert goal_result.success
        q = res.q_by_joint
        tip = chain.fk_position([q[name] for name in chain.joint_names])
        assert np.linalg.norm(tip - target) <= 1e-3
    assert left.tip_frame == "left_tool0" and right.tip_frame == "right_tool0"
    assert res.min_clearance_m is not None and res.min_clearance_m > 0.0


def test_joint_vector_order_and_names(both: MultiGoalSolver) -> None:
    res = both.solve({"right_tool0": CROSSING[1], "left_tool0": CROSSING[0]})  # any order
    assert res.frames == tuple(TIPS)
    names = [f"left_joint_{i}" for i in range(1, 7)] + [f"right_joint_{i}" for i in range(1, 7)]
    assert list(res.joint_names) == names == list(both.joint_names)
    assert list(res.q_by_joint) == names
    np.testing.assert_array_equal(res.q[:6], res.result("left_tool0").q)
    np.testing.assert_array_equal(res.q[6:], res.result("right_tool0").q)
    doc = res.to_dict()
    assert set(doc) >= {"q", "q_by_joint", "joint_names", "goals", "success", "status",
                        "min_clearance_m", "closest_pair", "base", "rounds"}  # fmt: skip
    assert [g["frame"] for g in doc["goals"]] == TIPS
    assert {"status", "position_error_m", "orientation_error_rad", "q"} <= set(doc["goals"][0])
    assert doc["base"] == "base_link"


def test_chains_sharing_joints_are_refused(hydrolek: RobotModel) -> None:
    with pytest.raises(ChainsShareJoints, match="right_joint_1") as info:
        MultiGoalSolver(hydrolek, ["right_link_4", "right_tool0"])
    assert isinstance(info.value, ChainError) and isinstance(info.value, UsageError)
    assert set(info.value.shared) == {f"right_joint_{i}" for i in range(1, 5)}
    with pytest.raises(ChainsShareJoints):
        solve_goals(hydrolek, [("left_tool0", [1, 0, 0]), ("left_finger_1", [1, 0, 0])])


def test_bad_goals_and_options(hydrolek: RobotModel, both: MultiGoalSolver) -> None:
    with pytest.raises(UsageError, match="repeated"):
        MultiGoalSolver(hydrolek, ["left_tool0", "left_tool0"])
    with pytest.raises(FrameNotFound, match="left_tool9"):
        MultiGoalSolver(hydrolek, ["left_tool9", "right_tool0"])
    with pytest.raises(ChainError, match="upstream"):  # right_tool0 is not downstream
        MultiGoalSolver(hydrolek, TIPS, base="left_link_2")
    with pytest.raises(InvalidTarget, match="one target per tip"):
        both.solve([CROSSING[0]])
    with pytest.raises(InvalidTarget, match="tips are"):
        both.solve({"left_tool0": CROSSING[0], "right_link_6": CROSSING[1]})
    with pytest.raises(InvalidConfiguration, match="12 values"):
        both.solve(list(CROSSING), q0=np.zeros(11))
    with pytest.raises(UsageError, match="moved by the chains"):
        MultiGoalSolver(hydrolek, TIPS, collision=both.collision_model, hold={"left_joint_1": 0.0})


def test_q0_per_goal_or_concatenated(both: MultiGoalSolver) -> None:
    left, right = both.chains
    flat = both.solve(
        list(CROSSING), q0=np.concatenate([left.zero_configuration, right.zero_configuration])
    )
    split = both.solve(list(CROSSING), q0=[left.zero_configuration, right.zero_configuration])
    np.testing.assert_array_equal(flat.q, split.q)


def test_without_collision_goals_are_independent(hydrolek: RobotModel) -> None:
    res = solve_goals(hydrolek, [Goal("left_tool0", Target(np.array(CROSSING[0]))),
                                 ("right_tool0", CROSSING[1])])  # fmt: skip
    assert res.success and res.rounds == 1
    assert res.min_clearance_m is None and res.closest_pair is None
    assert "min_clearance_m" not in res.to_dict()


def test_pose_goals(hydrolek: RobotModel, bare: CollisionModel, both: MultiGoalSolver) -> None:
    rng = np.random.default_rng(11)
    left, right = both.chains
    assert both.checker is not None
    solved = 0
    for _ in range(5):
        q = np.concatenate(
            [left.random_configurations(1, rng)[0], right.random_configurations(1, rng)[0]]
        )
        while both.checker.check(q).in_collision:
            q = np.concatenate(
                [left.random_configurations(1, rng)[0], right.random_configurations(1, rng)[0]]
            )
        goals = [Target.from_matrix(left.fk(q[:6])), Target.from_matrix(right.fk(q[6:]))]
        res = both.solve(goals, options=SolveOptions(attempts=5))
        solved += res.success
        if res.success:
            assert res.orientation_error is not None and res.orientation_error <= 1e-3
            assert clear_by_all_pairs(bare, both.checker.full_configuration(res.q))
    assert solved >= 4


def test_timeout_covers_the_whole_solve(both: MultiGoalSolver) -> None:
    res = both.solve(list(CROSSING), options=SolveOptions(timeout=1e-9))
    assert not res.success
    assert all(r.status is Status.TIMEOUT for r in res.results[1:])
    assert res.status is Status.TIMEOUT


@pytest.mark.parametrize(
    "name", ["pinv", "transpose", "dls", "lm", "mink", "ik-pid", "state-space"]
)
def test_every_solver_takes_multi_goal_problems(
    hydrolek: RobotModel, bare: CollisionModel, name: str
) -> None:
    from hydrolek_ik.multi import sample_goal_sets

    multi = MultiGoalSolver(hydrolek, TIPS, solver=name, collision=bare)
    assert multi.checker is not None and multi.solver_name == name
    goals = sample_goal_sets(multi.chains, 4, seed=3, checker=multi.checker)
    solved = 0
    for i in range(len(goals)):
        res = multi.solve(list(goals[i]), options=SolveOptions(attempts=5, timeout=5.0))
        assert res.solver == name and all(r.solver == name for r in res.results)
        if res.success:
            assert clear_by_all_pairs(bare, multi.checker.full_configuration(res.q))
        solved += res.success
    assert solved >= 3


def test_with_collision_binds_a_checker_of_the_chain(
    bare: CollisionModel, both: MultiGoalSolver
) -> None:
    left, right = both.chains
    solver = both.solvers[0]
    bound = solver.with_collision(CollisionChecker(bare, left))
    assert (
        bound.collision is not None and solver.collision is None and bound.params is solver.params
    )
    with pytest.raises(UsageError, match="built for joints"):
        solver.with_collision(CollisionChecker(bare, right))


def test_checker_without_static_pairs(hydrolek: RobotModel, cluttered: CollisionModel) -> None:
    """A held arm inside an obstacle: the moving arm alone is still clear."""
    left = hydrolek.chain("base_link", "left_tool0")
    right = hydrolek.chain("base_link", "right_tool0")
    # The right arm stretched down into the pipe in front of it (found by search).
    rng = np.random.default_rng(0)
    full = CollisionChecker(cluttered, [left, right])
    for q in right.random_configurations(500, rng):
        c = full.check(np.concatenate([left.mid_configuration, q]))
        if c.in_collision and c.obstacle_clearance_m < 0 and c.self_clearance_m > 0.05:
            held_right = q
            break
    hold = dict(zip(right.joint_names, held_right.tolist(), strict=True))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with_static = CollisionChecker(cluttered, left, hold)
    assert with_static.static_collisions and with_static.check(left.mid_configuration).in_collision
    moving = CollisionChecker(cluttered, left, hold, include_static=False)
    assert moving.static_collisions == () and moving.pair_counts["static"] == 0
    assert not moving.check(left.mid_configuration).in_collision


def test_seeded_count_in_the_example_scene(hydrolek: RobotModel, cluttered: CollisionModel) -> None:
    """50 goal pairs from random collision-free configurations of both arms."""
    multi = MultiGoalSolver(hydrolek, TIPS, collision=cluttered)
    assert multi.checker is not None
    left, right = multi.chains
    rng = np.random.default_rng(2024)
    solved = 0
    for _ in range(50):
        while True:
            q = np.concatenate(
                [left.random_configurations(1, rng)[0], right.random_configurations(1, rng)[0]]
            )
            if not multi.checker.check(q).in_collision:
                break
        res = multi.solve([left.fk_position(q[:6]), right.fk_position(q[6:])])
        ok = res.success and clear_by_all_pairs(cluttered, multi.checker.full_configuration(res.q))
        assert ok == res.success  # a success is never a collision
        solved += ok
    assert solved >= 49


def test_readme_and_package_examples_run(monkeypatch: pytest.MonkeyPatch) -> None:
    import re
    import textwrap

    import hydrolek_ik.multi

    root = Path(__file__).resolve().parents[1]
    monkeypatch.chdir(root)
    section = (root / "README.md").read_text().split("## Both arms together")[1]
    block = re.search(r"```python\n(.*?)```", section, re.S)
    assert block
    exec(compile(block.group(1), "README.md", "exec"), {})
    doc = hydrolek_ik.multi.__doc__ or ""
    match = re.search(r"Quick start::\n\n(.*?)\n\n\S", doc, re.S)
    assert match
    exec(compile(textwrap.dedent(match.group(1)), "hydrolek_ik.multi", "exec"), {})


def test_solves_in_threads_match_serial(hydrolek: RobotModel, cluttered: CollisionModel) -> None:
    """One MultiGoalSolver serves several threads (re-held checkers share per-thread space)."""
    from concurrent.futures import ThreadPoolExecutor

    from hydrolek_ik.multi import sample_goal_sets

    multi = MultiGoalSolver(hydrolek, TIPS, collision=cluttered)
    goals = sample_goal_sets(multi.chains, 16, seed=8, checker=multi.checker)
    serial = [multi.solve(list(goals[i])).q for i in range(len(goals))]
    with ThreadPoolExecutor(2) as pool:
        threaded = list(pool.map(lambda i: multi.solve(list(goals[i])).q, range(len(goals))))
    for a, b in zip(serial, threaded, strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.mark.slow
@pytest.mark.parametrize("with_scene", [True, False])
def test_500_pairs_jointly_collision_free(hydrolek: RobotModel, with_scene: bool) -> None:
    """The acceptance count of benchmarks/dual_arm.py (seed 0, one attempt): >= 99 %."""
    from hydrolek_ik.multi import sample_goal_sets

    model = CollisionModel(hydrolek, load_scene(EXAMPLE) if with_scene else None, bundled_srdf())
    multi = MultiGoalSolver(hydrolek, TIPS, collision=model)
    assert multi.checker is not None
    goals = sample_goal_sets(multi.chains, 500, seed=0, checker=multi.checker)
    solved = 0
    for i in range(len(goals)):
        res = multi.solve(list(goals[i]))
        ok = res.success and clear_by_all_pairs(model, multi.checker.full_configuration(res.q))
        assert ok == res.success
        solved += ok
    assert solved >= 495
