"""Why ``state-space:tuned`` is not yet faster than ``lm`` in batches: the iteration budget.

Issue #11 asks for our gain-scheduled ``state-space:tuned`` to beat ``lm`` in batched
throughput. This script measures what that would take, on the HydroLek right arm
(``right_base -> right_tool0``), position targets ``sample_targets(chain, --n, seed=0)``,
mid-range start, one attempt, 1 mm:

1. **Cost model** of each method's compiled batch round on one thread (process CPU time
   of the rounds without the Pinocchio re-check, best of ``--repeats``): with a tolerance
   no target meets (1e-9 m) and ``max_iterations`` 1, 2 and 4, the cost per target is
   ``c + iterations x per_iteration``; a least-squares line through the three gives the
   cost of an iteration (``c`` there includes the final checks of an unconverged run).
2. **The workload** at 1 mm: kernel CPU per target and mean iterations (failures
   included), for both methods; a target's fixed cost in it is the kernel cost minus
   mean iterations times the cost of one.
3. **Break-even**: the mean iterations ``state-space`` could afford to match ``lm``'s
   kernel cost, ``(lm cost - ss fixed) / ss per-iteration``.
4. **A secant lead** (a NumPy prototype, not part of the library): the tuned B table with
   a rank-one secant correction after each step (``H += (s - H y) y^T / y^T y``, ``s``
   the joint step taken, ``y`` the tip's move), reset to the cell's ``B`` whenever the
   configuration enters another schedule cell. The prototype's plain iteration
   (no correction) is run too and compared with the compiled kernel target by target,
   which validates it. Beside them, the same loop with ``B`` the exact pseudo-inverse of
   the position Jacobian at the current configuration: what an ever finer schedule
   tends to. Stall rules are left out (a run stops at convergence or ``--cap``
   iterations); means are over the targets each variant solved.

Usage::

    python benchmarks/ss_lm_budget.py [--n 100000] [--prototype-n 4000] [--repeats 3]
"""

from __future__ import annotations

import os

os.environ["OPENBLAS_NUM_THREADS"] = "1"

import argparse
import sys
import time
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from speed import kernel_only, load, make

from hydrolek_ik import SolveOptions, load_chain, sample_targets
from hydrolek_ik.model import Chain
from hydrolek_ik.solvers.state_space import StateSpaceSolver
from hydrolek_ik.targets import TargetSet

LABELS = ("state-space:tuned", "lm")


def kernel_cpu(solver: object, targets: TargetSet, opts: SolveOptions, repeats: int) -> float:
    """Best process CPU seconds per target of the batch rounds alone, on one thread."""
    best = np.inf
    for _ in range(repeats):
        c0 = time.process_time()
        kernel_only(solver, targets, opts)  # type: ignore[arg-type]
        best = min(best, time.process_time() - c0)
    return best / len(targets)


def cost_model(solver: object, targets: TargetSet, repeats: int) -> float:
    """Seconds per iteration and target, from runs of 1, 2 and 4 iterations."""
    its = np.array([1.0, 2.0, 4.0])
    costs = []
    for k in its:
        opts = SolveOptions(position_tolerance=1e-9, timeout=10.0, max_iterations=int(k))
        costs.append(kernel_cpu(solver, targets, opts, repeats))
    slope, _ = np.polyfit(its, np.array(costs), 1)
    return float(slope)


def prototype(
    solver: StateSpaceSolver,
    chain: Chain,
    positions: np.ndarray,
    mode: str,
    cap: int,
    medians: list[float],
) -> np.ndarray:
    """Iterations to 1 mm per target (``cap`` when not reached) of the NumPy prototype.

    ``mode``: ``plain`` (the tuned schedule), ``secant`` (with the corrections) or
    ``exact`` (``B`` = the position Jacobian's pseudo-inverse at the current
    configuration: the limit of an ever finer schedule with gain 1, no damping). The
    median position error over all targets before each of the first 6 iterations is
    appended to ``medians`` [m].
    """
    table = solver.effective_input_table(3)
    if table is None:
        raise SystemExit("the prototype needs a scheduled preset (state-space:tuned)")
    a = float(np.asarray(solver.params.A)[0, 0])
    count = positions.shape[0]
    q = np.tile(chain.mid_configuration, (count, 1))
    x = np.zeros_like(q)
    its = np.full(count, cap)
    done = np.zeros(count, dtype=bool)
    h = np.empty((count, chain.n, 3))
    q_prev, e_prev = q.copy(), np.zeros((count, 3))
    cells_prev = np.full(count, -1)
    for k in range(cap):
        if mode == "exact":
            poses, jac = chain.fk_jacobian_batch(q)
            e = positions - poses[:, :3, 3]
        else:
            e = positions - chain.fk_batch(q)[:, :3, 3]
        norms = np.linalg.norm(e, axis=1)
        if k < 6:
            medians.append(float(np.median(norms)))
        newly = ~done & (norms <= 1e-3)
        its[newly] = k
        done |= newly
        if done.all():
            break
        if mode == "exact":
            x = a * x + np.einsum("inm,im->in", np.linalg.pinv(jac[:, :3, :]), e)
            q = np.clip(q + x, chain.lower, chain.upper)
            continue
        cells = np.array([solver.schedule_cell(qi) for qi in q])
        if mode == "plain" or k == 0:
            h = table[cells].copy()
        else:
            step, moved = q - q_prev, e_prev - e
            yy = np.einsum("ij,ij->i", moved, moved)
            ok = yy > 1e-18
            residual = step - np.einsum("inm,im->in", h, moved)
            h += (
                np.einsum("in,im->inm", residual, moved)
                * (ok / np.where(ok, yy, 1.0))[:, None, None]
            )
            entered = cells != cells_prev
            h[entered] = table[cells[entered]]
        q_prev, e_prev, cells_prev = q.copy(), e, cells
        x = a * x + np.einsum("inm,im->in", h, e)
        q = np.clip(q + x, chain.lower, chain.upper)
    return its


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=100_000)
    parser.add_argument("--prototype-n", type=int, default=4000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--cap", type=int, default=300)
    args = parser.parse_args()
    chain = load_chain()
    targets = sample_targets(chain, args.n, seed=0)
    numba.set_num_threads(1)
    opts = SolveOptions(position_tolerance=1e-3, timeout=10.0)
    print(f"# {args.n} targets, one kernel thread, load {load()}")
    rows = {}
    for label in LABELS:
        solver = make(chain, label)
        solver.solve_batch(TargetSet(targets.positions[:2000]), options=opts)  # compile, warm
        per_it = cost_model(solver, targets, args.repeats)
        batch = solver.solve_batch(targets, options=opts)
        cost = kernel_cpu(solver, targets, opts, args.repeats)
        rows[label] = {
            "fixed": cost - float(batch.iterations.mean()) * per_it,
            "per_it": per_it,
            "cost": cost,
            "iterations": float(batch.iterations.mean()),
            "solved": batch.successes,
            "solver": solver,
            "batch": batch,
        }
    print(
        "\n| method | us/iteration | 1 mm: solved | mean iterations | kernel us/target | fixed us/target |"
    )
    print("|---|---|---|---|---|---|")
    for label, r in rows.items():
        print(
            f"| {label} | {r['per_it'] * 1e6:.3f} | {r['solved']} | {r['iterations']:.2f} | "
            f"{r['cost'] * 1e6:.3f} | {r['fixed'] * 1e6:.3f} |"
        )
    ss, lm = rows["state-space:tuned"], rows["lm"]
    even = (lm["cost"] - ss["fixed"]) / ss["per_it"]
    print(
        f"\nKernel cost ratio state-space / lm: {ss['cost'] / lm['cost']:.2f}. Break-even: "
        f"state-space:tuned would need {even:.2f} mean iterations (it takes {ss['iterations']:.2f})."
    )
    m = args.prototype_n
    solver = ss["solver"]
    medians: dict[str, list[float]] = {"plain": [], "secant": [], "exact": []}
    plain, secant, exact = (
        prototype(solver, chain, targets.positions[:m], mode, args.cap, medians[mode])
        for mode in medians
    )
    kernel_its = ss["batch"].iterations[:m]
    kernel_ok = ss["batch"].success[:m]
    agree = int(np.count_nonzero(plain[kernel_ok] == kernel_its[kernel_ok]))
    print(f"\nPrototype on the first {m} targets (cap {args.cap} iterations, load {load()}):\n")
    print("| variant | solved | mean iterations (solved) | median | p95 |")
    print("|---|---|---|---|---|")
    variants = (
        ("kernel (compiled, stall rules, 2000 iterations)", kernel_its, kernel_ok),
        ("prototype, plain", plain, plain < args.cap),
        ("prototype, secant + reset", secant, secant < args.cap),
        ("prototype, exact pseudo-inverse at q (undamped Gauss-Newton)", exact, exact < args.cap),
    )
    for name, its, ok in variants:
        print(
            f"| {name} | {int(ok.sum())} | {its[ok].mean():.2f} | {np.median(its[ok]):.0f} | "
            f"{np.percentile(its[ok], 95):.0f} |"
        )
    print(
        f"\nPlain prototype = kernel iterations on {agree} of {int(kernel_ok.sum())} solved targets."
    )
    print("\nMedian position error [mm] before iterations 0-5, all targets:\n")
    for mode, values in medians.items():
        print(f"- {mode}: " + ", ".join(f"{1e3 * v:.2f}" for v in values))


if __name__ == "__main__":
    main()
