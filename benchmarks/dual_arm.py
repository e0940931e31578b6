"""Both HydroLek arms solved together, jointly collision-free: success rate and time per pair.

Workload, for each of two collision settings, the bundled robot and
``urdf/brokk_hydrolek.srdf`` (the CLI's ``--scene docs/examples/scene.yaml`` and
``--collision``):

* ``scene``: the example scene's four obstacles (margin 0.02 m) and the robot itself;
* ``collision``: the robot alone (arm-arm and arm-chassis pairs).

``--n`` goal pairs (``left_tool0``, ``right_tool0`` in ``base_link``) = FK of random
configurations of both arms (all 12 joints uniform within the limits,
``default_rng(--seed)``) that one ``CollisionChecker`` over both chains finds
collision-free (rejection sampling: :func:`hydrolek_ik.multi.sample_goal_sets`). Position
goals by default, full pose with ``--pose``. Each pair is solved by
``MultiGoalSolver(robot, ["left_tool0", "right_tool0"], solver=--solver,
collision=model)`` from mid-range with ``SolveOptions(attempts=--attempts)`` (1 s for the
whole pair), after one untimed warm-up solve.

A pair counts as **solved** only when, independently of the solver: both tips are within
1 mm (pose: and 1e-3 rad) of their goals by ``Chain.fk`` of the returned joints, and
``CollisionModel.all_distances`` (every checked pair, exhaustive) on the full
configuration has no enabled robot pair at distance <= 0 and no obstacle pair below the
margin. Printed: solved / n, answers the solver called a success that the independent
check refuses (must be 0), median and p95 time per pair (outer clock around ``solve``),
the rounds used, and, for comparison, how many pairs solved by each arm alone (``lm``
without collision checking, the other arm ignored) collide.

Run::

    python benchmarks/dual_arm.py --n 500 --seed 0
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

from hydrolek_ik.collision import CollisionModel, bundled_srdf, load_scene
from hydrolek_ik.environment import environment_info
from hydrolek_ik.model import Chain, RobotModel
from hydrolek_ik.multi import GoalSet, MultiGoalResult, MultiGoalSolver, sample_goal_sets
from hydrolek_ik.solvers import SolveOptions, create_solver

SCENE = Path(__file__).resolve().parents[1] / "docs" / "examples" / "scene.yaml"
TIPS = ["left_tool0", "right_tool0"]


def reaches(chain: Chain, q: np.ndarray, goal_position: np.ndarray, rotation: object) -> bool:
    pose = chain.fk(q)
    if np.linalg.norm(pose[:3, 3] - goal_position) > 1e-3:
        return False
    if rotation is None:
        return True
    angle = float(np.linalg.norm(pin.log3(np.asarray(rotation) @ pose[:3, :3].T)))
    return angle <= 1e-3 and chain.within_limits(q)


def independently_solved(
    multi: MultiGoalSolver, model: CollisionModel, goals: GoalSet, i: int, res: MultiGoalResult
) -> bool:
    parts = multi.split(res.q)
    for chain, part, goal in zip(multi.chains, parts, goals[i], strict=True):
        if not reaches(chain, part, goal.target.position, goal.target.rotation):
            return False
    if multi.checker is None:
        raise RuntimeError("the benchmark needs a collision model")
    d = model.all_distances(multi.checker.full_configuration(res.q))
    obstacle = np.array(model.pair_is_obstacle)
    return not (np.any(d[obstacle] < model.margin) or np.any(d[~obstacle] <= 0.0))


def alone_colliding(multi: MultiGoalSolver, goals: GoalSet) -> int:
    """Pairs whose two single-arm lm answers (no collision checking) collide jointly."""
    alone = [create_solver("lm", c) for c in multi.chains]
    count = 0
    for i in range(len(goals)):
        results = [s.solve(g.target) for s, g in zip(alone, goals[i], strict=True)]
        if all(r.success for r in results) and multi.checker is not None:
            count += multi.checker.check(np.concatenate([r.q for r in results])).in_collision
    return count


def run(setting: str, robot: RobotModel, args: argparse.Namespace) -> None:
    scene = load_scene(SCENE) if setting == "scene" else None
    model = CollisionModel(robot, scene, bundled_srdf())
    multi = MultiGoalSolver(robot, TIPS, solver=args.solver, collision=model)
    goals = sample_goal_sets(multi.chains, args.n, args.seed, multi.checker, args.pose)
    options = SolveOptions(attempts=args.attempts)
    multi.solve(list(goals[0]), options=options)  # warm-up
    times, rounds, solved, false_success = [], [], 0, 0
    for i in range(len(goals)):
        t0 = time.perf_counter()
        res = multi.solve(list(goals[i]), options=options)
        times.append(time.perf_counter() - t0)
        rounds.append(res.rounds)
        ok = independently_solved(multi, model, goals, i, res)
        solved += ok
        false_success += res.success and not ok
    ms = np.array(times) * 1e3
    kind = "pose" if args.pose else "position"
    print(f"\n[{setting}] {len(model.pair_names)} pairs, {args.n} {kind} goal pairs, "
          f"solver {args.solver}, attempts {args.attempts}")  # fmt: skip
    print(f"  solved jointly collision-free: {solved}/{args.n} ({100 * solved / args.n:.1f} %)")
    print(f"  successes refused by the independent check: {false_success}")
    print(f"  time per pair: median {np.median(ms):.2f} ms, p95 {np.percentile(ms, 95):.2f} ms")
    used = np.bincount(rounds)
    print("  rounds used: " + ", ".join(f"{r}: {c}" for r, c in enumerate(used) if c))
    colliding = alone_colliding(multi, goals)
    print(f"  each arm alone (lm, no collision checking): {colliding} pairs collide")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--n", type=int, default=500)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--attempts", type=int, default=1)
    parser.add_argument("--solver", default="lm")
    parser.add_argument("--pose", action="store_true", help="full-pose goals")
    parser.add_argument("--setting", choices=["scene", "collision", "both"], default="both")
    args = parser.parse_args()
    env = environment_info()
    print({k: env[k] for k in sorted(env) if not isinstance(env[k], dict)})
    robot = RobotModel.load()
    for setting in ("scene", "collision") if args.setting == "both" else (args.setting,):
        run(setting, robot, args)


if __name__ == "__main__":
    main()
