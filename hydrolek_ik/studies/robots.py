"""The cross-robot study (``hydrolek-ik study-robots``): every solver on other arms.

For each arm of :data:`~hydrolek_ik.studies.robot_models.STUDY_ROBOTS` and each mode
(position targets, full-pose targets): ``n`` targets ``sample_targets(chain, n, seed)``
(uniform in-limit configurations, FK'd), one attempt each from mid-range, with

* the baselines ``pinv``, ``transpose``, ``dls``, ``lm``, ``mink`` (their defaults);
* the paper's solvers with their defaults on a chain that is not the HydroLek:
  ``ik-pid:scaled`` (the paper's gains with the length unit scaled by the arm's reach)
  and ``state-space:jacobian`` (``jacobian-pose`` for poses: ``B`` from the model);
* the paper's solvers **tuned on that arm** (``hydrolek_ik.tuning.tune``, one small
  budget per robot and solver, position targets, training and held-out sets disjoint
  from the ones measured here): ``ik-pid:tuned`` (also run on poses, with the gains tuned
  on positions) and ``state-space:tuned`` (position only: its ``B`` is ``n x 3``).

The tables and figures are :mod:`~hydrolek_ik.studies.robots_report`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hydrolek_ik.exceptions import HydrolekError, InvalidOption
from hydrolek_ik.model import Chain
from hydrolek_ik.parameters import save_parameter_file
from hydrolek_ik.solvers.base import SolveOptions
from hydrolek_ik.solvers.registry import create_solver
from hydrolek_ik.studies.robot_models import STUDY_ROBOTS, load_study_chain
from hydrolek_ik.targets import sample_targets
from hydrolek_ik.tuning import TuneConfig, tune

ROBOTS_FORMAT = "hydrolek-ik/robots@1"

#: Mode names.
MODES = ("position", "pose")

#: ``(label, solver, preset)`` per mode; ``tuned`` presets are the per-robot tuning files.
CONFIGS: dict[str, tuple[tuple[str, str, str | None], ...]] = {
    "position": (
        ("pinv", "pinv", None),
        ("transpose", "transpose", None),
        ("dls", "dls", None),
        ("lm", "lm", None),
        ("mink", "mink", None),
        ("ik-pid:scaled", "ik-pid", "scaled"),
        ("ik-pid:tuned", "ik-pid", "tuned"),
        ("state-space:jacobian", "state-space", "jacobian"),
        ("state-space:tuned", "state-space", "tuned"),
    ),
    "pose": (
        ("pinv", "pinv", None),
        ("transpose", "transpose", None),
        ("dls", "dls", None),
        ("lm", "lm", None),
        ("mink", "mink", None),
        ("ik-pid:scaled", "ik-pid", "scaled"),
        ("ik-pid:tuned", "ik-pid", "tuned"),
        ("state-space:jacobian-pose", "state-space", "jacobian-pose"),
    ),
}


@dataclass(frozen=True)
class RobotsConfig:
    """Settings of :func:`run_robots`.

    Attributes:
        robots: Names of :data:`STUDY_ROBOTS`.
        n: Targets per robot and mode.
        seed: Target seed.
        tolerance: Position tolerance [m].
        orientation_tolerance: Orientation tolerance [rad] (pose mode).
        timeout: Wall-clock limit per solve [s].
        tune: Tune ``ik-pid`` and ``state-space`` per robot (False: the tuned rows are
            left out).
        tune_budget: Objective evaluations of each tuning (CMA-ES).
        tune_train: Training targets of each tuning.
        tune_holdout: Held-out targets of each tuning.
        tune_time_limit: Wall-clock limit of each tuning [s].
    """

    robots: tuple[str, ...] = tuple(STUDY_ROBOTS)
    n: int = 1000
    seed: int = 0
    tolerance: float = 1e-3
    orientation_tolerance: float = 1e-3
    timeout: float = 2.0
    tune: bool = True
    tune_budget: int = 40
    tune_train: int = 300
    tune_holdout: int = 300
    tune_time_limit: float = 240.0

    def validate(self) -> None:
        """Raise :class:`InvalidOption` for out-of-range settings."""
        bad = [r for r in self.robots if r not in STUDY_ROBOTS]
        if bad or not self.robots:
            raise InvalidOption(f"robots must be among {', '.join(STUDY_ROBOTS)}; got {bad}")
        for name in ("n", "tune_budget", "tune_train", "tune_holdout"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise InvalidOption(f"{name} must be an integer >= 1; got {v!r}")
        for name in ("tolerance", "orientation_tolerance", "timeout", "tune_time_limit"):
            v = getattr(self, name)
            if not math.isfinite(v) or v <= 0:
                raise InvalidOption(f"{name} must be a finite number > 0; got {v!r}")


@dataclass
class RobotRun:
    """One robot: its chain's description, tuning records and one row per mode and solver."""

    name: str
    chain: dict[str, Any]
    urdf_changes: list[str]
    tuning: dict[str, Any] = field(default_factory=dict)
    rows: list[dict[str, Any]] = field(default_factory=list)


def _tune(
    chain: Chain, solver: str, config: RobotsConfig, out: Path, robot: str
) -> tuple[Path, dict[str, Any]]:
    """One small tuning run; the parameter file written and what the report keeps of it."""
    cfg = TuneConfig(
        solver=solver,
        optimizers=("cma",),
        budget=config.tune_budget,
        time_limit=config.tune_time_limit,
        seed=config.seed,
        train=config.tune_train,
        holdout=config.tune_holdout,
        tol=config.tolerance,
    )
    result = tune(chain, cfg)
    path = out / "tuned" / f"{robot}-{solver}.json"
    save_parameter_file(path, result.parameter_file(chain, "tuned", command=None))
    h, b = result.holdout, result.baseline_holdout
    return path, {
        "file": str(path.relative_to(out)),
        "strategy": result.space.strategy,
        "start_preset": result.space.base_preset,
        "budget": config.tune_budget,
        "evaluations": sum(r.evaluations for r in result.runs),
        "train": config.tune_train,
        "holdout": config.tune_holdout,
        "holdout_solved": h.successes,
        "start_holdout_solved": b.successes,
        "wall_time_s": round(result.wall_time_s, 1),
    }


def _row(
    chain: Chain, mode: str, label: str, solver_name: str, preset: str | None, config: RobotsConfig
) -> dict[str, Any]:
    """One solver on one robot and mode: counts, iterations, times (or why it did not run)."""
    row: dict[str, Any] = {"mode": mode, "solver": label, "n": config.n}
    try:
        solver = create_solver(solver_name, chain, preset)
    except HydrolekError as exc:
        return {**row, "note": f"not run: {str(exc).splitlines()[0]}"}
    targets = sample_targets(chain, config.n, config.seed, orientation=mode == "pose")
    options = SolveOptions(
        position_tolerance=config.tolerance,
        orientation_tolerance=config.orientation_tolerance,
        timeout=config.timeout,
    )
    try:
        solver.solve(targets[0], options=options)  # warm-up (a compiled kernel's first call)
        t0 = time.perf_counter()
        batch = solver.solve_batch(targets, options=options)
        wall = time.perf_counter() - t0
    except HydrolekError as exc:
        return {**row, "note": f"not run: {str(exc).splitlines()[0]}"}
    ok = np.asarray(batch.success, dtype=bool)
    its = np.asarray(batch.iterations, dtype=float)
    times = np.asarray(batch.time_s, dtype=float)
    return {
        **row,
        "preset": solver.preset,
        "solved": int(ok.sum()),
        "median_iterations": float(np.median(its[ok])) if ok.any() else None,
        "median_time_ms": float(1e3 * np.median(times)),
        "p95_time_ms": float(1e3 * np.percentile(times, 95)),
        "mean_time_ms": float(1e3 * times.mean()),
        "wall_s": wall,
        "note": "",
    }


def run_robot(
    name: str, config: RobotsConfig, out: Path, say: Callable[[str], None] = lambda _m: None
) -> RobotRun:
    """One robot: its tunings (if any), then every configuration of every mode."""
    chain, changes = load_study_chain(name)
    run = RobotRun(
        name=name,
        chain={"robot": chain.robot.name, "base": chain.base_frame, "tip": chain.tip_frame,
               "joints": chain.n, "reach_m": round(chain.reach, 4)},
        urdf_changes=changes,
    )  # fmt: skip
    tuned: dict[str, str] = {}
    if config.tune:
        for solver in ("ik-pid", "state-space"):
            t0 = time.perf_counter()
            try:
                path, info = _tune(chain, solver, config, out, name)
            except HydrolekError as exc:
                run.tuning[solver] = {"error": str(exc).splitlines()[0]}
                say(f"  {name}: tuning {solver} failed: {exc}")
                continue
            tuned[solver] = str(path)
            run.tuning[solver] = info
            say(f"  {name}: tuned {solver} in {time.perf_counter() - t0:.0f} s "
                f"(held-out {info['holdout_solved']}/{info['holdout']})")  # fmt: skip
    for mode in MODES:
        for label, solver, preset in CONFIGS[mode]:
            if preset == "tuned":
                if solver not in tuned:
                    continue
                preset = tuned[solver]
            row = _row(chain, mode, label, solver, preset, config)
            if label == "ik-pid:tuned" and mode == "pose":
                row["note"] = (row.get("note") or "") + "gains tuned on position targets"
            run.rows.append(row)
            say(f"  {name} {mode} {label}: {row.get('solved', '-')}/{config.n}")
    return run
