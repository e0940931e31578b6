"""Compiling every Numba kernel ahead of use: at install time, or by ``hydrolek-ik precompile``.

Numba compiles a kernel on its first call and caches the machine code next to its source
(``__pycache__``, keyed by the source's content, the Numba and Python versions and the
CPU). :func:`precompile` makes those first calls now, for every kernel a command can call:

* every compiled solver (``lm``, the Jacobian baselines, ``ik-pid``, ``state-space``) with
  each of its presets, one solve and one batch;
* ``lm``'s tracking loop, for position and pose paths;
* the collision broadphase (one self-collision check and its constraint rows).

The jobs run in worker processes (spawned: nothing of the caller is shared), one job per
solver (its presets share its kernels), the longest first. The package's build hook (``hatch_build.py``) runs ``python -m
hydrolek_ik.solvers.precompile`` while ``pip install`` builds the package and ships the
cache in the wheel, so a first run loads the kernels in milliseconds on the machine that
installed it. On another CPU, or another Numba, the cache does not match and the kernels
compile at first use, as without it.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import sys
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass

import numpy as np

from hydrolek_ik.collision import CollisionChecker, CollisionModel, bundled_srdf
from hydrolek_ik.model import Chain, RobotModel, load_chain
from hydrolek_ik.solvers.base import SolveOptions
from hydrolek_ik.solvers.compiled import CompiledSolver
from hydrolek_ik.solvers.registry import create_solver, get_solver_class, solver_names
from hydrolek_ik.targets import TargetSet


@dataclass(frozen=True)
class Job:
    """One share of the work: a solver with its presets (``kind="solver"``; the presets
    share the solver's kernels, so one process loads them all), ``lm``'s tracking loop
    (``"track"``) or the collision broadphase (``"collision"``)."""

    kind: str
    name: str = ""
    presets: tuple[str, ...] = ()

    @property
    def label(self) -> str:
        return self.name if self.kind == "solver" else self.kind


def jobs() -> list[Job]:
    """Every kernel a command can call, as jobs for the bundled arm (the kernels' types do
    not depend on the chain), the longest compiles first."""
    chain = load_chain()
    out: list[Job] = [Job("track")]
    for name in solver_names():
        if not issubclass(get_solver_class(name), CompiledSolver):
            continue
        presets = tuple(create_solver(name, chain).available_presets())
        out.append(Job("solver", name, presets))
    return [*out, Job("collision")]


def run_job(job: Job) -> str:
    """Load (compiling if need be) the kernels of ``job``; returns its label and seconds."""
    started = time.monotonic()
    os.environ["HYDROLEK_IK_COMPILE_NOTE"] = "0"  # the caller reports progress
    chain = load_chain()
    if job.kind == "solver":
        for preset in job.presets:
            solver = create_solver(job.name, chain, preset=preset)
            if isinstance(solver, CompiledSolver) and getattr(solver, "compiled", True):
                solver._ensure_loaded("attempt")
                solver._ensure_loaded("batch")
    elif job.kind == "track":
        _track(chain)
    elif job.kind == "collision":
        _collision()
    else:
        raise ValueError(f"unknown precompile job kind {job.kind!r}: solver, track or collision")
    return f"{job.label} {time.monotonic() - started:.0f} s"


def _track(chain: Chain) -> None:
    """``lm``'s tracking loop on two-waypoint position and pose paths."""
    solver = create_solver("lm", chain)
    n = solver.chain.n
    start = solver.chain.mid_configuration.copy()
    bounds = np.full((2, n), 0.1)
    horizons = np.ones(2, dtype=np.int64)
    positions = np.zeros((2, 3))
    for rotations in (None, np.broadcast_to(np.eye(3), (2, 3, 3)).copy()):
        targets = TargetSet(positions, rotations)
        solver.track_waypoints(targets, start, bounds, horizons, SolveOptions())  # type: ignore[attr-defined]


def _collision() -> None:
    """One self-collision check of the bundled robot (the broadphase kernels)."""
    robot = RobotModel.load()
    chain = robot.chain("right_base", "right_tool0")
    checker = CollisionChecker(CollisionModel(robot, None, bundled_srdf()), chain)
    checker.check(chain.mid_configuration)
    checker.constraint_rows(chain.mid_configuration, activation_distance=0.05)


def precompile(workers: int | None = None, verbose: bool = True) -> float:
    """Compile (or load) every kernel of :func:`jobs` in ``workers`` processes (default:
    one per core); returns the seconds it took. Progress goes to stderr."""
    started = time.monotonic()
    work = jobs()
    count = max(1, min(len(work), workers or os.cpu_count() or 1))
    if verbose:
        print(f"precompile: {len(work)} kernel sets in {count} processes", file=sys.stderr)
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(count, mp_context=context) as pool:
        for done in as_completed([pool.submit(run_job, job) for job in work]):
            if verbose:
                took = time.monotonic() - started
                print(f"precompile: {done.result()} (at {took:.0f} s)", file=sys.stderr)
    return time.monotonic() - started


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m hydrolek_ik.solvers.precompile [--workers N]``: the build hook's entry
    (the package's console script may not exist yet while the wheel is built)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=None, help="processes [one per core]")
    args = parser.parse_args(argv)
    took = precompile(args.workers)
    print(f"precompile: every kernel compiled or cached in {took:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
