"""The whole tuning run (:func:`tune`): set-up, every optimiser's search, held-out scoring.

Every phase runs against one wall-clock deadline; the winner is the best training
score and only then is anything scored on the held-out targets.
"""

from __future__ import annotations

import math
import time

import numpy as np

from hydrolek_ik.exceptions import UsageError
from hydrolek_ik.model import Chain
from hydrolek_ik.solvers.registry import get_solver_class
from hydrolek_ik.targets import TargetSet
from hydrolek_ik.tuning.config import OptimizerRun, Progress, TuneConfig, TuneResult
from hydrolek_ik.tuning.objective import Score, evaluate
from hydrolek_ik.tuning.search import SearchJob, run_optimizer
from hydrolek_ik.tuning.space import build_solver
from hydrolek_ik.tuning.spaces import search_space
from hydrolek_ik.tuning.splits import HOLDOUT_SEED_OFFSET, split_targets


def tune(chain: Chain, config: TuneConfig, progress: Progress | None = None) -> TuneResult:
    """Tune ``config.solver`` on ``chain`` (the method: ``docs/tuning.md``).

    Every phase runs against one deadline, ``config.time_limit`` seconds after the call:
    the start point's training evaluation, the searches (stopped early to leave an
    estimated reserve for the held-out scoring) and the held-out scoring (the winner's
    first); evaluations the deadline interrupts are marked ``cut_short``.

    Args:
        chain: Chain to tune for.
        config: Settings (validated here).
        progress: Called with one-line progress messages (e.g. print to stderr).

    Raises:
        UsageError: Invalid settings, unknown solver/strategy/optimiser, or a time limit
            too short for any optimiser to complete one evaluation (or for the winner's
            held-out scoring to score a single target); the message says how long one
            evaluation takes.
    """
    config.validate()
    import nevergrad  # noqa: F401  (imported before the clock starts: ~1 s, once)

    t_start = time.perf_counter()
    final = t_start + config.time_limit
    space = search_space(config.solver, chain, config.strategy, config.parameterisation)
    config.strategy = space.strategy
    solver_cls = get_solver_class(config.solver)
    training, held_out = split_targets(
        chain, config.train, config.holdout, config.seed, config.boundary_train
    )

    def say(msg: str) -> None:
        if progress is not None:
            progress(msg)

    say(
        f"tuning {config.solver} ({space.strategy}: {space.description}) on {chain.robot.name} "
        f"{chain.base_frame}->{chain.tip_frame}; train {len(training)} targets (seed "
        f"{config.seed}"
        + (f"; {config.boundary_train} near the boundary" if config.boundary_train else "")
        + f"), held-out {config.holdout} (seed {config.seed + HOLDOUT_SEED_OFFSET}); "
        f"time limit {config.time_limit:g} s"
    )
    start_solver = build_solver(solver_cls, chain, space, np.zeros(space.dimension))
    baseline_train = evaluate(start_solver, training, config.tol, config.cap, deadline=final)
    if baseline_train.cut_short:
        raise UsageError(_too_short(config, baseline_train, time.perf_counter() - t_start))
    say(
        f"start point: train {baseline_train.successes}/{baseline_train.count}, median "
        f"{baseline_train.median_iterations:.0f} it ({baseline_train.elapsed_s:.1f} s)"
    )
    # Leave time for the held-out evaluations (start point and every optimiser's best);
    # held-out solves may run longer than training ones (their iteration cap), hence 3x.
    per_target = max(baseline_train.mean_time_ms, 0.5) / 1000.0
    holdout_estimate = 3.0 * per_target * config.holdout * (1 + len(config.optimizers))
    reserve = min(0.3 * config.time_limit, holdout_estimate)
    deadline = final - reserve
    # A two-stage space searches its first stage on the uniform training targets alone.
    uniform = (
        TargetSet(training.positions[: config.train], seed=config.seed)
        if config.boundary_train
        else None
    )
    runs: list[OptimizerRun] = []
    for i, name in enumerate(config.optimizers):
        remaining = len(config.optimizers) - i
        share = (deadline - time.perf_counter()) / remaining
        job = SearchJob(
            name,
            solver_cls,
            chain,
            space,
            training,
            config,
            time.perf_counter() + share,
            progress,
        )
        run = run_optimizer(job, config.seed + i, first_stage_training=uniform)
        runs.append(run)
        t = run.train
        say(
            f"[{name}] done: {run.evaluations} evaluations in {run.wall_time_s:.0f} s "
            f"({run.stopped}); "
            + (
                f"train {t.successes}/{t.count}, median {t.median_iterations:.0f} it"
                if t is not None
                else "no evaluation completed"
            )
        )
    completed = [r for r in runs if r.train is not None]
    if not completed:
        raise UsageError(
            _too_short(config, baseline_train, time.perf_counter() - t_start, reserve=reserve)
        )
    winner = min(completed, key=lambda r: _train_score(r))
    hold_cap = config.holdout_cap
    # The winner's held-out score goes into the file: score it first.
    ordered = [winner, *(r for r in completed if r is not winner)]
    winner.holdout = evaluate(
        build_solver(solver_cls, chain, space, winner.best_u),
        held_out,
        config.tol,
        hold_cap,
        deadline=final,
    )
    if winner.holdout.count == 0:
        raise UsageError(
            f"time limit of {config.time_limit:g} s is too short (--time-limit): the search "
            f"left no time to score the winner on a single held-out target; one training "
            f"evaluation takes about {baseline_train.elapsed_s:.1f} s and the held-out "
            f"scoring about {holdout_estimate:.1f} s"
        )
    baseline_holdout = evaluate(start_solver, held_out, config.tol, hold_cap, deadline=final)
    for run in ordered:
        if run is not winner:
            run.holdout = evaluate(
                build_solver(solver_cls, chain, space, run.best_u),
                held_out,
                config.tol,
                hold_cap,
                deadline=final,
            )
        ho = run.holdout
        if ho is None:  # set above; keeps mypy happy
            raise RuntimeError("run has no held-out score")
        say(
            f"[{run.optimizer}] held-out {ho.successes}/{ho.count}, median "
            f"{ho.median_iterations:.0f} it, p95 {ho.p95_iterations:.0f} it"
            + (" (cut short by the time limit)" if ho.cut_short else "")
        )
    best_solver = build_solver(solver_cls, chain, space, winner.best_u)
    say(
        f"winner: {winner.optimizer} (best training score); start point held-out "
        f"{baseline_holdout.successes}/{baseline_holdout.count}"
        + (" (cut short by the time limit)" if baseline_holdout.cut_short else "")
    )
    return TuneResult(
        config=config,
        space=space,
        params=best_solver.parameters_dict(),
        winner=winner.optimizer,
        runs=runs,
        baseline_train=baseline_train,
        baseline_holdout=baseline_holdout,
        holdout=winner.holdout,
        wall_time_s=time.perf_counter() - t_start,
        train_seed=config.seed,
        holdout_seed=config.seed + HOLDOUT_SEED_OFFSET,
    )


def _train_score(run: OptimizerRun) -> float:
    return math.inf if run.train is None else run.train.score


def _too_short(
    config: TuneConfig, baseline: Score, used_s: float, reserve: float | None = None
) -> str:
    """The message of a time limit that let no optimiser complete an evaluation."""
    n_train = config.train + config.boundary_train
    head = (
        f"time limit of {config.time_limit:g} s is too short (--time-limit): no optimiser "
        f"completed an evaluation"
    )
    if baseline.cut_short:
        if baseline.count:
            per_eval = baseline.elapsed_s / baseline.count * n_train
            return (
                f"{head}; the start point's evaluation was cut short after "
                f"{baseline.count} of {n_train} training targets, so one evaluation "
                f"takes about {per_eval:.1f} s; allow several times that per optimiser"
            )
        return (
            f"{head}; {used_s:.2f} s went on set-up and not one training solve finished, "
            f"so one evaluation of {n_train} targets takes longer than the whole limit"
        )
    per_eval = baseline.elapsed_s
    suggested = used_s + len(config.optimizers) * 2.0 * per_eval + (reserve or 0.0)
    return (
        f"{head}; one evaluation of the {n_train} training targets takes about "
        f"{per_eval:.1f} s and {reserve or 0.0:.1f} s are kept for the held-out scoring; "
        f"allow well over {suggested:.0f} s"
    )
