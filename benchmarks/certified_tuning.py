"""Certified vs unconstrained tuning of the state-space solver at equal budget.

For each strategy and seed, ``hydrolek_ik.tuning.tune`` runs twice with the same
settings, once plain and once with ``certified=True`` (every training configuration whose
local convergence certificate fails is charged as one more failure; docs/convergence.md),
and both winners are scored on the same held-out targets::

    python benchmarks/certified_tuning.py                      # budget 200, seeds 0 1 2
    python benchmarks/certified_tuning.py --budget 60 --seeds 0 --strategy plain

Prints one row per run (held-out successes, median / p95 iterations, the winner's
certified share at the held-out solutions, wall time) and, per strategy, the verdict of
the certified search against the unconstrained one on the summed held-out successes
(beats / matches / loses; "matches" within 0.5 % of the held-out targets).
"""

from __future__ import annotations

import argparse
import math
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from hydrolek_ik.model import RobotModel
from hydrolek_ik.tuning import TuneConfig, tune

#: (strategy, optimiser) pairs compared.
ROWS = [("plain", "pso"), ("plain", "cma"), ("jacobian", "cma"), ("scheduled", "cma")]


def fmt(v: float) -> str:
    return "-" if not math.isfinite(v) else f"{v:.0f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--budget", type=int, default=200)
    ap.add_argument("--train", type=int, default=500)
    ap.add_argument("--holdout", type=int, default=1000)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--time-limit", type=float, default=900.0, help="per run [s]")
    ap.add_argument("--strategy", default=None, help="one strategy of ROWS only")
    args = ap.parse_args()
    chain = RobotModel.load().chain("right_base", "right_tool0")
    print(
        f"# HydroLek right arm, state-space; budget {args.budget} evaluations, train "
        f"{args.train}, held-out {args.holdout}, seeds {args.seeds}, 1 mm, mid-range start"
    )
    print("| strategy | optimiser | seed | search | held-out solved | median it | p95 it | "
          "certified (held-out q*) | wall s |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|")
    totals: dict[tuple[str, str, bool], int] = {}
    for strategy, optimiser in ROWS:
        if args.strategy and strategy != args.strategy:
            continue
        for seed in args.seeds:
            for certified in (False, True):
                cfg = TuneConfig(
                    solver="state-space", strategy=strategy, optimizers=(optimiser,),
                    budget=args.budget, time_limit=args.time_limit, seed=seed,
                    train=args.train, holdout=args.holdout, certified=certified,
                )  # fmt: skip
                r = tune(chain, cfg)
                cert = r.certificate or {}
                share = cert.get("winner", {}).get("holdout", math.nan)
                h = r.holdout
                key = (strategy, optimiser, certified)
                totals[key] = totals.get(key, 0) + h.successes
                print(
                    f"| {strategy} | {optimiser} | {seed} | "
                    f"{'certified' if certified else 'unconstrained'} | {h.successes}/{h.count} | "
                    f"{fmt(h.median_iterations)} | {fmt(h.p95_iterations)} | {100 * share:.1f} % | "
                    f"{r.wall_time_s:.0f} |",
                    flush=True,
                )
    print()
    n_total = args.holdout * len(args.seeds)
    for strategy, optimiser in ROWS:
        free, cert = (
            totals.get((strategy, optimiser, False)),
            totals.get((strategy, optimiser, True)),
        )
        if free is None or cert is None:
            continue
        diff = cert - free
        verdict = "matches" if abs(diff) <= 0.005 * n_total else ("beats" if diff > 0 else "loses")
        print(f"- {strategy} / {optimiser}: certified {cert}, unconstrained {free} of {n_total}: "
              f"certified **{verdict}** ({diff:+d})")  # fmt: skip


if __name__ == "__main__":
    main()
