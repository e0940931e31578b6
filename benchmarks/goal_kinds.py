"""Tool-axis and bounded-pose goals: ``lm`` (one start, restarts) beside mink and pink, all re-checked.

Workload (benchmarks/README.md, "Conventions", except where said here):

* Robots. *HydroLek cutter*: the bundled HydroLek URDF with a "cutter" frame fixed on
  ``right_tool0`` (offset 0.05 m along y and 0.12 m along z, turned 90 deg about x, as in
  ``tests/test_goal_kinds.py``), chain ``right_base -> cutter``, 6 joints: the tool's z
  axis is across the wrist roll, so a free spin is a real five-constraint problem.
  *Panda*: example-robot-data, ``panda_link0 -> panda_hand_tcp``, 7 joints (its tool z is
  the wrist's last axis).
* Goals. ``sample_targets(chain, --n, seed=0, orientation=True)`` (FK poses of uniform
  configurations), each rotation turned about its own z axis by an angle drawn uniformly
  in [-pi, pi) from ``default_rng(1000)``: ``R_turned = R Rz(angle)``. The turn keeps the
  position and the tool axis, so kinds (a) and (b) are always reachable:
  (a) ``axis``: ``Target.axis(p, z)``;
  (b) ``bounded``: ``Target.bounded(p, R_turned, [1e-3] * 5 + [inf])`` (spin free);
  (c) ``pose``: ``Target(p, R_turned)``, the same turned poses as full poses, mostly
  unreachable on the 6-joint cutter arm (HydroLek only).
  Warm-up goals: the same recipe from seed 1 (angles from ``default_rng(1001)``).
* Rows. ``lm`` one start from mid-range (``SolveOptions()``); ``lm`` restarting until
  solved (``SolveOptions(attempts=None, restart_budget=0.005)``: no new start after 5 ms);
  ``lm`` with 20 attempts. Peer: mink 1.3 (QP differential IK on MuJoCo, daqp), one start
  from mid-range: the MuJoCo model is the one hydrolek-ik's ``mink`` solver compiles from
  the same URDF (its ``mj_model``, ``qpos_index`` and ``base_in_world`` are reused; that
  solver solves axis and bounded goals too: the last row), a ``FrameTask`` on the tip site with
  position cost 1 and orientation cost ``[1, 1, 0]``: mink's frame error is the body twist
  ``log(T_tip^-1 T_goal)`` in the tip's *local* axes, so a zero third weight frees the spin
  about the tool z (full poses: ``[1, 1, 1]``). For axis goals mink gets a goal frame built
  from the direction alone. Each step: ``mink.solve_ik`` (``ConfigurationLimit`` gain
  0.95, damping 1e-9, task LM damping 1e-2, dt 1, as ``MinkParams``' defaults), the step
  scaled to at most 0.5 rad, ``mj_integratePos``, clipped to the limits. It stops when
  the goal's rule (below) holds on MuJoCo's tip pose ("claimed"), after 200 steps, after
  3 steps moving less than 1e-9 rad, or when the QP fails. Last row: hydrolek-ik's own
  ``mink`` solver, one start from mid-range (``SolveOptions()``): the same QP step and
  limits, for axis and bounded goals its goal task (the error in the target frame,
  per-axis costs, dead zones; ``hydrolek_ik.solvers.mink.goals``), stopping on the goal's
  rule on Pinocchio's FK. Peer: pink 4.4 (``pin-pink``, QP differential IK on Pinocchio,
  daqp), one start from mid-range, the loop of ``benchmarks/peers.py``'s ``pink_plans`` on
  the very Pinocchio model of the chain (``chain.model``: its world is the base frame, so
  the goal needs no conversion; its FK is checked against ``chain.fk`` first): a
  ``pink.tasks.FrameTask`` on the tip frame with position cost 1 and orientation cost
  ``[1, 1, 0]`` for axis and bounded goals (pink's frame error is the body twist
  ``log(T_tip^-1 T_goal)`` in the tip's *local* frame, so the zero frees the spin about the
  tool z), ``[1, 1, 1]`` for full poses; axis goals get the goal frame built from the
  direction alone, as for mink. Each step: ``pink.solve_ik`` (daqp, dt 1, damping 1e-6,
  ``pink.limits.ConfigurationLimit`` with pink's default gain 0.5, as in ``peers.py``;
  no step scaling), ``Configuration.integrate``, clipped to the limits. It stops when the
  goal's rule holds on pink's tip pose ("claimed"), or at mink's limits: after 200 steps,
  after 3 steps moving less than 1e-9 rad, or when the QP fails.
* Peer: TRAC-IK through ``tracikpy`` (no wheel on PyPI: built from its source against
  Debian's KDL, NLopt and urdfdom, see benchmarks/README.md; without it the script says
  so and prints no row for it), on the same URDF text and the chain's base and tip links,
  its defaults: ``solve_type="Speed"``, ``epsilon`` 1e-5 and a 5 ms ``timeout`` within
  which it restarts on its own; the seed is the mid-range. Its per-axis bounds are on the
  twist from the goal frame to the tip in the goal frame (the bounded rule below):
  bounded goals get their own bounds; axis goals (the goal frame built from the direction
  alone, as for mink) ``[1e-3/sqrt(3)] * 3`` m, ``[1e-3/sqrt(2)] * 2`` rad and a free
  ``rz``; full poses ``[1e-3/sqrt(3)] * 6``, so that what it accepts passes the rule. A
  returned answer is its claim.
* Success, re-checked here for every row whatever the solver claims: Pinocchio FK
  (``chain.fk``) of the answer (mink's ``qpos`` mapped to the chain's joint order by joint
  name), every joint within its limits (1e-9 slack), and the goal's rule: axis: position
  error <= 1 mm and angle between the tip's z axis and the direction <= 1e-3 rad;
  bounded: ``|e_i| <= b_i`` for the twist ``e = [R_t^T (p - p_t), log3(R_t^T R)]``; pose:
  position <= 1 mm and ``|log3(R_t R^T)|`` <= 1e-3 rad. A false claim is a claimed
  success that fails the re-check (``lm``'s ``Result.success``; mink's and pink's stop on
  the rule).
* Clock. ``time.perf_counter`` around one call per goal whose input is already in the
  library's type (``Target``; mink: the goal frame in MuJoCo's world as ``mink.SE3``;
  pink: the goal frame as ``pinocchio.SE3``);
  the re-check is outside the clock. The rows of one robot and goal kind are interleaved
  goal by goal: each goal is solved by every row in turn, in an order shuffled from goal
  to goal (``default_rng(2)``; a fixed rotation would put the same row after mink every
  time, and a solve right after a mink solve runs slower), after 5 warm-up solves per
  row (untimed; the first ``lm`` solve compiles the Numba kernels). Median and p95 per
  solve in microseconds, and the median over ``lm`` one start's on the same robot and
  goal kind. The load average is printed before and after. Nothing is asserted.

Usage::

    python benchmarks/goal_kinds.py [--n 500] [--lm-param NAME=VALUE ...]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import contextlib
import math
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import mink
import mujoco
import numpy as np
import pink
import pinocchio as pin
from pink.exceptions import NoSolutionFound as PinkNoSolution
from pink.limits import ConfigurationLimit as PinkConfigurationLimit
from pink.tasks import FrameTask as PinkFrameTask

from hydrolek_ik import RobotModel, SolveOptions, create_solver, load_chain, sample_targets
from hydrolek_ik.description import bundled_urdf
from hydrolek_ik.example_robots import EXAMPLE_ROBOTS, example_robot_urdf
from hydrolek_ik.model import Chain
from hydrolek_ik.solvers.mink import MinkParams
from hydrolek_ik.solvers.mink.solver import TIP_SITE
from hydrolek_ik.targets import Target

POS_TOL = 1e-3  # m
ROT_TOL = 1e-3  # rad
LIMIT_SLACK = 1e-9
SPIN_FREE = np.array([1e-3] * 5 + [np.inf])
WARMUP = 5
MINK_STEPS = 200
MINK_STILL = 1e-9  # rad: a step moving less than this is "still"
MINK_STILL_STEPS = 3
PINK_DAMPING = 1e-6  # solve_ik's Tikhonov damping, as in benchmarks/peers.py
PINK_DT = 1.0
FK_TOL = 1e-9  # pink's FK against Pinocchio's chain.fk before timing

#: A tool mounted across the flange: z axis at 90 deg to the wrist roll.
CUTTER = """<link name="cutter"/>
<joint name="cutter_mount" type="fixed"><parent link="right_tool0"/><child link="cutter"/>
<origin xyz="0 0.05 0.12" rpy="1.5707963267948966 0 0"/></joint>
</robot>"""

LM_ROWS = {
    "lm, one start": SolveOptions(),
    "lm, restart until solved (5 ms budget)": SolveOptions(attempts=None, restart_budget=0.005),
    "lm, 20 attempts": SolveOptions(attempts=20),
}
BASELINE = "lm, one start"
#: ``--lm-param`` overrides of ``LMParams`` for every ``lm`` row (none by default).
LM_PARAMS: dict[str, float] = {}
MINK_ROW = f"mink {metadata.version('mink')}, one start"
TRACIK_ROW = "TRAC-IK (tracikpy), 5 ms, seed mid-range"
#: TRAC-IK's bounds per goal kind (bounded goals bring their own): within them, the rule holds.
TRACIK_BOUNDS = {
    "axis": np.array([1e-3 / math.sqrt(3)] * 3 + [1e-3 / math.sqrt(2)] * 2 + [np.inf]),
    "pose": np.full(6, 1e-3 / math.sqrt(3)),
}
OUR_MINK_ROW = "hydrolek-ik mink (goal task), one start"
PINK_ROW = f"pink {metadata.version('pin-pink')}, one start"


@dataclass
class Arm:
    label: str
    chain: Chain
    urdf: str  # the URDF text the chain was loaded from (TRAC-IK parses it itself)
    kinds: tuple[str, ...]
    goals: dict[str, list[Target]]  # timed goals per kind
    warm: dict[str, list[Target]]  # warm-up goals per kind


# ---------------------------------------------------------------------------- goals


def turned_poses(chain: Chain, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """FK poses of uniform configurations, each turned about its own z by a random angle."""
    poses = sample_targets(chain, n, seed=seed, orientation=True)
    angles = np.random.default_rng(1000 + seed).uniform(-np.pi, np.pi, n)
    turns = np.array([pin.exp3(np.array([0.0, 0.0, a])) for a in angles])
    return poses.positions, np.einsum("nij,njk->nik", poses.rotations, turns)


def make_goals(positions: np.ndarray, rotations: np.ndarray, kind: str) -> list[Target]:
    if kind == "axis":
        return [Target.axis(p, r[:, 2]) for p, r in zip(positions, rotations, strict=True)]
    if kind == "bounded":
        pairs = zip(positions, rotations, strict=True)
        return [Target.bounded(p, r, SPIN_FREE) for p, r in pairs]
    return [Target(p, r) for p, r in zip(positions, rotations, strict=True)]


def make_arm(label: str, loaded: tuple[Chain, str], kinds: tuple[str, ...], n: int) -> Arm:
    chain, urdf = loaded
    timed, warm = turned_poses(chain, n, 0), turned_poses(chain, WARMUP, 1)
    goals = {k: make_goals(*timed, k) for k in kinds}
    return Arm(label, chain, urdf, kinds, goals, {k: make_goals(*warm, k) for k in kinds})


def cutter_chain() -> tuple[Chain, str]:
    xml = bundled_urdf().read_text().replace("</robot>", CUTTER)
    return RobotModel(xml, "cutter.urdf").chain("right_base", "cutter"), xml


def panda_chain() -> tuple[Chain, str]:
    panda = EXAMPLE_ROBOTS["panda"]
    path = example_robot_urdf("panda")
    return load_chain(path, panda.base, panda.tip), Path(path).read_text()


# ---------------------------------------------------------------------------- the rule


def reached(goal: Target, pose: np.ndarray) -> bool:
    """The goal's own rule on a tip pose ``(4, 4)`` in the goal's frame (docs/goals.md)."""
    p, r = pose[:3, 3], pose[:3, :3]
    if goal.kind == "bounded":
        r_t = goal.rotation
        twist = np.concatenate([r_t.T @ (p - goal.position), pin.log3(r_t.T @ r)])
        return bool(np.all(np.abs(twist) <= goal.bounds))
    if np.linalg.norm(p - goal.position) > POS_TOL:
        return False
    if goal.kind == "axis":
        z, d = r[:, 2], goal.direction
        return math.atan2(np.linalg.norm(np.cross(z, d)), float(z @ d)) <= ROT_TOL
    return float(np.linalg.norm(pin.log3(goal.rotation @ r.T))) <= ROT_TOL


def rechecked(chain: Chain, goal: Target, q: np.ndarray) -> bool:
    """Independent success: finite, within the limits, and the rule on Pinocchio's FK."""
    if not np.all(np.isfinite(q)) or not chain.within_limits(q, LIMIT_SLACK):
        return False
    return reached(goal, chain.fk(q))


# ---------------------------------------------------------------------------- solvers

Solve = Callable[[Any], tuple[np.ndarray, bool, int]]  # input -> (q, claimed, starts)


def lm_solve(chain: Chain, options: SolveOptions) -> tuple[Callable[[Target], Any], Solve]:
    solver = create_solver("lm", chain, **LM_PARAMS)

    def solve(goal: Target) -> tuple[np.ndarray, bool, int]:
        result = solver.solve(goal, options=options)
        return result.q, result.success, result.attempts

    return (lambda goal: goal), solve


def our_mink_solve(chain: Chain) -> tuple[Callable[[Target], Any], Solve]:
    """hydrolek-ik's ``mink`` solver (its goal task for axis and bounded goals), one start."""
    solver = create_solver("mink", chain)

    def solve(goal: Target) -> tuple[np.ndarray, bool, int]:
        result = solver.solve(goal)
        return result.q, result.success, result.attempts

    return (lambda goal: goal), solve


def frame_with_z(direction: np.ndarray) -> np.ndarray:
    """A rotation whose z column is ``direction`` (unit); its spin is arbitrary."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(direction[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, direction)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(direction, x), direction])


def goal_in_world(goal: Target, base_in_world: np.ndarray) -> Target:
    """The same goal expressed in MuJoCo's world frame (the rule is frame-invariant)."""
    rot, pos = base_in_world[:3, :3], base_in_world[:3, :3] @ goal.position + base_in_world[:3, 3]
    if goal.kind == "axis":
        return Target.axis(pos, rot @ goal.direction)
    if goal.kind == "bounded":
        return Target.bounded(pos, rot @ goal.rotation, goal.bounds)
    return Target(pos, rot @ goal.rotation)


class MinkPeer:
    """mink's ``solve_ik`` loop on the MuJoCo model of hydrolek-ik's ``mink`` solver."""

    def __init__(self, chain: Chain) -> None:
        wrapper = create_solver("mink", chain)  # compiles and self-checks the MuJoCo model
        self.model, self.index = wrapper.mj_model, wrapper.qpos_index
        self.base_in_world = wrapper.base_in_world
        self.p = MinkParams()
        self.lower, self.upper, self.mid = chain.lower, chain.upper, chain.mid_configuration
        self.qpos = self.model.qpos0.copy()
        self.conf = mink.Configuration(self.model, self.qpos)
        self.limits = [mink.ConfigurationLimit(self.model, gain=self.p.limit_gain)]
        w = self.p.orientation_cost
        free_spin = mink.FrameTask(TIP_SITE, "site", 1.0, [w, w, 0.0], lm_damping=self.p.lm_damping)
        full = mink.FrameTask(TIP_SITE, "site", 1.0, [w, w, w], lm_damping=self.p.lm_damping)
        self.tasks = {"axis": free_spin, "bounded": free_spin, "pose": full}

    def prepare(self, goal: Target) -> tuple[Target, Any]:
        """The goal in MuJoCo's world, and mink's target frame for it."""
        world = goal_in_world(goal, self.base_in_world)
        frame = np.eye(4)
        frame[:3, 3] = world.position
        frame[:3, :3] = frame_with_z(world.direction) if world.kind == "axis" else world.rotation
        return world, mink.SE3.from_matrix(frame)

    def _tip(self) -> np.ndarray:
        return self.conf.get_transform_frame_to_world(TIP_SITE, "site").as_matrix()

    def _step(self, task: Any) -> bool:
        """One QP step, integrated and clipped; False when the QP fails or nothing moves."""
        try:
            v = mink.solve_ik(self.conf, [task], self.p.dt, self.p.qp_solver,
                              damping=self.p.damping, limits=self.limits)  # fmt: skip
        except mink.NoSolutionFound:
            return False
        largest = float(np.abs(v).max()) * self.p.dt
        if largest > self.p.max_step:
            v *= self.p.max_step / largest
        before = self.qpos[self.index].copy()
        mujoco.mj_integratePos(self.model, self.qpos, v, self.p.dt)
        self.qpos[self.index] = np.clip(self.qpos[self.index], self.lower, self.upper)
        self.conf.update(self.qpos)
        return float(np.abs(self.qpos[self.index] - before).max()) >= MINK_STILL

    def solve(self, prepared: tuple[Target, Any]) -> tuple[np.ndarray, bool, int]:
        world, frame = prepared
        task = self.tasks[world.kind]
        task.set_target(frame)
        self.qpos[self.index] = self.mid
        self.conf.update(self.qpos)
        still = 0
        for _ in range(MINK_STEPS):
            if reached(world, self._tip()):
                return self.qpos[self.index].copy(), True, 1
            still = 0 if self._step(task) else still + 1
            if still >= MINK_STILL_STEPS:
                break
        return self.qpos[self.index].copy(), reached(world, self._tip()), 1


class PinkPeer:
    """pink's ``solve_ik`` loop on the chain's own Pinocchio model (its world is the base)."""

    def __init__(self, chain: Chain) -> None:
        model = chain.model
        self.tip, self.mid = chain.tip_frame, chain.mid_configuration.copy()
        self.lower, self.upper = chain.lower, chain.upper
        self.conf = pink.Configuration(model, model.createData(), self.mid.copy())
        rng = np.random.default_rng(123)
        configs = [self.mid, chain.lower, chain.upper, *chain.random_configurations(5, rng)]
        err = max(float(np.abs(self._fk(np.array(q)) - chain.fk(q)).max()) for q in configs)
        if err > FK_TOL:
            raise RuntimeError(f"pink's FK differs from Pinocchio's by {err:.3g}")
        self.limits = [PinkConfigurationLimit(model)]
        free_spin = PinkFrameTask(self.tip, position_cost=1.0, orientation_cost=[1.0, 1.0, 0.0])
        full = PinkFrameTask(self.tip, position_cost=1.0, orientation_cost=[1.0, 1.0, 1.0])
        self.tasks = {"axis": free_spin, "bounded": free_spin, "pose": full}

    def _fk(self, q: np.ndarray) -> np.ndarray:
        self.conf.update(q)
        return self._tip()

    def _tip(self) -> np.ndarray:
        return self.conf.get_transform_frame_to_world(self.tip).homogeneous

    def prepare(self, goal: Target) -> tuple[Target, pin.SE3]:
        """The goal (already in the model's world) and pink's target frame for it."""
        rot = frame_with_z(goal.direction) if goal.kind == "axis" else goal.rotation
        return goal, pin.SE3(np.array(rot, dtype=float), np.array(goal.position, dtype=float))

    def _step(self, task: Any) -> bool:
        """One QP step, integrated and clipped; False when the QP fails or nothing moves."""
        conf = self.conf
        try:
            v = pink.solve_ik(conf, [task], PINK_DT, solver="daqp", damping=PINK_DAMPING,
                              limits=self.limits, safety_break=False)  # fmt: skip
        except PinkNoSolution:
            return False
        before = conf.q
        q = np.clip(conf.integrate(v, PINK_DT), self.lower, self.upper)
        conf.update(q)
        return float(np.abs(q - before).max()) >= MINK_STILL

    def solve(self, prepared: tuple[Target, pin.SE3]) -> tuple[np.ndarray, bool, int]:
        goal, frame = prepared
        task = self.tasks[goal.kind]
        task.set_target(frame)
        self.conf.update(self.mid)
        still = 0
        for _ in range(MINK_STEPS):  # the same step limits as the mink row
            if reached(goal, self._tip()):
                return np.array(self.conf.q), True, 1
            still = 0 if self._step(task) else still + 1
            if still >= MINK_STILL_STEPS:
                break
        return np.array(self.conf.q), reached(goal, self._tip()), 1


class TracIKPeer:
    """TRAC-IK through ``tracikpy`` on the chain's URDF, base and tip links (its defaults)."""

    def __init__(self, chain: Chain, urdf: str) -> None:
        from tracikpy import TracIKSolver

        with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as handle:
            handle.write(urdf)
        try:
            self.solver = TracIKSolver(handle.name, chain.base_frame, chain.tip_frame)
        finally:
            os.unlink(handle.name)
        if list(self.solver.joint_names) != list(chain.joint_names):
            raise RuntimeError(f"TRAC-IK's joints {self.solver.joint_names} are not the chain's")
        self.mid = chain.mid_configuration.copy()
        rng = np.random.default_rng(123)
        for q in (self.mid, *chain.random_configurations(5, rng)):
            err = float(np.abs(self.solver.fk(q) - chain.fk(q)).max())
            if err > FK_TOL:
                raise RuntimeError(f"TRAC-IK's FK differs from Pinocchio's by {err:.3g}")

    def prepare(self, goal: Target) -> tuple[np.ndarray, np.ndarray]:
        """The goal frame as a homogeneous matrix and TRAC-IK's bounds for it."""
        pose = np.eye(4)
        pose[:3, :3] = frame_with_z(goal.direction) if goal.kind == "axis" else goal.rotation
        pose[:3, 3] = goal.position
        bounds = goal.bounds if goal.kind == "bounded" else TRACIK_BOUNDS[goal.kind]
        return pose, np.asarray(bounds, dtype=float)

    def solve(self, prepared: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, bool, int]:
        pose, b = prepared
        q = self.solver.ik(pose, qinit=self.mid, bx=b[0], by=b[1], bz=b[2], brx=b[3],
                           bry=b[4], brz=b[5])  # fmt: skip
        return (self.mid.copy(), False, 1) if q is None else (np.asarray(q, dtype=float), True, 1)


def tracik_peer(arm: Arm) -> TracIKPeer | None:
    """TRAC-IK for ``arm``, or None (with the reason printed) when it cannot run here."""
    try:
        return TracIKPeer(arm.chain, arm.urdf)
    except ImportError as exc:
        print(f"not measured: TRAC-IK (tracikpy does not import: {exc}; it has no wheel on"
              " PyPI, benchmarks/README.md says how to build it)")  # fmt: skip
        return None


# ---------------------------------------------------------------------------- runner


Plan = tuple[str, Callable[[Target], Any], Solve]  # row name, input conversion, solve


def timed_solves(arm: Arm, kind: str, plans: list[Plan]) -> list[list[tuple]]:
    """Every plan's (q, claimed, starts, seconds) per goal, the plans interleaved goal by goal.

    Each goal is solved by every plan in turn, in an order shuffled from goal to goal, so
    that the rows of one robot and goal kind see the same machine and the same neighbours.
    """
    for _, prepare, solve in plans:  # warm-up, untimed
        for goal in arm.warm[kind]:
            solve(prepare(goal))
    inputs = [[prepare(g) for g in arm.goals[kind]] for _, prepare, _ in plans]
    out: list[list[tuple]] = [[] for _ in plans]
    clock = time.perf_counter
    rng = np.random.default_rng(2)
    for k in range(len(arm.goals[kind])):
        for j in rng.permutation(len(plans)):
            t0 = clock()
            q, claimed, starts = plans[j][2](inputs[j][k])
            out[j].append((q, claimed, starts, clock() - t0))
    return out


def summary(arm: Arm, kind: str, answers: list[tuple]) -> dict:
    goals = arm.goals[kind]
    ok = [rechecked(arm.chain, g, a[0]) for g, a in zip(goals, answers, strict=True)]
    times = np.array([a[3] for a in answers])
    false = [(g, a[0]) for g, a, o in zip(goals, answers, ok, strict=True) if a[1] and not o]
    chain = arm.chain
    return {
        "solved": int(sum(ok)),
        "n": len(goals),
        "false_claims": len(false),
        # False claims that pass once clipped to the limits, and how far beyond one they were.
        "clip_passes": sum(
            rechecked(chain, g, np.clip(q, chain.lower, chain.upper)) for g, q in false
        ),
        "beyond_limit": max(
            (float(max(np.max(chain.lower - q), np.max(q - chain.upper))) for _, q in false),
            default=0.0,
        ),
        "starts": float(np.mean([a[2] for a in answers])),
        "median_us": float(np.median(times) * 1e6),
        "p95_us": float(np.percentile(times, 95) * 1e6),
    }


def arm_rows(arm: Arm) -> list[dict]:
    peer = MinkPeer(arm.chain)
    plans: list[Plan] = [(name, *lm_solve(arm.chain, opts)) for name, opts in LM_ROWS.items()]
    pink_peer = PinkPeer(arm.chain)
    plans.append((MINK_ROW, peer.prepare, peer.solve))
    plans.append((PINK_ROW, pink_peer.prepare, pink_peer.solve))
    plans.append((OUR_MINK_ROW, *our_mink_solve(arm.chain)))
    tracik = tracik_peer(arm)
    if tracik is not None:
        plans.append((TRACIK_ROW, tracik.prepare, tracik.solve))
    rows = []
    for kind in arm.kinds:
        t0 = time.perf_counter()
        for (name, _, _), answers in zip(plans, timed_solves(arm, kind, plans), strict=True):
            rows.append({"robot": arm.label, "kind": kind, "solver": name}
                        | summary(arm, kind, answers))  # fmt: skip
        solved = ", ".join(f"{r['solved']}" for r in rows[-len(plans) :])
        print(f"# {arm.label} {kind}: solved {solved} of {len(arm.goals[kind])}"
              f" ({time.perf_counter() - t0:.1f} s, load {load()})", flush=True)  # fmt: skip
    return rows


def add_ratios(rows: list[dict]) -> None:
    base = {(r["robot"], r["kind"]): r["median_us"] for r in rows if r["solver"] == BASELINE}
    for r in rows:
        r["ratio"] = r["median_us"] / base[(r["robot"], r["kind"])]


def print_table(rows: list[dict]) -> None:
    head = ["robot", "goal kind", "solver", "solved", "false claims", "mean starts"]
    head += ["median us", "p95 us", "x lm one start"]
    body = [
        [r["robot"], r["kind"], r["solver"], f"{r['solved']}/{r['n']}", str(r["false_claims"]),
         f"{r['starts']:.2f}", f"{r['median_us']:.0f}", f"{r['p95_us']:.0f}", f"{r['ratio']:.2f}"]
        for r in rows
    ]  # fmt: skip
    widths = [max(len(x) for x in col) for col in zip(head, *body, strict=True)]
    print("| " + " | ".join(h.ljust(w) for h, w in zip(head, widths, strict=True)) + " |")
    print("|" + "|".join("-" * (w + 2) for w in widths) + "|")
    for b in body:
        print("| " + " | ".join(x.ljust(w) for x, w in zip(b, widths, strict=True)) + " |")


def load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def versions() -> str:
    dists = ("hydrolek-ik", "pin", "mink", "pin-pink", "mujoco", "daqp", "numba", "numpy")
    found = [f"{d} {metadata.version(d)}" for d in dists]
    with contextlib.suppress(metadata.PackageNotFoundError):
        found.append(f"tracikpy {metadata.version('tracikpy')}")
    return ", ".join(found)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=500, help="goals per robot and kind (500)")
    parser.add_argument(
        "--lm-param", nargs="*", default=[], metavar="NAME=VALUE", help="lm parameter overrides"
    )
    args = parser.parse_args()
    if args.n < 1:
        parser.error("--n must be >= 1")
    for item in args.lm_param:  # e.g. escape=0 attempt_iterations=60: lm before the escape
        name, value = item.split("=", 1)
        LM_PARAMS[name] = int(value) if value.lstrip("-").isdigit() else float(value)
    print(f"# load average at start: {load()}; {versions()}", flush=True)
    t_start = time.perf_counter()
    arms = [
        make_arm("HydroLek cutter", cutter_chain(), ("axis", "bounded", "pose"), args.n),
        make_arm("Panda", panda_chain(), ("axis", "bounded"), args.n),
    ]
    rows = [row for arm in arms for row in arm_rows(arm)]
    add_ratios(rows)
    print()
    print_table(rows)
    print()
    print("solved = re-checked with Pinocchio FK of the answer: joints within the limits and the"
          " goal's rule (axis: <= 1 mm, axis angle <= 1e-3 rad; bounded: |twist_i| <= b_i,"
          " b = [1e-3]*5 + [inf]; pose: <= 1 mm, <= 1e-3 rad). Times: outer clock per solve.")  # fmt: skip
    for r in rows:
        if r["false_claims"]:
            print(f"{r['robot']}, {r['kind']}, {r['solver']}: {r['false_claims']} false claims,"
                  f" {r['clip_passes']} of them pass once clipped to the joint limits (at most"
                  f" {r['beyond_limit']:.2g} rad beyond a limit)")  # fmt: skip
    if LM_PARAMS:
        print(f"lm parameters: {LM_PARAMS}")
    print(f"# load average at end: {load()}; wall {time.perf_counter() - t_start:.0f} s;"
          f" command: {' '.join(sys.argv)}")  # fmt: skip


if __name__ == "__main__":
    main()
