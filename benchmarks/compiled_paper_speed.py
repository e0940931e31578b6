"""Solve times of the compiled IK-PID and state-space solvers against the paper's Table II.

Workload: the HydroLek right arm (``right_base -> right_tool0``), position targets
``sample_targets(chain, --n, seed=0)`` (FK of uniform joint configurations), the
mid-range start, one attempt, tolerances 5 / 2 / 1 / 0.1 mm. Per solver preset and
tolerance: successes, mean / median / p95 of ``Result.time_s`` per ``solve()`` (the
attempt and the Pinocchio re-check), the same for the Python reference
(``solve_reference``, Pinocchio FK) on the first ``--reference-n`` targets, batch
throughput (``solve_batch`` of all targets, wall clock), and the paper's Table II mean
with the ratio paper / ours. Then ``state-space:tuned`` against ``lm`` in batches, five
interleaved repeats at 1 mm. Nothing is asserted: the targets are printed as met or not.

Run::

    OPENBLAS_NUM_THREADS=1 python benchmarks/compiled_paper_speed.py
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import sys
import time

import numba
import numpy as np

from hydrolek_ik.model import Chain, RobotModel
from hydrolek_ik.solvers import SolveOptions, create_solver
from hydrolek_ik.solvers.compiled import CompiledSolver
from hydrolek_ik.targets import TargetSet, sample_targets

CASES = [
    ("ik-pid", "paper"),
    ("ik-pid", "tuned"),
    ("state-space", "paper"),
    ("state-space", "tuned"),
]
TOLERANCES_MM = (5.0, 2.0, 1.0, 0.1)
#: The paper's Table II, mean solve time [ms] at 5 / 2 / 1 / 0.1 mm (IK-PID: n.a. at 0.1).
PAPER_MS = {
    "ik-pid": (16.258, 16.231, 16.147, None),
    "state-space": (0.604, 0.763, 0.875, 1.310),
}
#: Successes at 1 mm from mid-range before the kernels (benchmarks/paper_solver_counts.py).
BEFORE_1MM = {
    ("ik-pid", "paper"): 985,
    ("state-space", "paper"): 732,
    ("state-space", "tuned"): 1000,
}
#: Targets of this work: IK-PID (paper gains) mean at or below this [ms], every method
#: at least this many times faster than the paper's mean.
IKPID_MEAN_MS = 0.8
MIN_RATIO = 20.0


def per_solve(
    solver: CompiledSolver, targets: TargetSet, n: int, opts: SolveOptions, reference: bool
) -> tuple[np.ndarray, np.ndarray, int]:
    """Per target of the first ``n``: ``Result.time_s`` [s], CPU time [s]; success count.

    The CPU time (``time.thread_time`` around the whole ``solve()`` call) leaves out the
    time the thread was preempted, which on a loaded machine inflates wall times.
    """
    times = np.empty(n)
    cpu = np.empty(n)
    ok = 0
    for i in range(n):
        target = targets[i]
        c0 = time.thread_time()
        if reference:
            result = solver.solve_reference(target, options=opts)
        else:
            result = solver.solve(target, options=opts)  # start: mid-range (the default)
        cpu[i] = time.thread_time() - c0
        times[i] = result.time_s
        ok += int(result.success)
    return times, cpu, ok


def batch_rate(
    solver: CompiledSolver, targets: TargetSet, opts: SolveOptions
) -> tuple[float, int, float]:
    """One ``solve_batch`` over all targets: solves per second, successes, mean time_s [s].

    A batch target's ``time_s`` is its own compute time (kernel ticks of its attempt plus
    its Pinocchio re-check), without the Python call of a single ``solve()``.
    """
    t0 = time.perf_counter()
    batch = solver.solve_batch(targets, options=opts)
    wall = time.perf_counter() - t0
    return len(targets) / wall, batch.successes, float(batch.time_s.mean())


def fmt_ms(times: np.ndarray) -> str:
    """Mean / median / p95 in ms."""
    ms = 1000.0 * times
    return f"{ms.mean():7.3f} {np.median(ms):7.3f} {np.percentile(ms, 95):7.3f}"


def table(chain: Chain, targets: TargetSet, reference_n: int) -> list[str]:
    """The per-preset, per-tolerance rows; returns the unmet targets."""
    unmet: list[str] = []
    print(
        f"{'solver:preset':20s} {'tol':>6s} {'ok':>5s} {'ref ok':>6s} | {'mean':>7s} {'median':>7s} "
        f"{'p95 ms':>7s} {'cpu':>7s} | {'ref mean':>8s} {'ref med':>7s} {'ref/ours':>8s} | "
        f"{'paper':>7s} {'paper/ours':>10s} {'(cpu)':>6s} | {'batch/s':>8s} {'b mean':>7s} "
        f"{'paper/b':>7s}"
    )
    for method, preset in CASES:
        solver = create_solver(method, chain, preset=preset)
        assert isinstance(solver, CompiledSolver)
        for k, tol_mm in enumerate(TOLERANCES_MM):
            opts = SolveOptions(position_tolerance=tol_mm * 1e-3, timeout=10.0)
            per_solve(solver, targets, 20, opts, reference=False)  # warm-up
            times, cpu, ok = per_solve(solver, targets, len(targets), opts, reference=False)
            ref_times, _, ref_ok = per_solve(solver, targets, reference_n, opts, reference=True)
            rate, batch_ok, batch_mean = batch_rate(solver, targets, opts)
            paper = PAPER_MS[method][k]
            mean_ms = 1000.0 * times.mean()
            cpu_ms = 1000.0 * cpu.mean()
            if paper is not None:
                ratio = f"{paper / mean_ms:10.1f} {paper / cpu_ms:6.1f}"
                paper_s = f"{paper:7.3f}"
            else:
                ratio = f"{'n.a.':>10s} {'n.a.':>6s}"
                paper_s = f"{'n.a.':>7s}"
            ref_ms = 1000.0 * ref_times
            batch_ratio = (
                f"{paper / (1000 * batch_mean):7.0f}" if paper is not None else f"{'n.a.':>7s}"
            )
            print(
                f"{method + ':' + preset:20s} {tol_mm:5.1f}m {ok:5d} {ref_ok:6d} | {fmt_ms(times)} "
                f"{cpu_ms:7.3f} | {ref_ms.mean():8.3f} {np.median(ref_ms):7.3f} "
                f"{ref_ms.mean() / mean_ms:8.1f} | {paper_s} {ratio} | {rate:8.0f} "
                f"{1000 * batch_mean:7.4f} {batch_ratio}",
                flush=True,
            )
            label = f"{method}:{preset} at {tol_mm} mm"
            if batch_ok != ok:
                unmet.append(f"{label}: batch solved {batch_ok}, solve() {ok}")
            if (method, preset) == ("ik-pid", "paper") and mean_ms > IKPID_MEAN_MS:
                unmet.append(f"{label}: mean {mean_ms:.3f} ms > {IKPID_MEAN_MS} ms")
            if paper is not None and paper / mean_ms < MIN_RATIO:
                unmet.append(f"{label}: only {paper / mean_ms:.1f}x the paper's speed")
            before = BEFORE_1MM.get((method, preset))
            if tol_mm == 1.0 and before is not None and ok != before:
                unmet.append(f"{label}: {ok} successes, {before} before the kernels")
    return unmet


def throughput(chain: Chain, targets: TargetSet, repeats: int) -> list[str]:
    """state-space:tuned against lm in batches, interleaved repeats; returns unmet targets."""
    solvers = {
        "state-space:tuned": create_solver("state-space", chain, preset="tuned"),
        "lm": create_solver("lm", chain),
    }
    opts = SolveOptions(position_tolerance=1e-3, timeout=10.0)
    rates: dict[str, list[float]] = {name: [] for name in solvers}
    for solver in solvers.values():
        batch_rate(solver, targets, opts)  # warm-up
    for _ in range(repeats):
        for name, solver in solvers.items():
            rates[name].append(batch_rate(solver, targets, opts)[0])
    print(f"batched throughput, {len(targets)} targets, 1 mm, {repeats} interleaved repeats:")
    for name, values in rates.items():
        print(f"  {name:18s} solves/s: " + " ".join(f"{v:8.0f}" for v in values))
    ss = float(np.median(rates["state-space:tuned"]))
    lm = float(np.median(rates["lm"]))
    wins = sum(a > b for a, b in zip(rates["state-space:tuned"], rates["lm"], strict=True))
    print(
        f"  median ratio state-space:tuned / lm = {ss / lm:.2f} "
        f"(state-space faster in {wins} of {repeats} repeats)"
    )
    return [] if ss > lm else [f"state-space:tuned batches {ss:.0f}/s, lm {lm:.0f}/s"]


def main(argv: list[str] | None = None) -> int:
    """Entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1000, help="number of targets")
    parser.add_argument(
        "--reference-n", type=int, default=1000, help="targets timed with the Python reference"
    )
    parser.add_argument("--repeats", type=int, default=5, help="lm / state-space batch repeats")
    args = parser.parse_args(argv)
    chain = RobotModel.load().chain("right_base", "right_tool0")
    targets = sample_targets(chain, args.n, seed=0)
    print(
        f"HydroLek right arm, {args.n} position targets (seed 0), mid-range start, one attempt; "
        f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}, "
        f"numba threads {numba.get_num_threads()}, load average {os.getloadavg()[0]:.2f}"
    )
    print(
        "times [ms]: Result.time_s per solve() (attempt + Pinocchio re-check), mean / median / "
        "p95; cpu = mean thread CPU time of the whole solve() call; ref = the Python reference "
        "(Pinocchio FK); paper/ours on the mean time_s and (cpu) on the CPU time; batch/s = "
        "solve_batch throughput (all threads), b mean = mean per-target time_s in the batch "
        "(its kernel ticks + re-check), paper/b its ratio to the paper"
    )
    unmet = table(chain, targets, min(args.reference_n, args.n))
    unmet += throughput(chain, targets, args.repeats)
    print(f"load average at the end: {', '.join(f'{v:.2f}' for v in os.getloadavg())}")
    print("targets met" if not unmet else "targets NOT met:\n  " + "\n  ".join(unmet))
    return 0


if __name__ == "__main__":
    sys.exit(main())
