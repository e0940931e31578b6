"""100,000 solves across every built-in solver, each answer checked by an independent FK.

The solver base class re-checks every answer with Pinocchio; this benchmark checks them a
second time with the standard-DH product of the paper's Table I (written out here from the
table, in millimetres and degrees converted to SI, sharing no code with the URDF, the
xacro, Pinocchio or the compiled kernel) and with Table I's joint limits. It counts, per
solver: answers outside the limits (must be 0) and claimed successes whose DH error
exceeds the tolerance (must be 0).

Workload: HydroLek right arm, chain ``right_base -> right_flange`` (DH frame 0 to 6),
position targets = FK of uniform joint samples (seed = 1000 + solver index), mid-range
start, 3 attempts, 1 mm; the targets are split equally between the 7 built-in solvers
(``--n`` in total, default 100,000). ``solve_batch`` for every solver.

    python benchmarks/independent_recheck.py [--n 100000]
"""

from __future__ import annotations

import argparse
import math
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

import hydrolek_ik as hik
from hydrolek_ik.environment import environment_info

#: Table I: d [mm], a [mm], alpha [deg], offset [deg], lower [deg], upper [deg].
TABLE_I = np.array(
    [
        [0.0, 70.0, 90.0, 0.0, -27.07, 40.60],
        [0.0, 523.4, 0.0, 0.0, -10.32, 65.64],
        [0.0, 165.0, -90.0, 0.0, -42.01, 21.43],
        [-212.0, 44.45, 90.0, 0.0, -63.94, 114.97],
        [0.0, 184.0, -90.0, -90.0, -81.52, -4.16],
        [284.8, 0.0, 0.0, -90.0, -260.00, 260.00],
    ]
)
D, A = TABLE_I[:, 0] / 1000.0, TABLE_I[:, 1] / 1000.0
ALPHA, OFFSET = np.radians(TABLE_I[:, 2]), np.radians(TABLE_I[:, 3])
LOWER, UPPER = np.radians(TABLE_I[:, 4]), np.radians(TABLE_I[:, 5])
SOLVERS = ["pinv", "transpose", "dls", "lm", "mink", "ik-pid", "state-space"]


def dh_positions(q: np.ndarray) -> np.ndarray:
    """Tip (DH frame 6) positions of configurations ``(N, 6)`` by the DH product."""
    count = q.shape[0]
    t = np.broadcast_to(np.eye(4), (count, 4, 4)).copy()
    for i in range(6):
        th = q[:, i] + OFFSET[i]
        ct, st, ca, sa = np.cos(th), np.sin(th), math.cos(ALPHA[i]), math.sin(ALPHA[i])
        m = np.zeros((count, 4, 4))
        m[:, 0, 0], m[:, 0, 1], m[:, 0, 2], m[:, 0, 3] = ct, -st * ca, st * sa, A[i] * ct
        m[:, 1, 0], m[:, 1, 1], m[:, 1, 2], m[:, 1, 3] = st, ct * ca, -ct * sa, A[i] * st
        m[:, 2, 1], m[:, 2, 2], m[:, 2, 3] = sa, ca, D[i]
        m[:, 3, 3] = 1.0
        t = t @ m
    return t[:, :3, 3]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=100_000)
    args = parser.parse_args()
    chain = hik.load_chain(base="right_base", tip="right_flange")
    per = args.n // len(SOLVERS)
    tol = 1e-3
    opts = hik.SolveOptions(position_tolerance=tol, attempts=3, timeout=10.0)
    print(f"# {environment_info()}")
    print(f"# load average at start: {os.getloadavg()}")
    print(f"{'solver':<12} {'solves':>7} {'solved':>7} {'outside limits':>15} "
          f"{'claimed but DH rejects':>23} {'max DH err of successes mm':>27} {'wall s':>7}")  # fmt: skip
    total = bad_limits = bad_claims = 0
    for k, name in enumerate(SOLVERS):
        targets = hik.sample_targets(chain, per, seed=1000 + k)
        solver = hik.create_solver(name, chain)
        t0 = time.perf_counter()
        batch = solver.solve_batch(targets, options=opts)
        wall = time.perf_counter() - t0
        outside = int(
            np.count_nonzero(np.any((batch.q < LOWER - 1e-9) | (batch.q > UPPER + 1e-9), axis=1))
        )
        err = np.linalg.norm(dh_positions(batch.q) - targets.positions, axis=1)
        rejected = int(np.count_nonzero(batch.success & (err > tol + 1e-9)))
        worst = float(err[batch.success].max() * 1e3) if batch.successes else math.nan
        total += per
        bad_limits += outside
        bad_claims += rejected
        print(f"{name:<12} {per:>7} {batch.successes:>7} {outside:>15} {rejected:>23} "
              f"{worst:>27.6f} {wall:>7.1f}")  # fmt: skip
    print(f"total: {total} solves, {bad_limits} outside the limits, {bad_claims} claimed "
          f"successes the DH product rejects; load average at end: {os.getloadavg()}")  # fmt: skip


if __name__ == "__main__":
    main()
