"""Speed of the compiled IK attempts against the paper's Table II and the Python references.

Workload (Table II): right HydroLek arm (right_base -> right_tool0), position targets,
``sample_targets(chain, N, seed=0)`` (FK of uniform configurations), every solve from
mid-range, one attempt, tolerances 5 / 2 / 1 / 0.1 mm. For each method and tolerance:

* single ``solve()`` calls: mean / median / p95 of the Result's own ``time_s`` and of an
  outside ``perf_counter`` clock around the call, and the successes; ``--repeats`` passes
  over the targets, the fastest per target counting (the machine may be shared: a pass
  the scheduler preempted measures the neighbours; first-pass means are printed too);
* ``solve_batch`` throughput [solves/s] (parallel threads, Pinocchio re-check included);
* the Python reference (``solve_reference``, Pinocchio kinematics, the loop the solvers
  ran before they were compiled): mean time and throughput, for the speed-up;
* the paper's mean time [ms] and the ratio paper / ours (outside clock).

Everything is warmed up before timing. The environment, OPENBLAS_NUM_THREADS=1 and the
load average (other work on the machine) are printed with the table.

Usage::

    python benchmarks/compiled_speed.py [--n 1000] [--reference-n 1000] [--repeats 3]
        [--methods pinv,transpose,dls,lm] [--json out.json]
"""

from __future__ import annotations

import os

os.environ["OPENBLAS_NUM_THREADS"] = "1"

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numba
import numpy as np

from hydrolek_ik import SolveOptions, create_solver, load_chain, sample_targets
from hydrolek_ik.model import Chain
from hydrolek_ik.targets import TargetSet

TOLERANCES_MM = (5.0, 2.0, 1.0, 0.1)
#: Table II of the paper: mean time per solve [ms] at 5 / 2 / 1 / 0.1 mm.
PAPER_MS = {
    "pinv": (0.823, 1.115, 1.368, 1.727),
    "transpose": (0.951, 1.327, 1.602, 2.391),
    "dls": (1.091, 1.524, 1.780, 2.538),
}
METHODS = ("pinv", "transpose", "dls", "lm")
#: Required speed-up over the paper's mean at every tolerance.
TARGET_SPEEDUP = 20.0


def stats(values: list[float]) -> dict[str, float]:
    """Mean, median and p95 [s]."""
    arr = np.asarray(values)
    return {
        "mean": float(arr.mean()),
        "median": float(np.median(arr)),
        "p95": float(np.percentile(arr, 95)),
    }


def time_singles(
    solver: Any, targets: TargetSet, opts: SolveOptions, reference: bool, repeats: int
) -> dict:
    """One solve per target (``solve`` or ``solve_reference``), ``repeats`` passes.

    Per target the fastest pass counts (own ``time_s`` and outside clock): the machine is
    shared, and a pass in which the scheduler preempted the process measures the
    neighbours. The first pass's statistics are kept too (``first_pass``).
    """
    run = solver.solve_reference if reference else solver.solve
    own = np.full((repeats, len(targets)), np.inf)
    outside = np.full((repeats, len(targets)), np.inf)
    successes = 0
    for k in range(repeats):
        for i in range(len(targets)):
            target = targets[i]
            t0 = time.perf_counter()
            result = run(target, options=opts)
            outside[k, i] = time.perf_counter() - t0
            own[k, i] = result.time_s
            successes += bool(result.success) if k == 0 else 0
    return {
        "own": stats(list(own.min(axis=0))),
        "outside": stats(list(outside.min(axis=0))),
        "first_pass": {"own": stats(list(own[0])), "outside": stats(list(outside[0]))},
        "successes": successes,
    }


def time_batch(solver: Any, targets: TargetSet, opts: SolveOptions, repeats: int = 3) -> dict:
    """Best-of-``repeats`` wall time of one ``solve_batch`` over all targets."""
    walls, successes = [], 0
    for _ in range(repeats):
        t0 = time.perf_counter()
        batch = solver.solve_batch(targets, options=opts)
        walls.append(time.perf_counter() - t0)
        successes = batch.successes
    wall = min(walls)
    return {"wall_s": wall, "solves_per_s": len(targets) / wall, "successes": successes}


def measure(
    chain: Chain, name: str, targets: TargetSet, ref_targets: TargetSet, repeats: int
) -> list[dict]:
    """All tolerances for one method."""
    solver = create_solver(name, chain)
    has_reference = hasattr(solver, "solve_reference")
    warm = TargetSet(targets.positions[:50])
    for i in range(len(warm)):
        solver.solve(warm[i])
        if has_reference:
            solver.solve_reference(warm[i])
    solver.solve_batch(warm)
    rows = []
    for k, tol in enumerate(TOLERANCES_MM):
        opts = SolveOptions(position_tolerance=tol * 1e-3, attempts=1)
        row: dict[str, Any] = {"method": name, "tolerance_mm": tol}
        row["compiled"] = time_singles(solver, targets, opts, False, repeats)
        row["batch"] = time_batch(solver, targets, opts)
        if has_reference:
            ref = time_singles(solver, ref_targets, opts, True, 1)
            ref["solves_per_s"] = 1.0 / ref["outside"]["mean"]
            row["reference"] = ref
        if name in PAPER_MS:
            row["paper_ms"] = PAPER_MS[name][k]
            row["paper_over_ours"] = PAPER_MS[name][k] / (1e3 * row["compiled"]["outside"]["mean"])
        rows.append(row)
    return rows


def print_table(rows: list[dict], n: int, n_ref: int, repeats: int) -> None:
    """The results as a fixed-width table."""
    us = 1e6
    print(
        f"\n{'method':<10}{'tol':>5} | {'own mean/median/p95 [us]':>25} | "
        f"{'outside mean/med/p95 [us]':>26} | {'succ':>5} | {'batch/s':>9} | "
        f"{'ref mean [us]':>13} {'ref/s':>7} {'x':>6} | {'paper':>6} {'paper/ours':>10}"
    )
    for row in rows:
        own, out = row["compiled"]["own"], row["compiled"]["outside"]
        ref = row.get("reference")
        ref_txt = (
            f"{ref['outside']['mean'] * us:>13.1f} {ref['solves_per_s']:>7.0f} "
            f"{ref['outside']['mean'] / out['mean']:>6.1f}"
            if ref
            else f"{'(none)':>13} {'':>7} {'':>6}"
        )
        paper_txt = (
            f"{row['paper_ms']:>6.3f} {row['paper_over_ours']:>10.1f}"
            if "paper_ms" in row
            else f"{'':>6} {'':>10}"
        )
        print(
            f"{row['method']:<10}{row['tolerance_mm']:>5} | "
            f"{own['mean'] * us:>8.1f}/{own['median'] * us:>7.1f}/{own['p95'] * us:>7.1f} | "
            f"{out['mean'] * us:>8.1f}/{out['median'] * us:>7.1f}/{out['p95'] * us:>8.1f} | "
            f"{row['compiled']['successes']:>5} | {row['batch']['solves_per_s']:>9.0f} | "
            f"{ref_txt} | {paper_txt}"
        )
    print(
        f"\ntimes: per target the fastest of {repeats} passes (first-pass means in the "
        "JSON); first-pass mean [us] outside clock: "
        + ", ".join(
            f"{r['method']}@{r['tolerance_mm']}={r['compiled']['first_pass']['outside']['mean'] * us:.0f}"
            for r in rows
        )
        + f"\nsucc: successes of {n} single solves (batch successes equal them: "
        f"{all(r['batch']['successes'] == r['compiled']['successes'] for r in rows)}); "
        f"ref: solve_reference on the first {n_ref} targets (Pinocchio kinematics); "
        "x = ref mean / compiled mean (outside clock); paper/ours on the outside-clock mean."
    )
    slow = [
        (r["method"], r["tolerance_mm"], round(r["paper_over_ours"], 1))
        for r in rows
        if "paper_over_ours" in r and r["paper_over_ours"] < TARGET_SPEEDUP
    ]
    print(f"target >= {TARGET_SPEEDUP:.0f}x the paper everywhere: {slow if slow else 'met'}")


def environment() -> dict[str, Any]:
    """Versions and CPU (hydrolek_ik.sweep.environment_info when it imports), threads, load."""
    try:
        from hydrolek_ik.sweep import environment_info

        env: dict[str, Any] = environment_info()
    except Exception as exc:  # the sweep module is being refactored elsewhere
        env = {"environment_info": f"unavailable: {exc!r}"}
    env["numba_threads"] = numba.get_num_threads()
    env["numba_threading_layer"] = numba.threading_layer()
    return env


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1000, help="targets per tolerance")
    parser.add_argument("--reference-n", type=int, default=1000, help="targets for references")
    parser.add_argument("--methods", default=",".join(METHODS))
    parser.add_argument("--repeats", type=int, default=3, help="passes; fastest per target")
    parser.add_argument("--json", type=Path, help="write the rows and environment here")
    args = parser.parse_args()
    chain = load_chain()
    targets = sample_targets(chain, args.n, seed=0)
    ref_targets = TargetSet(targets.positions[: args.reference_n])
    load_before = os.getloadavg()
    t0 = time.perf_counter()
    rows = []
    for name in args.methods.split(","):
        rows.extend(measure(chain, name, targets, ref_targets, args.repeats))
    elapsed = time.perf_counter() - t0
    load_after = os.getloadavg()
    env = environment()
    env["load_average_before"] = load_before
    env["load_average_after"] = load_after
    env["benchmark_wall_s"] = elapsed
    print(json.dumps(env, indent=1))
    print(
        f"chain {chain.base_frame} -> {chain.tip_frame}, n = {chain.n}; {args.n} targets, mid-range start"
    )
    print_table(rows, args.n, len(ref_targets), args.repeats)
    if args.json:
        args.json.write_text(json.dumps({"environment": env, "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
