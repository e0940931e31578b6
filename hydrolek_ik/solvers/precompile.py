"""Compiling every Numba kernel ahead of use: at install time, or by ``hydrolek-ik precompile``.

Numba compiles a kernel on its first call and caches the machine code next to its source
(``__pycache__``, keyed by the source's content, the Numba and Python versions and the
CPU). :func:`precompile` makes those first calls now, for every kernel a command can call:

* every compiled solver (``lm``, the Jacobian baselines, ``ik-pid``, ``state-space``) with
  each of its presets, its single-solve and its batch kernels;
* ``lm``'s tracking loop, for position and pose paths;
* the collision broadphase (one self-collision check and its constraint rows).

The jobs run in worker processes (spawned: nothing of the caller is shared), the longest
first: per solver package (its solvers and presets share its kernels) one job for the
single-solve kernels and one for the batch kernels, which compile independently. The
package's build hook (``hatch_build.py``) runs ``python -m hydrolek_ik.solvers.precompile``
while ``pip install`` builds the package and ships the cache in the wheel, so a first run loads the kernels in milliseconds on the machine that
installed it. On another CPU, or another Numba, the cache does not match and the kernels
compile at first use, as without it.
"""

from __future__ import annotations

import argparse
import importlib
import multiprocessing
import os
import sys
import time
from collections.abc import Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass

import numpy as np

from hydrolek_ik.collision import CollisionChecker, CollisionModel, bundled_srdf
from hydrolek_ik.model import Chain, RobotModel, load_chain
from hydrolek_ik.solvers.base import SolveOptions
from hydrolek_ik.solvers.compiled import CompiledSolver
from hydrolek_ik.solvers.lm.solver import LMSolver
from hydrolek_ik.solvers.registry import discover
from hydrolek_ik.targets import TargetSet

#: A solver as a job takes it: registered name, ``module:Class`` and its presets.
Member = tuple[str, str, tuple[str, ...]]


@dataclass(frozen=True)
class Job:
    """One share of the work: the ``"attempt"`` (single-solve) or ``"batch"`` kernels of
    the solvers of one package with all their presets (they share the package's kernels,
    so one process loads them all; ``lm``'s tracking loop goes with its attempt, whose
    iterations it calls), or the collision broadphase (``"collision"``)."""

    kind: str
    solvers: tuple[Member, ...] = ()
    #: Relative compile cost, to start the longest first.
    cost: float = 0.0

    @property
    def label(self) -> str:
        names = "/".join(name for name, _, _ in self.solvers)
        return f"{names} {self.kind}" if self.solvers else self.kind


def solver_class(target: str) -> type:
    """The class an entry-point value ``module:Class`` names."""
    module, _, attr = target.partition(":")
    if not module or not attr:
        raise ValueError(f"solver {target!r}: expected module:Class")
    return getattr(importlib.import_module(module), attr)  # type: ignore[no-any-return]


def jobs(solvers: Mapping[str, str] | None = None) -> list[Job]:
    """Every kernel a command can call, as jobs for the bundled arm (the kernels' types do
    not depend on the chain), the longest compiles first. ``solvers`` maps names to
    ``module:Class`` (default: the registered solvers; the build hook passes the project's
    entry points, which are not installed yet while the wheel is built)."""
    if solvers is None:
        solvers = {name: info.value for name, info in discover().items()}
    chain = load_chain()
    groups: dict[str, list[Member]] = {}
    costs: dict[str, float] = {}
    for name, target in solvers.items():
        try:
            cls = solver_class(target)
        except ImportError as exc:  # e.g. mink without its QP stack: nothing to compile
            print(f"precompile: skipped {name} ({exc})", file=sys.stderr)
            continue
        if issubclass(cls, CompiledSolver):
            package = target.partition(":")[0].rpartition(".")[0]
            groups.setdefault(package, []).append(
                (name, target, tuple(cls(chain).available_presets()))
            )
            costs[package] = max(costs.get(package, 0.0), cls.batch_compile_cost)
    out = [
        Job(kind, tuple(members), costs[package])
        for package, members in groups.items()
        for kind in ("batch", "attempt")
    ]
    return [*sorted(out, key=lambda job: -job.cost), Job("collision")]


def run_job(job: Job) -> str:
    """Load (compiling if need be) the kernels of ``job``; returns its label and seconds."""
    started = time.monotonic()
    os.environ["HYDROLEK_IK_COMPILE_NOTE"] = "0"  # the caller reports progress
    if job.kind not in ("attempt", "batch", "collision"):
        raise ValueError(f"unknown precompile job kind {job.kind!r}: attempt, batch or collision")
    chain = load_chain()
    for _, target, presets in job.solvers:
        cls = solver_class(target)
        for preset in presets:
            solver = cls(chain, preset=preset)
            if isinstance(solver, CompiledSolver) and getattr(solver, "compiled", True):
                solver._ensure_loaded(job.kind)
        if job.kind == "attempt" and issubclass(cls, LMSolver):
            _track(chain)
    if job.kind == "collision":
        _collision()
    return f"{job.label} {time.monotonic() - started:.0f} s"


def _track(chain: Chain) -> None:
    """``lm``'s tracking loop on two-waypoint position and pose paths."""
    solver = LMSolver(chain)
    n = solver.chain.n
    start = solver.chain.mid_configuration.copy()
    bounds = np.full((2, n), 0.1)
    horizons = np.ones(2, dtype=np.int64)
    positions = np.zeros((2, 3))
    for rotations in (None, np.broadcast_to(np.eye(3), (2, 3, 3)).copy()):
        targets = TargetSet(positions, rotations)
        solver.track_waypoints(targets, start, bounds, horizons, SolveOptions())


def _collision() -> None:
    """One self-collision check of the bundled robot (the broadphase kernels)."""
    robot = RobotModel.load()
    chain = robot.chain("right_base", "right_tool0")
    checker = CollisionChecker(CollisionModel(robot, None, bundled_srdf()), chain)
    checker.check(chain.mid_configuration)
    checker.constraint_rows(chain.mid_configuration, activation_distance=0.05)


def precompile(
    workers: int | None = None, verbose: bool = True, solvers: Mapping[str, str] | None = None
) -> float:
    """Compile (or load) every kernel of :func:`jobs` (of ``solvers``) in ``workers``
    processes (default: one per core); returns the seconds it took. Progress goes to
    stderr."""
    started = time.monotonic()
    work = jobs(solvers)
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
    parser.add_argument(
        "--solver",
        action="append",
        default=None,
        metavar="NAME=MODULE:CLASS",
        help="a solver to compile (repeatable) [default: the registered ones]",
    )
    args = parser.parse_args(argv)
    solvers = None
    if args.solver is not None:
        solvers = dict(spec.split("=", 1) for spec in args.solver)
    took = precompile(args.workers, solvers=solvers)
    print(f"precompile: every kernel compiled or cached in {took:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
