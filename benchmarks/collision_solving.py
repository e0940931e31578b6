"""Collision-aware solving on the HydroLek right arm: how often answers collide, and at what cost.

The shipped example scene (``docs/examples/scene.yaml``, margin 0.02 m), the bundled SRDF,
the left arm held at its SRDF home; the right arm ``right_base -> right_tool0``;
position-only targets. Two workloads per scene:

* **A** (``--n-a``, default 1000): targets = FK of random right-arm configurations
  (``default_rng(--seed)``, one ``chain.random_configurations(1, rng)`` draw at a time,
  uniform within the limits) kept when ``checker.check(q)`` is not in collision (the same
  stream as ``benchmarks/collision_check.py``);
* **B** (``--n-b``, default 500): the same kind of draws from ``default_rng(--seed + 1000)``,
  kept when collision-free with an obstacle clearance between 5 mm and 5 cm beyond the
  margin (``0.005 <= obstacle_clearance_m - margin <= 0.05``): targets near obstacles.

Rows, per workload, for ``lm``, ``dls``, ``ik-pid``, ``state-space`` and ``mink`` (default
presets, mid-range start, ``SolveOptions`` defaults otherwise: 1 mm, 1.0 s per solve):

* **unaware**: ``create_solver(name, chain)``, 1 attempt; answers re-checked afterwards
  with the checker: the share of *reached* answers that collide;
* **aware**: ``create_solver(name, chain, collision=checker)``, ``--attempts`` (20)
  attempts: ``lm`` steers with its clearance QP, ``mink`` with
  ``mink.CollisionAvoidanceLimit``, the others only reject colliding answers and restart.

Every answer is re-checked by this script: reached = Pinocchio FK within 1 mm and the
joints within their limits (1e-9 slack); verified = reached and ``checker.check`` not in
collision. "1st" = verified with ``Result.attempts == 1`` (what one attempt gives: the
first attempt starts at mid-range whatever the attempt count). Times: outer clock around
each ``solve()`` call, after 5 untimed warm-up solves per row; median, p95.

Then ``--random-scenes`` (seeds 1, 2, 3) scenes of 4 random primitives in the right arm's
workspace (resampled while one collides with the chassis or the held left arm) with the
same workloads at ``--random-n`` (200) targets each, to show nothing is tuned to the
shipped scene. Prints the environment (``environment_info``), the load average before
and after, the CPU time other processes used during the run, and the command.

Run::

    python benchmarks/collision_solving.py [--n-a 1000] [--n-b 500] [--random-n 200] [--json out.json]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import json
import sys
import time
import warnings
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from hydrolek_ik.collision import (
    CollisionChecker,
    CollisionModel,
    StaticCollisionWarning,
    bundled_srdf,
    load_scene,
    parse_scene,
)
from hydrolek_ik.environment import environment_info
from hydrolek_ik.model import Chain, RobotModel
from hydrolek_ik.solvers import SolveOptions, create_solver

SCENE = Path(__file__).resolve().parents[1] / "docs" / "examples" / "scene.yaml"
SOLVERS = ("lm", "dls", "ik-pid", "state-space", "mink")
NEAR = (0.005, 0.05)  # workload B: obstacle clearance beyond the margin [m]
WARM_UP = 5


@dataclass
class Row:
    scene: str
    workload: str
    solver: str
    mode: str
    attempts: int
    n: int
    reached: int
    colliding: int
    verified: int
    first: int
    median_ms: float
    p95_ms: float
    mean_attempts: float


def sample_workload(
    chain: Chain, checker: CollisionChecker, count: int, seed: int, near: bool
) -> tuple[np.ndarray, int]:
    """Targets ``(count, 3)`` and the number of draws it took (see the module docstring)."""
    rng = np.random.default_rng(seed)
    margin = checker.model.margin
    kept: list[np.ndarray] = []
    draws = 0
    while len(kept) < count:
        q = chain.random_configurations(1, rng)[0]
        draws += 1
        clearance = checker.check(q)
        if clearance.in_collision:
            continue
        if near and not NEAR[0] <= clearance.obstacle_clearance_m - margin <= NEAR[1]:
            continue
        kept.append(q)
        if draws > 10_000 * count:
            raise SystemExit(f"too few acceptable configurations ({len(kept)} of {draws})")
    return chain.fk_batch(np.array(kept))[:, :3, 3].copy(), draws


def run_row(
    chain: Chain, checker: CollisionChecker, name: str, aware: bool, targets: np.ndarray,
    attempts: int, labels: tuple[str, str],
) -> Row:  # fmt: skip
    """Solve every target with one solver set-up and re-check every answer."""
    solver = create_solver(name, chain, collision=checker if aware else None)
    tries = attempts if aware else 1
    options = SolveOptions(attempts=tries)
    for t in targets[:WARM_UP]:
        solver.solve(t, options=options)
    times, used = [], []
    reached = colliding = verified = first = 0
    for t in targets:
        t0 = time.perf_counter()
        res = solver.solve(t, options=options)
        times.append(time.perf_counter() - t0)
        used.append(res.attempts)
        ok = float(np.linalg.norm(chain.fk_position(res.q) - t)) <= 1e-3 and chain.within_limits(
            res.q, slack=1e-9
        )
        if not ok:
            continue
        reached += 1
        if checker.check(res.q).in_collision:
            colliding += 1
            continue
        verified += 1
        first += res.attempts == 1
    ms = np.array(times) * 1e3
    return Row(
        scene=labels[0], workload=labels[1], solver=name, mode="aware" if aware else "unaware",
        attempts=tries, n=len(targets), reached=reached, colliding=colliding, verified=verified,
        first=first, median_ms=float(np.median(ms)), p95_ms=float(np.percentile(ms, 95)),
        mean_attempts=float(np.mean(used)),
    )  # fmt: skip


def random_obstacles(rng: np.random.Generator, count: int) -> list[dict]:
    """``count`` primitives centred in the right arm's workspace (base_link frame)."""
    out = []
    for i in range(count):
        xyz = [float(rng.uniform(0.9, 1.8)), float(rng.uniform(-0.9, 0.4)),
               float(rng.uniform(0.1, 1.5))]  # fmt: skip
        rpy = [float(v) for v in rng.uniform(-np.pi, np.pi, 3)]
        kind = ("box", "cylinder", "sphere")[int(rng.integers(3))]
        if kind == "box":
            size = [float(v) for v in rng.uniform(0.1, 0.5, 3)]
            out.append({"name": f"box{i}", "type": kind, "size": size, "xyz": xyz, "rpy": rpy})
        elif kind == "cylinder":
            out.append({"name": f"cyl{i}", "type": kind, "radius": float(rng.uniform(0.04, 0.15)),
                        "length": float(rng.uniform(0.3, 1.5)), "xyz": xyz, "rpy": rpy})  # fmt: skip
        else:
            out.append({"name": f"ball{i}", "type": kind, "radius": float(rng.uniform(0.08, 0.25)),
                        "xyz": xyz})  # fmt: skip
    return out


def random_checker(robot: RobotModel, chain: Chain, seed: int) -> tuple[CollisionChecker, list]:
    """A checker on 4 random obstacles that leave the chassis and the held arm clear."""
    rng = np.random.default_rng(seed)
    while True:
        obstacles = random_obstacles(rng, 4)
        scene = parse_scene(
            {"frame": "base_link", "margin": 0.02, "obstacles": obstacles}, f"random-{seed}"
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", StaticCollisionWarning)
            checker = CollisionChecker(CollisionModel(robot, scene, bundled_srdf()), chain)
        if not checker.static_collisions:
            return checker, obstacles


def scene_rows(
    chain: Chain, checker: CollisionChecker, label: str, sizes: tuple[int, int], args: argparse.Namespace
) -> list[Row]:  # fmt: skip
    rows = []
    for workload, count, seed, near in (
        ("A", sizes[0], args.seed, False),
        ("B", sizes[1], args.seed + 1000, True),
    ):
        targets, draws = sample_workload(chain, checker, count, seed, near)
        print(f"# {label} {workload}: {count} targets from {draws} draws "
              f"({count / draws:.1%} accepted)", flush=True)  # fmt: skip
        for name in args.solvers.split(","):
            for aware in (False, True):
                row = run_row(
                    chain, checker, name, aware, targets, args.attempts, (label, workload)
                )
                rows.append(row)
                print(f"#   {name} {row.mode}: verified {row.verified}/{row.n}, "
                      f"median {row.median_ms:.3f} ms", flush=True)  # fmt: skip
    return rows


def cpu_times() -> dict[int, tuple[str, float]]:
    """CPU seconds (user + system) of every process readable in /proc, by pid."""
    tick = os.sysconf("SC_CLK_TCK")
    out = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat", encoding="utf-8") as fh:
                text = fh.read()
        except OSError:
            continue
        name = text[text.index("(") + 1 : text.rindex(")")]
        fields = text[text.rindex(")") + 2 :].split()
        out[int(entry)] = (name, (int(fields[11]) + int(fields[12])) / tick)
    return out


def others(before: dict, after: dict, wall: float) -> list[tuple[str, float]]:
    """CPU seconds used by other processes during the run, summed by command name."""
    me = os.getpid()
    used: dict[str, float] = {}
    for pid, (name, cpu) in after.items():
        if pid == me:
            continue
        delta = cpu - before.get(pid, (name, 0.0))[1]
        if delta > 0.01 * wall:
            used[name] = used.get(name, 0.0) + delta
    return sorted(used.items(), key=lambda kv: -kv[1])


def print_table(rows: list[Row]) -> None:
    print("| scene | work | solver | checker | att | reached | colliding of reached | "
          "verified free | free at 1st | median ms | p95 ms | mean att |")  # fmt: skip
    print("|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        share = r.colliding / r.reached if r.reached else float("nan")
        print(f"| {r.scene} | {r.workload} | {r.solver} | {r.mode} | {r.attempts} | "
              f"{r.reached}/{r.n} | {r.colliding} ({share:.1%}) | "
              f"{r.verified / r.n:.1%} | {r.first / r.n:.1%} | {r.median_ms:.3f} | "
              f"{r.p95_ms:.3f} | {r.mean_attempts:.2f} |")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--n-a", type=int, default=1000)
    parser.add_argument("--n-b", type=int, default=500)
    parser.add_argument("--random-n", type=int, default=200)
    parser.add_argument("--random-scenes", default="1,2,3", help="seeds; empty for none")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--attempts", type=int, default=20)
    parser.add_argument("--solvers", default=",".join(SOLVERS))
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    load_before, cpu_before, t0 = os.getloadavg(), cpu_times(), time.perf_counter()
    robot = RobotModel.load()
    chain = robot.chain("right_base", "right_tool0")
    checker = CollisionChecker(CollisionModel(robot, load_scene(SCENE), bundled_srdf()), chain)
    rows = scene_rows(chain, checker, "example", (args.n_a, args.n_b), args)
    scenes = {}
    for seed in [int(s) for s in args.random_scenes.split(",") if s.strip()]:
        random, obstacles = random_checker(robot, chain, seed)
        scenes[f"random-{seed}"] = obstacles
        print(f"# random-{seed}: {json.dumps(obstacles)}")
        rows += scene_rows(chain, random, f"random-{seed}", (args.random_n, args.random_n), args)
    wall = time.perf_counter() - t0
    load_after, busy = os.getloadavg(), others(cpu_before, cpu_times(), wall)
    print_table(rows)
    env = environment_info()
    env.update(loadavg_start=[round(x, 2) for x in load_before],
               loadavg_end=[round(x, 2) for x in load_after], wall_s=round(wall, 1),
               own_cpu_s=round(time.process_time(), 1),
               other_processes_cpu_s={k: round(v, 1) for k, v in busy[:10]})  # fmt: skip
    print(json.dumps(env, indent=1))
    print("command: python " + " ".join(sys.argv))
    if args.json:
        out = {"environment": env, "rows": [asdict(r) for r in rows], "random_scenes": scenes}
        args.json.write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
