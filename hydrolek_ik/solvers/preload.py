"""Loading several compiled solvers' batch kernels at once: on a first run, in worker processes.

A sweep of every solver needs the batch kernels of four methods (``lm``, ``state-space``,
``ik-pid`` and the Jacobian baselines, which share one). On a first run Numba compiles
each for tens of seconds, one after the other: Numba compiles under a process-wide lock,
so threads do not help. :func:`preload_batch_kernels` compiles the ones not in Numba's
on-disk cache yet in parallel, one per worker process (spawned, so nothing of this
process is shared), while this process compiles one itself; each worker writes its
kernels to the cache, from which this process then loads them in milliseconds. Warm
caches start no process. A worker that fails changes nothing but the time: this process
then compiles what is missing itself, as it would have anyway.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import sys
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

from hydrolek_ik.kernels.loading import notes_enabled
from hydrolek_ik.solvers.base import Solver
from hydrolek_ik.solvers.compiled import CompiledSolver
from hydrolek_ik.solvers.precompile import Job, run_job


def batch_kernel_cached(solver: CompiledSolver) -> bool:
    """True when the solver's chunk kernel has an index in Numba's on-disk cache (or when
    that cannot be told: then nothing is compiled ahead)."""
    try:
        index = solver._round_kernel()._cache._cache_file._index_path  # type: ignore[attr-defined]
    except AttributeError:  # another Numba's internals, or caching off
        return True
    return Path(index).is_file()


def _cold(solvers: Sequence[Solver]) -> list[CompiledSolver]:
    """The compiled solvers whose batch kernels are neither loaded nor cached, one per kernel."""
    cold: dict[int, CompiledSolver] = {}
    for solver in solvers:
        if not isinstance(solver, CompiledSolver) or "batch" in solver._loaded:
            continue
        if getattr(solver, "compiled", True) and not batch_kernel_cached(solver):
            cold.setdefault(id(solver._round_kernel()), solver)
    return list(cold.values())


def _batch_job(lane: list[CompiledSolver]) -> Job:
    """A worker's share: the batch kernels of ``lane``'s solvers (class and preset), for
    :func:`~hydrolek_ik.solvers.precompile.run_job` on the bundled arm (the kernels' types
    do not depend on the chain)."""
    members = tuple(
        (s.name, f"{type(s).__module__}:{type(s).__qualname__}", (s.preset,)) for s in lane
    )
    return Job("batch", members)


def shares(cold: list[CompiledSolver], lanes: int) -> list[list[CompiledSolver]]:
    """``cold`` split into ``lanes`` lists of about equal compile cost (largest first, each
    to the lightest lane: :attr:`CompiledSolver.batch_compile_cost`); lane 0 is this
    process's."""
    loads = [0.0] * lanes
    out: list[list[CompiledSolver]] = [[] for _ in range(lanes)]
    for solver in sorted(cold, key=lambda s: -s.batch_compile_cost):
        lane = loads.index(min(loads))
        out[lane].append(solver)
        loads[lane] += solver.batch_compile_cost
    return out


def preload_batch_kernels(solvers: Sequence[Solver], workers: int | None = None) -> None:
    """Load the batch kernels of every compiled solver in ``solvers`` (see the module).

    ``workers`` caps the worker processes (default: the cores less one).
    """
    cold = _cold(solvers)
    spare = (os.cpu_count() or 1) - 1 if workers is None else workers
    if len(cold) >= 2 and spare >= 1:
        processes = min(spare, len(cold) - 1)
        if notes_enabled():
            names = ", ".join(s.name for s in cold)
            print(
                f"note: compiling the batch kernels of {names} in {processes + 1} processes "
                f"(first run only; cached afterwards)",
                file=sys.stderr,
                flush=True,
            )
        _compile_alongside(cold, processes)
    for solver in solvers:
        if isinstance(solver, CompiledSolver) and getattr(solver, "compiled", True):
            solver._ensure_loaded("batch")


def _compile_alongside(cold: list[CompiledSolver], processes: int) -> None:
    """``cold`` shared between this process and ``processes`` spawned workers (:func:`shares`).

    A worker that fails, or processes that cannot start, cost only time: whatever is not
    in the cache afterwards is compiled here by the caller.
    """
    own, *others = shares(cold, processes + 1)
    try:
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(processes, mp_context=context) as pool:
            jobs = [pool.submit(run_job, _batch_job(lane)) for lane in others if lane]
            for solver in own:
                solver._ensure_loaded("batch")
            for job in jobs:
                with contextlib.suppress(Exception):  # compiled by the caller instead
                    job.result()
    except (OSError, RuntimeError, BrokenProcessPool):
        pass
