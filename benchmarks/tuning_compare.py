"""Compare tuning set-ups at equal budget: PSO vs CMA-ES, plain (paper) vs beyond-paper strategies.

Each row tunes ``state-space`` (or ``ik-pid``) on the same training targets with the same
evaluation budget, then scores the winner on the same held-out targets (1000 by default,
seed + 1000003), from mid-range with one attempt at 1 mm::

    python benchmarks/tuning_compare.py                       # HydroLek right arm
    python benchmarks/tuning_compare.py --budget 200 --train 500
    python benchmarks/tuning_compare.py --urdf panda.urdf --base panda_link0 --tip panda_hand_tcp

Prints held-out successes, median / p95 iterations and tuning wall time per row.
"""

from __future__ import annotations

import argparse
import math
import os
import sys

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from hydrolek_ik.model import RobotModel
from hydrolek_ik.tuning import TuneConfig, tune

#: (solver, strategy, optimiser, parameterisation) rows.
ROWS = [
    ("state-space", "plain", "pso", "diag"),  # the paper's approach: PSO on the matrices
    ("state-space", "plain", "cma", "diag"),
    ("state-space", "jacobian", "pso", "diag"),  # B from pinv(J(q_ref)), refined
    ("state-space", "jacobian", "cma", "diag"),
    ("state-space", "scheduled", "pso", "diag"),  # scheduled B table, refined
    ("state-space", "scheduled", "cma", "diag"),
    ("state-space", "scheduled-limits", "pso", "diag"),  # + searched edges, limit-bin weights
    ("state-space", "scheduled-limits", "cma", "diag"),
    ("ik-pid", "plain", "pso", "diag"),
    ("ik-pid", "plain", "cma", "diag"),
]


def fmt(v: float) -> str:
    return "-" if not math.isfinite(v) else f"{v:.0f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--urdf", default=None)
    ap.add_argument("--base", default="right_base")
    ap.add_argument("--tip", default="right_tool0")
    ap.add_argument("--budget", type=int, default=200)
    ap.add_argument("--train", type=int, default=500)
    ap.add_argument(
        "--boundary-train", type=int, default=0, help="extra training targets near the boundary"
    )
    ap.add_argument("--holdout", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--time-limit", type=float, default=600.0, help="per row [s]")
    ap.add_argument("--solver", choices=["state-space", "ik-pid", "all"], default="all")
    ap.add_argument("--verbose", action="store_true", help="progress on stderr")
    args = ap.parse_args()
    chain = RobotModel.load(args.urdf).chain(args.base, args.tip)
    print(
        f"{chain.robot.name} {args.base}->{args.tip}: budget {args.budget} evaluations, "
        f"train {args.train} (seed {args.seed}) + {args.boundary_train} near the boundary, "
        f"held-out {args.holdout}"
    )
    header = f"{'solver':<12} {'strategy':<16} {'opt':<4} {'train ok':>9} {'held-out ok':>12} {'median':>7} {'p95':>6} {'start ok':>9} {'wall s':>7}"
    print(header)
    print("-" * len(header))
    for solver, strategy, optimizer, param in ROWS:
        if args.solver != "all" and solver != args.solver:
            continue
        config = TuneConfig(
            solver=solver,
            strategy=strategy,
            optimizers=(optimizer,),
            budget=args.budget,
            time_limit=args.time_limit,
            seed=args.seed,
            train=args.train,
            boundary_train=args.boundary_train,
            holdout=args.holdout,
            parameterisation=param,
        )
        progress = (lambda m: print(m, file=sys.stderr)) if args.verbose else None
        r = tune(chain, config, progress=progress)
        run = r.runs[0]
        h, b = r.holdout, r.baseline_holdout
        print(
            f"{solver:<12} {strategy:<16} {optimizer:<4} {run.train.successes:>4}/{run.train.count:<4} "
            f"{h.successes:>7}/{h.count:<4} {fmt(h.median_iterations):>7} {fmt(h.p95_iterations):>6} "
            f"{b.successes:>4}/{b.count:<4} {r.wall_time_s:>7.0f}",
            flush=True,
        )


if __name__ == "__main__":
    main()
