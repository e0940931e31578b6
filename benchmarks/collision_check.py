"""Collision checking on the HydroLek right arm in the example scene: cost and lm's collision rate.

Two measurements, both with the bundled robot, ``urdf/brokk_hydrolek.srdf`` and
``docs/examples/scene.yaml`` (margin 0.02 m), the left arm held at its SRDF home:

1. **Cost of** ``CollisionChecker.check(q)`` on ``--configs`` configurations of the right
   arm drawn uniformly within its limits (``default_rng(--seed)``), against the
   exhaustive reference: ``pinocchio.computeDistances`` over every checked pair of the
   same model (plus reading the distances back), both after one untimed warm-up pass.
   Prints the median and p95 in microseconds of each, the ratio of the medians, the pair
   counts, and that both gave the same minimum on every configuration.
2. **Collision rate of collision-unaware lm answers**: ``--targets`` targets = FK of
   random right-arm configurations (``default_rng(--seed)``) that are collision-free in
   the scene (rejection sampling; the acceptance rate is printed), position only and,
   separately, full pose; solved by ``create_solver("lm", chain)`` from mid-range with
   default options; the share of solved answers that the checker reports in collision.

Run::

    python benchmarks/collision_check.py --configs 2000 --targets 1000 --seed 0
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

from hydrolek_ik.collision import CollisionChecker, CollisionModel, bundled_srdf, load_scene
from hydrolek_ik.environment import environment_info
from hydrolek_ik.model import Chain, RobotModel
from hydrolek_ik.solvers import create_solver
from hydrolek_ik.targets import TargetSet

SCENE = Path(__file__).resolve().parents[1] / "docs" / "examples" / "scene.yaml"


def percentiles(samples: list[float]) -> str:
    us = np.array(samples) * 1e6
    return f"median {np.median(us):7.1f} us, p95 {np.percentile(us, 95):7.1f} us"


def cost(
    model: CollisionModel, checker: CollisionChecker, chain: Chain, count: int, seed: int
) -> None:
    qs = chain.random_configurations(count, np.random.default_rng(seed))
    full = [checker.full_configuration(q) for q in qs]
    pin_model, geom = model.robot.pin_model, model.geometry_model
    data, gdata = pin_model.createData(), model.create_geometry_data()

    def exhaustive(qf: np.ndarray) -> float:
        pin.computeDistances(pin_model, data, geom, gdata, qf)
        return min(r.min_distance for r in gdata.distanceResults)

    for q, qf in zip(qs, full, strict=True):  # warm-up (and compile the broad phase)
        checker.check(q)
        exhaustive(qf)
    fast, slow, same = [], [], 0
    for q, qf in zip(qs, full, strict=True):
        t0 = time.perf_counter()
        clearance = checker.check(q)
        t1 = time.perf_counter()
        reference = exhaustive(qf)
        t2 = time.perf_counter()
        fast.append(t1 - t0)
        slow.append(t2 - t1)
        same += clearance.min_clearance_m == reference
    print(f"pairs: {len(model.pair_names)} checked, {checker.pair_counts}")
    print(f"check():            {percentiles(fast)}")
    print(f"computeDistances:   {percentiles(slow)}")
    print(
        f"ratio of medians:   {np.median(slow) / np.median(fast):.1f}x; same minimum {same}/{count}"
    )


def collision_rate(checker: CollisionChecker, chain: Chain, count: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    free: list[np.ndarray] = []
    tried = 0
    while len(free) < count:
        q = chain.random_configurations(1, rng)[0]
        tried += 1
        if not checker.check(q).in_collision:
            free.append(q)
    qs = np.array(free)
    print(f"collision-free random configurations: {count}/{tried} = {count / tried:.1%}")
    poses = chain.fk_batch(qs)
    solver = create_solver("lm", chain)
    for label, rotations in (("position", None), ("full pose", poses[:, :3, :3].copy())):
        batch = solver.solve_batch(TargetSet(poses[:, :3, 3].copy(), rotations, qs))
        hits = np.array([checker.check(q).in_collision for q in batch.q])
        solved = batch.success
        print(
            f"lm, {label}: solved {solved.sum()}/{count}; answers in collision "
            f"{hits[solved].sum()}/{solved.sum()} = {hits[solved].mean():.1%} of the solved"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--configs", type=int, default=2000)
    parser.add_argument("--targets", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    env = environment_info()
    print(
        f"# {env['platform']}; {env['cpu']}; {env['cpus_usable']} usable CPUs; threads {env['threads']}"
    )
    print(f"# {', '.join(f'{k} {v}' for k, v in env['packages'].items() if v)}")
    print(f"# configs {args.configs}, targets {args.targets}, seed {args.seed}, scene {SCENE.name}")
    robot = RobotModel.load()
    chain = robot.chain("right_base", "right_tool0")
    model = CollisionModel(robot, load_scene(SCENE), bundled_srdf())
    checker = CollisionChecker(model, chain)
    cost(model, checker, chain, args.configs, args.seed)
    collision_rate(checker, chain, args.targets, args.seed)


if __name__ == "__main__":
    main()
