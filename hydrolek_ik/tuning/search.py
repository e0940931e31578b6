"""One optimiser's search: nevergrad ask/tell on the training score, in one or two stages."""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np

from hydrolek_ik.exceptions import UsageError
from hydrolek_ik.model import Chain, FloatArray
from hydrolek_ik.solvers.base import Solver
from hydrolek_ik.targets import TargetSet
from hydrolek_ik.tuning.config import OPTIMIZERS, OptimizerRun, Progress, TuneConfig
from hydrolek_ik.tuning.objective import Score, evaluate
from hydrolek_ik.tuning.space import SearchSpace, build_solver

#: Share of an optimiser's budget (and of its time) spent on the first stage of a
#: two-stage search space (:attr:`SearchSpace.stage_dimension`).
FIRST_STAGE_SHARE = 0.5


def run_optimizer(
    name: str,
    solver_cls: type[Solver],
    chain: Chain,
    space: SearchSpace,
    training: TargetSet,
    config: TuneConfig,
    deadline: float,
    seed: int,
    progress: Progress | None,
    first_stage_training: TargetSet | None = None,
) -> OptimizerRun:
    """One optimiser's search (two stages when the space has a ``stage_dimension``).

    ``first_stage_training`` (default: ``training``) is what the first stage is scored
    on: :func:`~hydrolek_ik.tuning.tune` passes the uniform training targets alone.
    """
    import nevergrad as ng

    d = space.dimension

    def make(dim: int, init: FloatArray, budget: int, stage_seed: int) -> Any:
        param = ng.p.Array(init=init, lower=-1.0, upper=1.0)
        param.set_mutation(sigma=0.3)
        param.random_state = np.random.RandomState(stage_seed)
        opt = ng.optimizers.registry[OPTIMIZERS[name]](parametrization=param, budget=budget)
        opt.suggest(init)  # the start point is the first candidate
        return opt

    staged = space.stage_dimension is not None and 0 < space.stage_dimension < d
    with warnings.catch_warnings():
        # cma warns when a suggested point (our start point) is told out of order.
        warnings.filterwarnings("ignore", message=".*orphanated injected solution")
        if not staged or config.budget < 2:
            opt = make(d, np.zeros(d), config.budget, seed)
            return _search(
                opt, name, solver_cls, chain, space, training, config, deadline, progress
            )
        d1 = int(space.stage_dimension or 0)
        b1 = max(1, round(FIRST_STAGE_SHARE * config.budget))
        now = time.perf_counter()
        first = _search(
            make(d1, np.zeros(d1), b1, seed),
            name,
            solver_cls,
            chain,
            space,
            training if first_stage_training is None else first_stage_training,
            config,
            now + FIRST_STAGE_SHARE * (deadline - now),
            progress,
            budget=b1,
            embed=lambda v: np.concatenate([v, np.zeros(d - d1)]),
            label=f"{name} stage 1/2",
        )
        if first.train is None:
            return first
        second = _search(
            make(d, first.best_u.copy(), config.budget - b1, seed + 7919),
            name,
            solver_cls,
            chain,
            space,
            training,
            config,
            deadline,
            progress,
            budget=config.budget - b1,
            label=f"{name} stage 2/2",
        )
        if first_stage_training is not None and first_stage_training is not training:
            # The stages were scored on different targets: stage 2 (which starts from
            # stage 1's best, so never ends worse on the full set) decides.
            best = second if second.train is not None else first
        else:
            better = second.train is not None and second.train.score <= first.train.score
            best = second if better else first
        return OptimizerRun(
            optimizer=name,
            evaluations=first.evaluations + second.evaluations,
            wall_time_s=first.wall_time_s + second.wall_time_s,
            best_u=best.best_u,
            train=best.train,
            history=first.history + [(first.evaluations + e, v) for e, v in second.history],
            stopped="time-limit" if "time-limit" in (first.stopped, second.stopped) else "budget",
        )


def _search(
    opt: Any,
    name: str,
    solver_cls: type[Solver],
    chain: Chain,
    space: SearchSpace,
    training: TargetSet,
    config: TuneConfig,
    deadline: float,
    progress: Progress | None,
    budget: int | None = None,
    embed: Callable[[FloatArray], FloatArray] | None = None,
    label: str | None = None,
) -> OptimizerRun:
    """Ask/tell ``opt`` for ``budget`` evaluations (default ``config.budget``).

    ``embed`` maps the optimiser's point to the full ``u`` (a first stage searching a
    subspace); ``label`` names the optimiser in progress messages.
    """
    d = space.dimension
    budget = config.budget if budget is None else budget
    label = name if label is None else label
    t0 = time.perf_counter()
    best_u = np.zeros(d)
    best: Score | None = None
    history: list[tuple[int, float]] = []
    stopped = "budget"
    last_report = 0.0
    evals = 0
    for evals in range(1, budget + 1):
        if time.perf_counter() > deadline:
            stopped = "time-limit"
            evals -= 1
            break
        cand = opt.ask()
        u = np.asarray(cand.value, dtype=float)
        if embed is not None:
            u = np.asarray(embed(u), dtype=float)
        try:
            solver = build_solver(solver_cls, chain, space, u)
            score = evaluate(
                solver,
                training,
                config.tol,
                config.cap,
                abandon_above=math.inf if best is None else best.score,
                deadline=deadline,
            )
            value = score.score
        except UsageError:
            score, value = None, math.inf
        if score is not None and score.cut_short:  # the deadline interrupted it
            stopped = "time-limit"
            evals -= 1
            break
        opt.tell(cand, value if math.isfinite(value) else 1e12)
        if score is not None and score.complete and (best is None or value < best.score):
            best, best_u = score, u.copy()
            history.append((evals, value))
        now = time.perf_counter()
        if progress is not None and (now - last_report > 2.0 or evals == budget):
            last_report = now
            b = best
            progress(
                f"[{label}] eval {evals}/{budget}  best: "
                + (
                    f"{b.successes}/{b.count} ok, median {b.median_iterations:.0f} it, "
                    f"score {b.score:.1f}"
                    if b is not None
                    else "-"
                )
                + f"  ({now - t0:.0f} s)"
            )
    # best stays None when no evaluation completed before the deadline: tune() decides.
    return OptimizerRun(
        optimizer=name,
        evaluations=evals,
        wall_time_s=time.perf_counter() - t0,
        best_u=best_u,
        train=best,
        history=history,
        stopped=stopped,
    )
