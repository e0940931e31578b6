"""The peers section of ``benchmarks/speed.py``: other IK libraries beside ``lm`` and ``state-space:tuned``.

Robots (``benchmarks/peers.py``'s :func:`make_robot`): A = HydroLek right arm, position;
B = Panda, full pose; C = UR5 (joint-limited, example-robot-data), full pose. Targets
``sample_targets(chain, n, seed=0)``, every solve from mid-range of the limits.

Every library stops at the same tolerance, 0.1 mm (pose: and 1e-4 rad), and uses random
restarts where it offers them; success is re-checked here with Pinocchio FK at 1 mm /
1e-3 rad and the joint limits, whatever the library says. Each library is timed from
outside around one API call whose input is already in its own type; ``repeats`` passes
interleave the libraries target by target block, and a target's time is the median over
the passes (ikpy: one pass on its first ``ikpy_n`` targets).

Rows: hydrolek-ik ``lm`` with restarts (``attempts=100``) and with one start,
``state-space:tuned`` (robot A, the only chain with that preset; ours, a gain-scheduled
B table) with restarts, hydrolek-ik's ``mink`` wrapper (one start); Robotics Toolbox
``ik_LM`` with restarts (``slimit`` 100) and one start, ``tol`` 5e-9 on its residual
``0.5 |e|^2`` (so |e| <= 0.1 mm); pink (<= 200 steps); ikpy (scipy ``least_squares``, its
own defaults); IK-Geo (analytic, robot C: the UR5's family, three parallel and two
intersecting axes; all branches,
the nearest to mid-range within the limits, the selection inside the clock); TRAC-IK
(``tracikpy``, its defaults and 5 ms timeout; reported as unavailable when it does not
import: it has no wheel on PyPI).
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from peers import (
    FK_TOL,
    PeerUnavailable,
    Plan,
    Robot,
    fk_check,
    ikpy_plans,
    make_robot,
    pink_plans,
    recheck,
    rtb_plans,
    version,
)

from hydrolek_ik import SolveOptions, create_solver
from hydrolek_ik.targets import Target

STOP_POS = 1e-4  # m: every library's stopping tolerance
STOP_ROT = 1e-4  # rad
RTB_STOP = 0.5 * STOP_POS**2  # ik_LM's tol is on 0.5 |e|^2
ROBOTS = {"A": "HydroLek right, position", "B": "Panda, full pose", "C": "UR5, full pose"}


def hydrolek_plans(robot: Robot) -> list[Plan]:
    """lm (restarts and one start), state-space:tuned (A only), hydrolek-ik's mink."""
    ver = f"hydrolek-ik {version('hydrolek-ik')}"
    stop = SolveOptions(position_tolerance=STOP_POS, orientation_tolerance=STOP_ROT)
    restarts = dataclasses.replace(stop, attempts=100)
    rows: list[tuple[str, str | None, str, SolveOptions, str]] = [
        ("lm", None, "lm, restarts (attempts=100)", restarts, "limit-aware; restarts uniform within limits"),
        ("lm", None, "lm, one start", stop, "limit-aware (blocked joints dropped)"),
    ]  # fmt: skip
    if robot.key == "A":
        rows.append((
            "state-space", "tuned", "state-space:tuned (ours: gain-scheduled B, secant-corrected), restarts (attempts=100)",
            restarts, "clamped to limits each step",
        ))  # fmt: skip
    rows.append(
        ("mink", None, "mink (hydrolek-ik wrapper), one start", stop, "mink ConfigurationLimit")
    )
    plans = []
    for name, preset, mode, opts, limits in rows:
        solver = create_solver(name, robot.chain, preset=preset)
        internal: list[float] = []

        def solve(
            t: Target, solver=solver, opts=opts, internal=internal
        ) -> tuple[np.ndarray, bool]:
            res = solver.solve(t, options=opts)
            internal.append(res.time_s)
            return res.q, res.success

        plans.append(Plan(ver, mode, lambda m, t: t, solve, limits, internal=internal))
    return plans


def ikgeo_plans(robot: Robot) -> list[Plan]:
    """IK-Geo's solver for the UR family, built from the chain's zero-configuration geometry."""
    if robot.key != "C":
        raise PeerUnavailable("no IK-Geo family for this chain here (only the UR5 is set up)")
    try:
        import ik_geo
    except ImportError as exc:
        raise PeerUnavailable(f"not importable ({exc})") from exc
    chain = robot.chain
    zero = np.zeros(chain.n)
    if not chain.within_limits(zero):
        raise PeerUnavailable("the zero configuration is outside the limits")
    g = chain.geometry
    # Joint frames at q = 0 by composing the placements (all revolute on the UR5).
    frame = np.eye(4)
    origins, axes = [], []
    for i in range(chain.n):
        frame = frame @ g.placements[i]
        origins.append(frame[:3, 3].copy())
        axes.append(frame[:3, :3] @ g.axes[i])
    tip0 = chain.fk(zero)
    h = np.array(axes)
    p = np.array(
        [
            origins[0],
            *(origins[i + 1] - origins[i] for i in range(chain.n - 1)),
            tip0[:3, 3] - origins[-1],
        ]
    )
    # Axes 2-4 parallel, axes 5 and 6 intersecting (the UR family). IK-Geo's rotations
    # are lists of columns: transposed on the way in and out.
    geo = ik_geo.Robot.three_parallel_two_intersecting(h, p)
    r_tool = tip0[:3, :3]  # IK-Geo's tool has identity rotation at q = 0

    def geo_fk(q: np.ndarray) -> np.ndarray:
        rot, pos = geo.forward_kinematics(q)
        out = np.eye(4)
        out[:3, :3] = np.asarray(rot).T @ r_tool
        out[:3, 3] = pos
        return out

    err = fk_check(robot, geo_fk, np.eye(4))
    if err > 1e-9:
        raise PeerUnavailable(f"FK differs from Pinocchio's by {err:.3g}: comparison invalid")
    lower, upper, mid = chain.lower, chain.upper, chain.mid_configuration
    rt = r_tool.T.copy()

    def prepare(m: np.ndarray, _t: Target) -> tuple[np.ndarray, np.ndarray]:
        return np.ascontiguousarray((m[:3, :3] @ rt).T), m[:3, 3].copy()

    def solve(x: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, bool]:
        exact = [q for q, least_squares in geo.get_ik(x[0], x[1]) if not least_squares]
        if exact:
            qs = np.array(exact)
            inside = np.flatnonzero(np.all((qs >= lower) & (qs <= upper), axis=1))
            if inside.size:
                d = np.sum((qs[inside] - mid) ** 2, axis=1)
                return qs[inside[int(np.argmin(d))]], True
        return np.full(chain.n, np.nan), False

    return [
        Plan(
            f"ik-geo {version('ik-geo')}",
            "analytic (three parallel, two intersecting axes), all branches, nearest to mid-range within limits",
            prepare,
            solve,
            "branches outside the limits dropped",
        )
    ]


def tracik_plans(robot: Robot) -> list[Plan]:
    """TRAC-IK through ``tracikpy`` (no wheel on PyPI: built from source, benchmarks/README.md).

    Its defaults (``Speed``, epsilon 1e-5, a 5 ms timeout within which it restarts on its
    own), seeded at the mid-range; the stopping tolerance as per-axis bounds on its twist
    error, ``STOP_POS / sqrt(3)`` per axis (and ``STOP_ROT / sqrt(3)`` for poses; free
    rotation for position targets), so that what it accepts is within the tolerance.
    """
    try:
        from tracikpy import TracIKSolver
    except ImportError as exc:
        raise PeerUnavailable(
            f"not importable ({exc}); it has no wheel on PyPI: benchmarks/README.md builds it"
        ) from exc
    chain = robot.chain
    solver = TracIKSolver(str(robot.urdf), robot.base, robot.tip)
    if list(solver.joint_names) != list(chain.joint_names):
        raise PeerUnavailable(f"its joints {solver.joint_names} are not the chain's")
    err = fk_check(robot, lambda q: np.asarray(solver.fk(q)), np.eye(4))
    if err > FK_TOL:
        raise PeerUnavailable(f"FK differs from Pinocchio's by {err:.3g}: comparison invalid")
    b = STOP_POS / np.sqrt(3.0)
    r = STOP_ROT / np.sqrt(3.0) if robot.pose else np.inf
    mid = chain.mid_configuration.copy()

    def solve(m: np.ndarray) -> tuple[np.ndarray, bool]:
        q = solver.ik(m, qinit=mid, bx=b, by=b, bz=b, brx=r, bry=r, brz=r)
        return (np.full(chain.n, np.nan), False) if q is None else (np.asarray(q), True)

    return [
        Plan(
            f"TRAC-IK (tracikpy {version('tracikpy')})",
            "Speed, 5 ms timeout (restarts inside), seed mid-range",
            lambda m, _t: m,
            solve,
            "URDF limits (answers may overshoot a limit by ~1e-7 rad)",
        )
    ]


BUILDERS: dict[str, Callable[[Robot, int], list[Plan]]] = {
    "rtb": lambda robot, _n: rtb_plans(robot, tol=RTB_STOP),
    "pink": lambda robot, _n: pink_plans(robot, STOP_POS, STOP_ROT),
    "ikpy": lambda robot, n: ikpy_plans(robot, n),
    "ikgeo": lambda robot, _n: ikgeo_plans(robot),
    "tracik": lambda robot, _n: tracik_plans(robot),
}


def run_robot(
    key: str, n: int, repeats: int, peers: list[str], ikpy_n: int, say: Callable[[str], None]
) -> tuple[list[dict[str, Any]], list[dict[str, str]]]:
    """All rows of one robot: interleaved passes, per-target medians, Pinocchio re-check."""
    logging.getLogger().setLevel(logging.ERROR)  # ikpy warns on every answer at a limit
    robot = make_robot(key, n)
    plans = hydrolek_plans(robot)
    skipped = []
    for peer in peers:
        try:
            plans += BUILDERS[peer](robot, ikpy_n)
        except PeerUnavailable as exc:
            skipped.append({"robot": robot.label, "peer": peer, "reason": str(exc)})
            say(f"  {peer} skipped on {robot.label}: {exc}")
    count = len(robot.targets)
    inputs, counts = [], []
    for plan in plans:
        m = count if plan.subsample is None else min(plan.subsample, count)
        for k in range(len(robot.warm)):  # warm-up on other targets, untimed
            plan.solve(plan.prepare(robot.warm_mats[k], robot.warm[k]))
        inputs.append([plan.prepare(robot.mats[i], robot.targets[i]) for i in range(m)])
        counts.append(m)
        if plan.internal is not None:
            plan.internal.clear()
    times = [np.full((repeats, m), np.nan) for m in counts]
    answers = [np.full((m, robot.chain.n), np.nan) for m in counts]
    reported: list[list[bool | None]] = [[None] * m for m in counts]
    errors = [0] * len(plans)
    clock = time.perf_counter
    block = 50  # targets per plan before switching to the next one (interleaving)
    for rep in range(repeats):
        for lo in range(0, count, block):
            for p, plan in enumerate(plans):
                if plan.subsample is not None and rep > 0:
                    continue  # ikpy: one pass
                for i in range(lo, min(lo + block, counts[p])):
                    t0 = clock()
                    try:
                        q, rep_ok = plan.solve(inputs[p][i])
                    except Exception:  # a peer raising counts as a failure
                        q, rep_ok = np.full(robot.chain.n, np.nan), False
                        errors[p] += rep == 0
                    times[p][rep, i] = clock() - t0
                    if rep == 0:
                        answers[p][i] = q
                        reported[p][i] = rep_ok
        say(f"  {robot.label}: pass {rep + 1}/{repeats} done")
    rows = []
    for p, plan in enumerate(plans):
        ok = recheck(robot, np.arange(counts[p]), answers[p])
        per_target = np.nanmedian(times[p], axis=0)
        rep_list = reported[p]
        rows.append({
            "robot": robot.label, "key": key, "library": plan.library, "mode": plan.mode,
            "joint_limits": plan.limits, "targets": counts[p], "successes": int(ok.sum()),
            "self_reported": None if any(r is None for r in rep_list) else int(sum(bool(r) for r in rep_list)),
            "exceptions": errors[p], "passes": 1 if plan.subsample is not None else repeats,
            "median_ms": float(np.median(per_target) * 1e3),
            "p95_ms": float(np.percentile(per_target, 95) * 1e3),
            "mean_ms": float(per_target.mean() * 1e3),
            "own_clock_median_ms": float(np.median(plan.internal) * 1e3) if plan.internal else None,
        })  # fmt: skip
    return rows, skipped


def main() -> None:
    """``python benchmarks/speed_peers.py``: this section alone, one line per row."""
    import argparse
    import os

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1000, help="targets per robot (1000)")
    parser.add_argument("--repeats", type=int, default=3, help="interleaved passes (3)")
    parser.add_argument("--peers", default="rtb,pink,ikpy,ikgeo,tracik")
    parser.add_argument("--ikpy-n", type=int, default=100, help="ikpy's targets (100)")
    args = parser.parse_args()
    print(f"# load average at start: {os.getloadavg()}")
    peers = [p for p in args.peers.split(",") if p]
    for key in ROBOTS:
        rows, skipped = run_robot(key, args.n, args.repeats, peers, args.ikpy_n, print)
        for r in rows:
            print(f"{r['robot']} | {r['library']} | {r['mode']} | {r['successes']}/{r['targets']}"
                  f" (self-reported {r['self_reported']}) | median {r['median_ms'] * 1e3:.1f} us"
                  f" | p95 {r['p95_ms'] * 1e3:.1f} us")  # fmt: skip
        for s in skipped:
            print(f"skipped: {s['peer']} on {s['robot']}: {s['reason']}")
    print(f"# load average at end: {os.getloadavg()}")


__all__ = ["FK_TOL", "ROBOTS", "run_robot"]

if __name__ == "__main__":
    main()
