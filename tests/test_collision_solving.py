"""Solvers with a collision checker: no colliding success, in_collision status, steering.

Scenes are built here (several seeds), not only the shipped example.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hydrolek_ik.collision import CollisionChecker, CollisionModel, bundled_srdf, parse_scene
from hydrolek_ik.exceptions import UsageError
from hydrolek_ik.model import Chain, RobotModel
from hydrolek_ik.results import Status
from hydrolek_ik.solvers.base import SolveOptions
from hydrolek_ik.solvers.registry import create_solver
from hydrolek_ik.targets import Target

BUILT_IN = ["pinv", "transpose", "dls", "lm", "mink", "ik-pid", "state-space"]


def _checker(robot: RobotModel, chain: Chain, obstacles: list[dict], margin: float = 0.02):
    scene = parse_scene({"frame": "right_base", "margin": margin, "obstacles": obstacles}, "test")
    return CollisionChecker(CollisionModel(robot, scene, bundled_srdf()), chain)


def _random_scene(rng: np.random.Generator, count: int) -> list[dict]:
    """Spheres and boxes scattered in the right arm's workspace (right_base frame).

    Kept on the right arm's side (the left arm, held at home, is 0.5 m to the left).
    """
    out = []
    for i in range(count):
        xyz = [float(rng.uniform(0.3, 1.2)), float(rng.uniform(-0.7, 0.1)),
               float(rng.uniform(-0.6, 0.4))]  # fmt: skip
        if rng.random() < 0.5:
            out.append({"name": f"s{i}", "type": "sphere", "radius": float(rng.uniform(0.05, 0.2)),
                        "xyz": xyz})  # fmt: skip
        else:
            size = [float(v) for v in rng.uniform(0.05, 0.3, 3)]
            out.append({"name": f"b{i}", "type": "box", "size": size, "xyz": xyz,
                        "rpy": [float(v) for v in rng.uniform(-1, 1, 3)]})  # fmt: skip
    return out


@pytest.mark.parametrize("name", BUILT_IN)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_no_success_in_collision(
    hydrolek: RobotModel, right_arm: Chain, name: str, seed: int
) -> None:
    rng = np.random.default_rng(seed)
    checker = _checker(hydrolek, right_arm, _random_scene(rng, 4))
    solver = create_solver(name, right_arm, collision=checker)
    targets = right_arm.fk_batch(right_arm.random_configurations(15, rng))[:, :3, 3]
    opts = SolveOptions(attempts=3, max_iterations=200, timeout=5.0)
    for t in targets:
        res = solver.solve(t, options=opts)
        assert res.closest_pair is not None and res.min_clearance_m is not None
        clearance = checker.check(res.q)
        assert res.min_clearance_m == pytest.approx(clearance.min_clearance_m)
        if res.success:
            assert not clearance.in_collision
        if res.status is Status.IN_COLLISION:
            assert clearance.in_collision and res.position_error <= 1e-3


@settings(max_examples=25, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])  # fmt: skip
@given(seed=st.integers(0, 10_000), count=st.integers(1, 6))
def test_lm_never_claims_a_colliding_success(
    hydrolek: RobotModel, right_arm: Chain, seed: int, count: int
) -> None:
    rng = np.random.default_rng(seed)
    checker = _checker(hydrolek, right_arm, _random_scene(rng, count))
    solver = create_solver("lm", right_arm, collision=checker)
    target = right_arm.fk_position(right_arm.random_configurations(1, rng)[0])
    res = solver.solve(target, options=SolveOptions(attempts=5))
    if res.success:
        assert not checker.check(res.q).in_collision


def test_target_inside_an_obstacle_is_in_collision(hydrolek: RobotModel, right_arm: Chain) -> None:
    q = right_arm.mid_configuration
    tip = right_arm.fk_position(q)
    checker = _checker(hydrolek, right_arm, [
        {"name": "rock", "type": "sphere", "radius": 0.05, "xyz": [float(v) for v in tip]}
    ])  # fmt: skip
    res = create_solver("lm", right_arm, collision=checker).solve(
        tip, options=SolveOptions(attempts=10)
    )
    assert res.status is Status.IN_COLLISION and not res.success
    assert res.position_error <= 1e-3  # it reached the target; every such answer collided
    assert res.closest_pair is not None and "rock" in res.closest_pair
    assert res.to_dict()["status"] == "in_collision"


def test_lm_steers_clear_where_plain_lm_collides(hydrolek: RobotModel, right_arm: Chain) -> None:
    """Targets whose first LM answer collides are solved collision-free in one attempt."""
    rng = np.random.default_rng(3)
    checker = _checker(hydrolek, right_arm, _random_scene(rng, 5))
    plain = create_solver("lm", right_arm)
    aware = create_solver("lm", right_arm, collision=checker)
    found = steered = 0
    for q in right_arm.random_configurations(400, rng):
        if checker.check(q).in_collision:
            continue
        target = right_arm.fk_position(q)
        first = plain.solve(target)
        if not (first.success and checker.check(first.q).in_collision):
            continue
        found += 1
        res = aware.solve(target)  # one attempt: no restart can help
        steered += res.success
        if found >= 10:
            break
    assert found >= 5
    assert steered >= 0.8 * found


def test_checker_for_another_chain_is_refused(
    hydrolek: RobotModel, right_arm: Chain, left_arm: Chain
) -> None:
    checker = _checker(hydrolek, left_arm, [])
    with pytest.raises(UsageError, match="built for joints"):
        create_solver("lm", right_arm, collision=checker)
    with pytest.raises(UsageError, match="CollisionChecker"):
        create_solver("lm", right_arm, collision=object())


def test_batch_with_collision_equals_single_solves(hydrolek: RobotModel, right_arm: Chain) -> None:
    rng = np.random.default_rng(4)
    checker = _checker(hydrolek, right_arm, _random_scene(rng, 4))
    solver = create_solver("lm", right_arm, collision=checker)
    targets = right_arm.fk_batch(right_arm.random_configurations(30, rng))[:, :3, 3]
    opts = SolveOptions(attempts=4)
    batch = solver.solve_batch(targets, options=opts)
    assert batch.min_clearance_m is not None and batch.closest_pair is not None
    for i, t in enumerate(targets):
        single = solver.solve(Target(t), options=opts)
        assert single.status.value == batch[i].status.value
        np.testing.assert_array_equal(single.q, batch.q[i])


def test_joints_upstream_of_the_base_are_checked_where_the_chain_assumes_them(
    hydrolek: RobotModel,
) -> None:
    """A chain from right_link_2 locks right_joint_1..2 at neutral: so must the checker."""
    import pinocchio as pin

    chain = hydrolek.chain("right_link_2", "right_tool0")
    model = CollisionModel(hydrolek, None, bundled_srdf())
    checker = CollisionChecker(model, chain)
    full = checker.full_configuration(chain.mid_configuration)
    pm = hydrolek.pin_model
    for name in ("right_joint_1", "right_joint_2"):
        idx = pm.joints[pm.getJointId(name)].idx_q
        assert full[idx] == pin.neutral(pm)[idx]
    with pytest.raises(UsageError, match="between the root and the chain's base"):
        CollisionChecker(model, chain, {"right_joint_2": 0.3})
