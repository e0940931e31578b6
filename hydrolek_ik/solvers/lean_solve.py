"""The lean single solve of compiled solvers: :meth:`Solver.solve`'s loop with less Python.

A compiled attempt of a short solve takes a few microseconds, so the Python around it
(checks, objects per attempt, method calls) is most of a :meth:`~hydrolek_ik.solvers.
base.Solver.solve`. :func:`solve_lean` is that method's loop written out for the common
case, no collision checker and no trace: the same starts, seeded restarts, budget, FK
re-check (:meth:`~hydrolek_ik.solvers.base.Problem.check`, Pinocchio) and statuses as
:meth:`~hydrolek_ik.solvers.base.Solver._solve_checked`, with the attempt's outcome kept
in locals instead of a record per attempt. Tests compare both paths result for result.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from hydrolek_ik.model import FloatArray
from hydrolek_ik.results import Result, Status
from hydrolek_ik.solvers.base import Solver
from hydrolek_ik.solvers.compiled_kernels import clip_in_place
from hydrolek_ik.solvers.options import SolveOptions
from hydrolek_ik.solvers.problem import Attempt, Problem
from hydrolek_ik.targets import Target

_CONVERGED = Status.CONVERGED
_NUMERICAL = Status.NUMERICAL_ERROR


def solve_lean(
    solver: Solver,
    run: Callable[[Problem, FloatArray], Attempt],
    target: Target,
    start: FloatArray,
    opts: SolveOptions,
) -> Result:
    """:meth:`Solver._solve_checked` of ``solver`` with attempts ``run``, without collision
    checks and traces (see the module); ``start`` is not modified."""
    t0 = time.perf_counter()
    chain = solver.chain
    deadline = t0 + opts.timeout
    max_iter = opts.max_iterations or solver.default_max_iterations
    problem = Problem(chain, target, opts, max_iter, deadline)
    lower, upper = chain.lower, chain.upper
    tol_p, tol_r = problem.position_tolerance, problem.orientation_tolerance
    pose = problem.rotation is not None
    rng: np.random.Generator | None = None
    best_q = start
    best_status = _NUMERICAL
    best_pos = best_ori = best_score = math.inf
    best_extras: object = {}
    total = 0
    attempt = 0
    for attempt in range(1, opts.attempts + 1):
        if attempt == 1:
            first = start
        else:
            if rng is None:
                rng = np.random.default_rng(opts.seed)
            first = chain.random_configurations(1, rng)[0]
        q = first.copy()
        try:
            outcome = run(problem, q)
        except (FloatingPointError, np.linalg.LinAlgError, ArithmeticError):
            outcome = Attempt(_NUMERICAL, 0)
        status = outcome.status
        clip_in_place(q, lower, upper)
        pos, ori = problem.check(q)  # independent re-check by Pinocchio FK
        if not (math.isfinite(pos) and math.isfinite(ori)):  # NaN in q
            status, q = _NUMERICAL, first.copy()
            pos, ori = problem.check(q)
        total += int(outcome.iterations)
        if pos <= tol_p and (not pose or ori <= tol_r):  # solved: this attempt is the answer
            return Result(
                q=q,
                success=True,
                status=_CONVERGED,
                iterations=total,
                attempts=attempt,
                position_error=pos,
                orientation_error=ori if pose else None,
                time_s=time.perf_counter() - t0,
                solver=solver.name,
                extras=dict(outcome.extras),
            )
        if status is _CONVERGED:
            status = Status.RECHECK_FAILED
        score = pos + ori if pose else pos
        if attempt == 1 or score < best_score:
            best_q, best_status, best_pos, best_ori, best_score = q, status, pos, ori, score
            best_extras = outcome.extras
        if time.perf_counter() > deadline:
            if attempt < opts.attempts:
                best_status = Status.TIMEOUT
            break
    return Result(
        q=best_q,
        success=False,
        status=best_status,
        iterations=total,
        attempts=attempt,
        position_error=best_pos,
        orientation_error=best_ori if pose else None,
        time_s=time.perf_counter() - t0,
        solver=solver.name,
        extras=dict(best_extras),  # type: ignore[call-overload]
    )


__all__ = ["solve_lean"]
