"""Reproduce the paper's case study (section 6) on the bundled model and write ``report.md``.

What runs (``reproduce(out_dir)``; ``quick=True`` shrinks every part for tests):

1. **One sweep** (:func:`hydrolek_ik.sweep.run_sweep`) over ``n`` targets sampled
   uniformly in joint space within the limits (``numpy.random.default_rng(seed)``, FK'd),
   every solve from mid-range of the limits, at the paper's tolerances 5, 2, 1 and 0.1 mm,
   with the solvers of Table II (``pinv``, ``transpose``, ``dls``, ``ik-pid``,
   ``state-space``) plus ``mink``, and the configurations of sections 6.1-6.2
   (``ik-pid:paper-p`` = Kp 0.02 alone, ``ik-pid:paper`` = tuned gains,
   ``state-space:paper`` = hand-tuned matrices, ``state-space:tuned`` = optimised, when a
   ``tuned`` preset exists, and ``state-space:jacobian`` = the model-derived matrices).
2. **The single goal (-10, 50, -20)** of Figs. 4 and 5: a dense search (FK of many uniform
   configurations, then bounded least squares from the nearest ones) over every signed
   axis permutation of the goal read in mm and in cm. None is reachable within 1 mm, so
   the figures use a documented reachable substitute (:func:`substitute_goal`).
3. **Figs. 4 and 5** (error against iteration), **Fig. 6** (workspace with the state-space
   solver's failures), success and time charts.
4. **Section 6.4**: the planar arm (bundled ``planar_3dof``) from q = 0, tip (6, 0, 0),
   to (5, 0, 0): the Jacobian methods stall, ``state-space:paper-planar`` converges.

Every number in the report is computed in the run; the paper's numbers are constants
here, quoted beside ours.
"""

from __future__ import annotations

import itertools
import json
import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hydrolek_ik import plots
from hydrolek_ik.environment import environment_info
from hydrolek_ik.exceptions import HydrolekError, UsageError
from hydrolek_ik.model import Chain, FloatArray, RobotModel
from hydrolek_ik.solvers.base import SolveOptions, Solver
from hydrolek_ik.solvers.registry import create_solver, discover
from hydrolek_ik.sweep import SolverSpec, SweepSummary, figures, run_sweep
from hydrolek_ik.targets import Target, TargetSet, sample_targets

# ---------------------------------------------------------------------------- the paper's numbers
#: The single goal of sections 6.1-6.2, as printed (units not stated; read as mm or cm).
PAPER_GOAL = (-10.0, 50.0, -20.0)
#: Table II: ms per solve at 5, 2, 1, 0.1 mm (None = N/A in the paper).
PAPER_TABLE2: dict[str, tuple[float | None, ...]] = {
    "pinv": (0.823, 1.115, 1.368, 1.727),
    "transpose": (0.951, 1.327, 1.602, 2.391),
    "dls": (1.091, 1.524, 1.780, 2.538),
    "ik-pid": (16.258, 16.231, 16.147, None),
    "state-space": (0.604, 0.763, 0.875, 1.310),
}
PAPER_TOLERANCES = (5e-3, 2e-3, 1e-3, 1e-4)
#: Success counts of 1000 at 1 mm (sections 6.1, 6.2).
PAPER_COUNTS = {
    "ik-pid:paper-p": 960,
    "ik-pid:paper": 994,
    "state-space:paper": 665,
    "state-space:tuned": 993,
}
#: Section 6.4: the paper's planar answer [deg].
PAPER_PLANAR_ANSWER_DEG = (47.6, -60.0, -18.8)
PLANAR_TARGET = (5.0, 0.0, 0.0)
#: Fig. 4 gains (Ki = Kd = 0): dashed, thin, thick.
FIG4_GAINS = (0.0848, 0.0847, 0.02)
#: Where the substitute goal sits between the boundary point nearest the paper's goal
#: (fraction 0) and mid-range of the limits (fraction 1), in joint space.
SUBSTITUTE_FRACTION = 0.25

TABLE2_SOLVERS = ("pinv", "transpose", "dls", "ik-pid", "state-space", "mink")


@dataclass(frozen=True)
class Budget:
    """Sizes of the reproduction (full or ``--quick``)."""

    n: int
    tolerances: tuple[float, ...]
    search_samples: int
    refine_starts: int
    kp_scan: tuple[float, ...]
    cloud: int


FULL = Budget(
    n=1000,
    tolerances=PAPER_TOLERANCES,
    search_samples=1_000_000,
    refine_starts=8,
    kp_scan=tuple(float(f"{v:.4g}") for v in np.geomspace(0.005, 2.0, 24)),
    cloud=6000,
)
QUICK = Budget(
    n=12,
    tolerances=(5e-3, 1e-3),
    search_samples=20_000,
    refine_starts=2,
    kp_scan=(0.01, 0.02, 0.0847, 0.0848, 0.3),
    cloud=1500,
)


@dataclass
class ReproduceResult:
    """What :func:`reproduce` returns: the report path, the numbers, the wall time."""

    report: Path
    data: dict[str, Any]
    elapsed_s: float


# ---------------------------------------------------------------------------- availability
def _available_presets(name: str, chain: Chain) -> tuple[Solver | None, list[str], str | None]:
    info = discover().get(name)
    if info is None or info.cls is None:
        return None, [], "not registered" if info is None else f"failed to load: {info.error}"
    try:
        solver = create_solver(name, chain)
    except HydrolekError as exc:
        return None, [], f"cannot handle this chain: {exc}"
    return solver, list(solver.available_presets()), None


def plan_specs(chain: Chain) -> tuple[list[SolverSpec], dict[str, str], dict[str, Any]]:
    """Solver specs to sweep, the reasons some are missing, and the optimised stand-in.

    Returns:
        ``(specs, missing, info)``; ``missing`` maps a wanted label to why it is absent,
        ``info`` says which state-space preset plays the optimised system.
    """
    specs: list[SolverSpec] = []
    missing: dict[str, str] = {}
    wanted: list[tuple[str, str | None]] = [
        ("pinv", None),
        ("transpose", None),
        ("dls", None),
        ("ik-pid", "paper"),
        ("ik-pid", "paper-p"),
        ("state-space", "paper"),
        ("state-space", "tuned"),
        ("state-space", "jacobian"),
        ("mink", None),
        ("lm", None),
    ]
    cache: dict[str, tuple[Solver | None, list[str], str | None]] = {}
    for name, preset in wanted:
        if name not in cache:
            cache[name] = _available_presets(name, chain)
        solver, presets, why = cache[name]
        label = SolverSpec(name, preset).label
        if solver is None:
            missing[label] = why or "unavailable"
        elif preset is not None and preset not in presets:
            missing[label] = f"no preset {preset!r} yet (presets: {', '.join(presets)})"
        else:
            specs.append(SolverSpec(name, preset))
    labels = [s.label for s in specs]
    optimised = next(
        (x for x in ("state-space:tuned", "state-space:jacobian") if x in labels), None
    )
    return specs, missing, {"optimised": optimised}


# ---------------------------------------------------------------------------- the single goal
def _readings() -> list[tuple[str, tuple[int, ...], tuple[int, ...]]]:
    """Every signed axis permutation: (description, permutation, signs)."""
    names = ("a", "b", "c")
    out = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1, -1), repeat=3):
            parts = [
                f"{axis}={'-' if s < 0 else ''}{names[p]}"
                for axis, p, s in zip("xyz", perm, signs, strict=True)
            ]
            out.append((", ".join(parts), perm, signs))
    return out


def _refine(chain: Chain, goal: FloatArray, q0: FloatArray) -> tuple[float, FloatArray]:
    """Bounded least squares ``min |fk(q) - goal|`` from ``q0``; (distance [m], q)."""
    try:
        from scipy.optimize import least_squares
    except ImportError:  # scipy comes with mink's qpsolvers; fall back to DLS otherwise
        res = create_solver("dls", chain).solve(
            goal, q0=q0, options=SolveOptions(position_tolerance=1e-9, max_iterations=3000)
        )
        return float(res.position_error), np.asarray(res.q)

    lo, hi = np.asarray(chain.lower), np.asarray(chain.upper)
    span = np.maximum(hi - lo, 1e-12)

    def residual(q: FloatArray) -> FloatArray:
        return np.asarray(chain.fk_position(q) - goal)

    def jac(q: FloatArray) -> FloatArray:
        return np.asarray(chain.jacobian(q)[:3])

    x0 = np.clip(q0, lo + 1e-9 * span, hi - 1e-9 * span)
    sol = least_squares(
        residual, x0, jac=jac, bounds=(lo, hi), xtol=1e-14, ftol=1e-14, gtol=1e-14, max_nfev=2000
    )
    q = np.clip(sol.x, lo, hi)
    return float(np.linalg.norm(residual(q))), q


def search_goal_readings(
    chain: Chain,
    goal: Sequence[float] = PAPER_GOAL,
    units: Sequence[tuple[str, float]] = (("mm", 1e-3), ("cm", 1e-2)),
    samples: int = 1_000_000,
    refine_starts: int = 8,
    seed: int = 1,
) -> list[dict[str, Any]]:
    """Closest approach of the tip to every reading of the paper's single goal.

    Samples ``samples`` configurations uniformly within the limits, and for each reading
    (unit x signed axis permutation of ``goal`` = (a, b, c)) refines the ``refine_starts``
    nearest samples by bounded least squares.

    Returns:
        One dictionary per reading, nearest first: ``unit``, ``reading``, ``goal_m``,
        ``distance_m``, ``q_nearest`` [rad], ``paper_frame`` (True for the y-up frame
        reading x=a, y=-c, z=b, i.e. paper axes = (x, z, -y) of the DH base frame).
    """
    rng = np.random.default_rng(seed)
    chunk = 100_000
    qs_parts, ps_parts = [], []
    left = samples
    while left > 0:
        m = min(chunk, left)
        q = chain.random_configurations(m, rng)
        qs_parts.append(q)
        ps_parts.append(chain.fk_batch(q)[:, :3, 3])
        left -= m
    qs = np.concatenate(qs_parts)
    ps = np.concatenate(ps_parts)
    g = np.asarray(goal, dtype=float)
    out = []
    for unit, scale in units:
        for desc, perm, signs in _readings():
            v = np.array([signs[j] * g[perm[j]] for j in range(3)]) * scale
            d2 = np.einsum("ij,ij->i", ps - v, ps - v)
            k = min(refine_starts, len(d2))
            nearest = np.argpartition(d2, k - 1)[:k]
            best_d, best_q = (
                math.sqrt(float(d2[nearest].min())),
                qs[nearest[np.argmin(d2[nearest])]],
            )
            for i in nearest:
                dist, q = _refine(chain, v, qs[i])
                if dist < best_d:
                    best_d, best_q = dist, q
            out.append(
                {
                    "unit": unit,
                    "reading": desc,
                    "goal_m": v.tolist(),
                    "distance_m": best_d,
                    "q_nearest": np.asarray(best_q).tolist(),
                    "paper_frame": perm == (0, 2, 1) and signs == (1, -1, 1),
                }
            )
    out.sort(key=lambda r: r["distance_m"])
    return out


def substitute_goal(chain: Chain, nearest_q: Sequence[float]) -> tuple[FloatArray, FloatArray]:
    """The documented reachable stand-in for the paper's goal: ``(position [m], q)``.

    ``q = q* + SUBSTITUTE_FRACTION (q_mid - q*)`` where ``q*`` is the configuration closest
    to the nearest reading of the goal (on the joint-limit boundary): a point near the
    paper's goal but strictly inside the limits.
    """
    q_star = np.asarray(nearest_q, dtype=float)
    q = q_star + SUBSTITUTE_FRACTION * (chain.mid_configuration - q_star)
    return np.asarray(chain.fk_position(q)).copy(), q


# ---------------------------------------------------------------------------- figures 4, 5
def _kp_param(solver_cls_fields: Sequence[str]) -> dict[str, str] | None:
    low = {f.lower(): f for f in solver_cls_fields}
    if all(k in low for k in ("kp", "ki", "kd")):
        return {"kp": low["kp"], "ki": low["ki"], "kd": low["kd"]}
    return None


def _trace(solver: Solver, goal: FloatArray, start: FloatArray, tol: float) -> tuple[Any, Any]:
    res = solver.solve(
        Target(goal), q0=start, options=SolveOptions(position_tolerance=tol, record_trace=True)
    )
    trace = np.zeros((0, 2)) if res.trace is None else np.asarray(res.trace)
    return res, trace


def _res_dict(res: Any) -> dict[str, Any]:
    return {
        "success": bool(res.success),
        "status": res.status.value,
        "iterations": int(res.iterations),
        "position_error_m": float(res.position_error),
    }


def figure4(
    chain: Chain,
    goals: Sequence[tuple[str, FloatArray]],
    start: FloatArray,
    out: Path,
    tol: float,
    kp_scan: Sequence[float],
) -> dict[str, Any]:
    """Fig. 4: IK-PID with Ki = Kd = 0 and Kp = 0.0848, 0.0847, 0.02 (plus the tuned gains)."""
    solver0, presets, why = _available_presets("ik-pid", chain)
    if solver0 is None:
        return {"pending": f"ik-pid {why}"}
    import dataclasses

    names = _kp_param([f.name for f in dataclasses.fields(solver0.Params)])
    if names is None:
        return {"pending": "ik-pid has no kp/ki/kd parameters"}
    styles = [
        {"linestyle": "--", "linewidth": 1.4, "color": "tab:red", "zorder": 4},
        {"linestyle": "-", "linewidth": 0.8, "color": "tab:blue"},
        {"linestyle": "-", "linewidth": 2.6, "color": "k"},
    ]
    panels, runs = [], []
    zero = {names["ki"]: 0.0, names["kd"]: 0.0}
    for title, goal in goals:
        series = []
        for kp, style in zip(FIG4_GAINS, styles, strict=True):
            solver = create_solver("ik-pid", chain, None, **{names["kp"]: kp, **zero})
            res, tr = _trace(solver, goal, start, tol)
            runs.append({"goal": title, "kp": kp, "ki": 0.0, "kd": 0.0, **_res_dict(res)})
            series.append(
                plots.TraceSeries(f"Kp = {kp:g}, Ki = Kd = 0: {res.status.value}", tr, style)
            )
        tuned = create_solver("ik-pid", chain, "paper" if "paper" in presets else None)
        res, tr = _trace(tuned, goal, start, tol)
        p = tuned.params
        label = f"tuned Kp = {getattr(p, names['kp']):g}, Ki = {getattr(p, names['ki']):g}, Kd = {getattr(p, names['kd']):g}"
        runs.append({"goal": title, "preset": tuned.preset, **_res_dict(res)})
        series.append(
            plots.TraceSeries(
                f"{label}: {res.status.value}", tr, {"color": "tab:green", "linestyle": "-."}
            )
        )
        panels.append(plots.TracePanel(title, series, tol, "iteration (pass over the six joints)"))
    path = plots.plot_traces(
        panels,
        out / "fig4_ik_pid_gains.png",
        "Fig. 4 counterpart: IK-PID end-effector error (start: mid-range)",
    )
    scan = []
    goal = goals[0][1]
    for kp in kp_scan:
        solver = create_solver("ik-pid", chain, None, **{names["kp"]: kp, **zero})
        res = solver.solve(Target(goal), q0=start, options=SolveOptions(position_tolerance=tol))
        scan.append({"kp": kp, **_res_dict(res)})
    return {"figure": path.name, "runs": runs, "kp_scan": scan}


def figure5(
    chain: Chain,
    goals: Sequence[tuple[str, FloatArray]],
    start: FloatArray,
    out: Path,
    tol: float,
    optimised: str | None,
) -> dict[str, Any]:
    """Fig. 5: state-space error, hand-tuned (upper) and optimised or stand-in (lower)."""
    solver0, presets, why = _available_presets("state-space", chain)
    if solver0 is None or "paper" not in presets:
        return {"pending": f"state-space paper preset unavailable ({why or presets})"}
    rows = [("paper", "hand-tuned matrices (preset paper)")]
    if optimised is not None:
        preset = optimised.partition(":")[2]
        what = (
            "optimised (preset tuned)"
            if preset == "tuned"
            else (f"preset {preset}: model-derived stand-in, PSO-tuned preset pending")
        )
        rows.append((preset, what))
    panels, runs = [], []
    colors = ["tab:blue", "tab:orange", "tab:green"]
    for preset, what in rows:
        solver = create_solver("state-space", chain, preset)
        series = []
        for (title, goal), color in zip(goals, colors, strict=False):
            res, tr = _trace(solver, goal, start, tol)
            runs.append({"goal": title, "preset": preset, **_res_dict(res)})
            series.append(
                plots.TraceSeries(
                    f"{title}: {res.status.value}, {res.iterations} it.", tr, {"color": color}
                )
            )
        panels.append(plots.TracePanel(f"state-space, {what}", series, tol, "iteration"))
    path = plots.plot_traces(
        panels,
        out / "fig5_state_space.png",
        "Fig. 5 counterpart: state-space end-effector error (start: mid-range)",
    )
    return {"figure": path.name, "runs": runs}


# ---------------------------------------------------------------------------- section 6.4
def singularity_case(out: Path, tolerances: Sequence[float] = (1e-3, 0.02)) -> dict[str, Any]:
    """Section 6.4 on the bundled planar arm: from q = 0 (tip (6, 0, 0)) to (5, 0, 0)."""
    from hydrolek_ik.description import bundled_urdf

    try:
        chain = RobotModel.load(bundled_urdf("planar_3dof")).chain("base_link", "tool0")
    except HydrolekError as exc:
        return {"pending": f"planar_3dof unavailable: {exc}"}
    q0 = np.zeros(chain.n)
    goal = np.array(PLANAR_TARGET)
    wanted = [("transpose", None), ("pinv", None), ("dls", None), ("state-space", "paper-planar")]
    styles: list[dict[str, Any]] = [
        {"marker": "o", "markersize": 9, "linestyle": "-", "fillstyle": "none"},
        {"marker": "s", "markersize": 6, "linestyle": "--"},
        {"marker": "x", "markersize": 6, "linestyle": ":"},
        {"linewidth": 2.0},
    ]
    runs: list[dict[str, Any]] = []
    series: list[plots.TraceSeries] = []
    for (name, preset), style in zip(wanted, styles, strict=True):
        solver0, presets, why = _available_presets(name, chain)
        label = SolverSpec(name, preset).label
        if solver0 is None or (preset is not None and preset not in presets):
            runs.append({"solver": label, "pending": why or f"no preset {preset}"})
            continue
        solver = create_solver(name, chain, preset)
        for tol in tolerances:
            res = solver.solve(
                Target(goal), q0=q0, options=SolveOptions(position_tolerance=tol, record_trace=True)
            )
            tip = chain.fk_position(res.q)
            runs.append(
                {
                    "solver": label,
                    "tolerance_m": tol,
                    **_res_dict(res),
                    "q_deg": np.degrees(res.q).tolist(),
                    "tip_m": np.asarray(tip).tolist(),
                }
            )
            if tol == tolerances[0] and res.trace is not None:
                series.append(
                    plots.TraceSeries(f"{label}: {res.status.value}", np.asarray(res.trace), style)
                )
    exact = _planar_exact(chain, goal)
    fig = None
    if series:
        fig = plots.plot_traces(
            [
                plots.TracePanel(
                    "planar 3-DOF arm, q0 = 0 (tip at (6, 0)), goal (5, 0)",
                    series,
                    tolerances[0],
                    "iteration",
                )
            ],
            out / "fig7_singularity.png",
            "Section 6.4: a singular start (links in line with the goal)",
        ).name
    j0 = chain.jacobian(q0)[:2]
    return {
        "runs": runs,
        "figure": fig,
        "jacobian_at_start": np.round(j0, 12).tolist(),
        "exact_branch_deg": exact,
        "paper_answer_deg": list(PAPER_PLANAR_ANSWER_DEG),
        "paper_answer_tip_m": np.asarray(
            chain.fk_position(np.radians(PAPER_PLANAR_ANSWER_DEG))
        ).tolist(),
    }


def _planar_exact(chain: Chain, goal: FloatArray) -> list[float] | None:
    """The exact solution on the paper's branch (theta2 = -60 deg), by 1-D least squares."""
    try:
        from scipy.optimize import least_squares
    except ImportError:
        return None
    q2 = -math.pi / 3

    def res(x: FloatArray) -> FloatArray:
        return np.asarray(chain.fk_position(np.array([x[0], q2, x[1]])) - goal)[:2]

    sol = least_squares(
        res, np.radians([47.6, -18.8]), bounds=(chain.lower[[0, 2]], chain.upper[[0, 2]])
    )
    return np.degrees([sol.x[0], q2, sol.x[1]]).tolist()


# ---------------------------------------------------------------------------- the report
def _ms(value: float | None, digits: int = 3) -> str:
    return "n/a" if value is None else f"{value * 1e3:.{digits}f}"


def _mm(tol: float) -> str:
    return f"{tol * 1e3:g} mm"


def _paper_label(label: str, optimised: str | None) -> str | None:
    """Which Table II row of the paper a spec corresponds to (None: not timed in the paper)."""
    if label in ("pinv", "transpose", "dls"):
        return label
    if label == "ik-pid:paper":
        return "ik-pid"
    if label in ("state-space:paper", optimised):
        return "state-space"
    return None


def _lookup(results: Any, label: str, tol: float) -> Any:
    return results.get(label, tol)


def _params_text(solver: Solver, keys: Sequence[str]) -> str:
    d = solver.parameters_dict()
    return ", ".join(f"{k} = {d[k]}" for k in keys if k in d)


def reproduce(
    out_dir: str | os.PathLike[str],
    chain: Chain | None = None,
    n: int | None = None,
    seed: int = 0,
    quick: bool = False,
    log: Callable[[str], None] | None = None,
) -> ReproduceResult:
    """Run the paper's experiments and write ``report.md`` with the figures into ``out_dir``.

    Args:
        out_dir: Output directory (created; an earlier reproduction in it is replaced).
        chain: The arm (default: the bundled right HydroLek arm).
        n: Number of targets (default 1000, or 12 with ``quick``).
        seed: Target-sampling seed.
        quick: Reduced sizes (tests): few targets, tolerances 5 and 1 mm, small searches.
        log: Receives progress messages.
    """
    t_start = time.perf_counter()
    say = log or (lambda _msg: None)
    budget = QUICK if quick else FULL
    n_targets = budget.n if n is None else int(n)
    if n_targets < 1:
        raise UsageError(f"n must be >= 1; got {n_targets}")
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise UsageError(f"output path {out} exists and is not a directory")
    out.mkdir(parents=True, exist_ok=True)
    if chain is None:
        chain = RobotModel.load().chain()
    start = chain.mid_configuration.copy()
    specs, missing, info = plan_specs(chain)
    labels = [s.label for s in specs]
    optimised = info["optimised"]
    common_over = [
        x for x in ("pinv", "transpose", "dls", "ik-pid:paper", optimised, "mink") if x in labels
    ]
    targets: TargetSet = sample_targets(chain, n_targets, seed)
    say(f"sweep: {len(specs)} solvers x {len(budget.tolerances)} tolerances x {n_targets} targets")
    last = [-1]

    def progress(done: int, total: int) -> None:
        pct = int(100 * done / max(total, 1))
        if pct // 10 != last[0] // 10:
            last[0] = pct
            say(f"  sweep {pct}% ({done}/{total})")

    t_sweep = time.perf_counter()
    summary: SweepSummary = run_sweep(
        chain,
        specs,
        targets,
        budget.tolerances,
        start="mid",
        out_dir=out / "sweep",
        overwrite=True,
        plots=False,
        progress=progress,
        common_over=common_over,
    )
    sweep_s = time.perf_counter() - t_sweep
    results = summary.results
    files: dict[str, str] = {}
    files["success"] = figures.success_chart(
        results, out / "success.png", f"Targets solved of {n_targets} (start: mid-range)"
    ).name
    files["time"] = figures.time_chart(
        results, out / "time.png", f"Time per solve over all {n_targets} targets"
    ).name
    # Fig. 6: workspace with the state-space failures at 1 mm.
    tol_1mm = 1e-3 if 1e-3 in budget.tolerances else min(budget.tolerances)
    cloud = figures.reachable_cloud(chain, budget.cloud)
    tip0 = np.asarray(chain.fk_position(start)).copy()
    fig6 = {}
    for label in (optimised, "state-space:paper"):
        if label is None or label not in labels:
            continue
        rows = summary.rows_for(label, tol_1mm)
        failed = np.zeros(len(targets), dtype=bool)
        for r in rows:
            failed[r.index] = not r.success
        name = f"fig6_workspace_{plots.safe_name(label)}.png"
        plots.plot_workspace(
            targets.positions,
            failed,
            out / name,
            f"Fig. 6 counterpart: {label}, {_mm(tol_1mm)}, O = failed",
            cloud=cloud,
            start=tip0,
            failed_label=f"failed ({label})",
        )
        fig6[label] = name
    # The single goal.
    say("dense search for the paper's single goal")
    t_goal = time.perf_counter()
    readings = search_goal_readings(
        chain, samples=budget.search_samples, refine_starts=budget.refine_starts
    )
    goal_s = time.perf_counter() - t_goal
    best = readings[0]
    sub_pos, sub_q = substitute_goal(chain, best["q_nearest"])
    goals = [
        (
            f"substitute goal ({sub_pos[0] * 1e3:.1f}, {sub_pos[1] * 1e3:.1f}, {sub_pos[2] * 1e3:.1f}) mm",
            sub_pos,
        ),
        (
            f"sweep target 0 ({targets.positions[0][0] * 1e3:.1f}, {targets.positions[0][1] * 1e3:.1f}, "
            f"{targets.positions[0][2] * 1e3:.1f}) mm",
            targets.positions[0].copy(),
        ),
    ]
    say("figures 4 and 5")
    fig4 = figure4(chain, goals, start, out, 1e-3, budget.kp_scan)
    fig5 = figure5(chain, goals, start, out, 1e-3, optimised)
    say("section 6.4 (planar arm)")
    sing = singularity_case(out)
    env = environment_info()
    elapsed = time.perf_counter() - t_start
    data: dict[str, Any] = {
        "format": "hydrolek-ik/reproduce@1",
        "quick": quick,
        "n": n_targets,
        "seed": seed,
        "tolerances_m": list(budget.tolerances),
        "chain": {"robot": chain.robot.name, "base": chain.base_frame, "tip": chain.tip_frame},
        "start": "mid",
        "solvers": labels,
        "missing": missing,
        "optimised_stand_in": optimised,
        "common_over": common_over,
        "results": results.to_dict(),
        "goal_search": {
            "samples": budget.search_samples,
            "refine_starts": budget.refine_starts,
            "readings": readings[:10],
            "paper_frame_reading": [r for r in readings if r["paper_frame"]],
            "elapsed_s": goal_s,
        },
        "substitute": {
            "position_m": sub_pos.tolist(),
            "q_rad": sub_q.tolist(),
            "fraction": SUBSTITUTE_FRACTION,
        },
        "fig4": fig4,
        "fig5": fig5,
        "fig6": fig6,
        "singularity": sing,
        "files": files,
        "environment": env,
        "sweep_s": sweep_s,
        "elapsed_s": elapsed,
    }
    solvers_by_label = {s.label: create_solver(s.name, chain, s.preset) for s in specs}
    report = out / "report.md"
    text = _report(data, solvers_by_label, summary)
    report.write_text(text, encoding="utf-8")
    (out / "data.json").write_text(
        json.dumps(data, indent=2, default=_json_default) + "\n", encoding="utf-8"
    )
    return ReproduceResult(report, data, time.perf_counter() - t_start)


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    raise TypeError(type(obj).__name__)


def _report(data: dict[str, Any], solvers: dict[str, Solver], summary: SweepSummary) -> str:
    results = summary.results
    tols = data["tolerances_m"]
    n = data["n"]
    env = data["environment"]
    optimised = data["optimised_stand_in"]
    lines: list[str] = []
    add = lines.append
    add("# Reproduction of the paper's case study (section 6)")
    add("")
    add(
        f"Generated by `hydrolek-ik reproduce`{' --quick' if data['quick'] else ''} in "
        f"{data['elapsed_s']:.1f} s (sweep {data['sweep_s']:.1f} s). Chain "
        f"`{data['chain']['robot']}` `{data['chain']['base']}` -> `{data['chain']['tip']}`; "
        f"{n} targets = FK of joint configurations drawn uniformly within the limits "
        f"(`numpy.random.default_rng({data['seed']})`); every solve starts at mid-range of the "
        f"joint limits; success = position error <= tolerance with every joint within its "
        f"limits, re-checked by Pinocchio FK. Times are wall-clock per solve, measured by "
        f"each solve (`Result.time_s`), after one untimed warm-up solve per solver and "
        f"tolerance. Raw rows: `sweep/solutions.csv`; statistics: `sweep/summary.json`; all "
        f"numbers of this page: `data.json`."
    )
    if data["quick"]:
        add("")
        add(
            "**Quick run**: reduced sizes for tests; the numbers are not comparable with the paper."
        )
    if data["missing"]:
        add("")
        add("Not run (pending):")
        for label, why in data["missing"].items():
            add(f"- `{label}`: {why}")
    # ------------------------------------------------------------------ counts
    add("")
    add("## Sections 6.1-6.2: success counts at 1 mm")
    add("")
    tol = 1e-3 if 1e-3 in tols else min(tols)
    add(
        f"| configuration | paper (of 1000) | ours (of {n}) | median iterations (solved) | median ms | p95 ms |"
    )
    add("|---|---|---|---|---|---|")
    count_rows = [
        ("IK-PID, Kp = 0.02 alone", "ik-pid:paper-p"),
        ("IK-PID, tuned Kp 0.012, Ki 1e-7, Kd 0.08", "ik-pid:paper"),
        ("state-space, hand-tuned A, B, C", "state-space:paper"),
        ("state-space, optimised (paper: PSO; ours: preset `tuned`)", "state-space:tuned"),
        (
            "state-space, model-derived B (preset `jacobian`, not in the paper)",
            "state-space:jacobian",
        ),
    ]
    for what, label in count_rows:
        paper = PAPER_COUNTS.get(label)
        r = _lookup(results, label, tol)
        if r is None:
            why = data["missing"].get(label, "not run")
            add(f"| {what} | {paper if paper is not None else '-'} | pending: {why} | | | |")
            continue
        its = r["median_iterations_success"]
        add(
            f"| {what} | {paper if paper is not None else '-'} | {r['successes']} | "
            f"{'-' if its is None else f'{its:g}'} | {_ms(r['median_time_s'])} | {_ms(r['p95_time_s'])} |"
        )
    add("")
    add(
        f"Tolerance {_mm(tol)}. IK-PID iterations are passes over the six joints (the paper's k counts joint moves: 6 per pass)."
    )
    jac_rows = [
        r
        for r in results
        if r["tolerance_m"] == tol and r["solver"] in ("pinv", "transpose", "dls")
    ]
    if jac_rows:
        fails = ", ".join(f"{r['solver']} {r['n'] - r['successes']}" for r in jac_rows)
        add(f"Jacobian methods' failures at {_mm(tol)} (paper: 1 to 8 of 1000): {fails} of {n}.")
    # ------------------------------------------------------------------ table II
    add("")
    add("## Section 6.3: Table II, time per solve (ms)")
    add("")
    add(
        "Paper: MATLAB on a desktop PC, average per solve. Ours: Python + Pinocchio on the machine below; "
        "mean over all targets, then over the targets that every method in the common set solved "
        f"(common set: {', '.join(f'`{x}`' for x in data['common_over'])}, as the paper removed positions any method failed)."
    )
    add("")
    head = (
        "| method | "
        + " | ".join(f"paper {_mm(t)}" for t in tols)
        + " | "
        + " | ".join(f"ours mean {_mm(t)}" for t in tols)
        + " |"
    )
    add(head)
    add("|---|" + "---|" * (2 * len(tols)))
    table_labels = [s for s in data["solvers"]]
    for label in table_labels:
        paper_key = _paper_label(label, optimised)
        paper_vals = []
        for t in tols:
            if paper_key is None or t not in PAPER_TOLERANCES:
                paper_vals.append("-")
                continue
            v = PAPER_TABLE2[paper_key][PAPER_TOLERANCES.index(t)]
            paper_vals.append("N/A" if v is None else f"{v:.3f}")
        ours = [_ms(r.mean_time_s if (r := _lookup(results, label, t)) else None) for t in tols]
        add(f"| `{label}` | " + " | ".join(paper_vals) + " | " + " | ".join(ours) + " |")
    add("")
    add("Over the common set (mean ms per solve; targets in the set in brackets):")
    add("")
    add("| method | " + " | ".join(_mm(t) for t in tols) + " |")
    add("|---|" + "---|" * len(tols))
    for label in table_labels:
        cells = []
        for t in tols:
            r = _lookup(results, label, t)
            if r is None or label not in data["common_over"]:
                cells.append("-")
            else:
                cells.append(f"{_ms(r['mean_time_s_common'])} ({r['common_n']})")
        add(f"| `{label}` | " + " | ".join(cells) + " |")
    add("")
    add("Successes, median and p95 ms per solve over all targets:")
    add("")
    add("| method | " + " | ".join(f"{_mm(t)}: solved / median / p95" for t in tols) + " |")
    add("|---|" + "---|" * len(tols))
    for label in table_labels:
        cells = []
        for t in tols:
            r = _lookup(results, label, t)
            cells.append(
                "-"
                if r is None
                else f"{r['successes']} / {_ms(r['median_time_s'])} / {_ms(r['p95_time_s'])}"
            )
        add(f"| `{label}` | " + " | ".join(cells) + " |")
    ratios = [
        f"`{label}` / `pinv`: {text}"
        for label in ("state-space:paper", optimised)
        if label is not None and (text := _ratio(results, tols, label, "pinv"))
    ]
    if ratios:
        add("")
        add(
            "Paper: state-space takes about 65 % of the pseudo-inverse's time. Ours, mean time "
            "over all targets: " + "; ".join(ratios) + "."
        )
    add("")
    add("| success per solver and tolerance | time per solve |")
    add("|---|---|")
    add(f"| ![success]({data['files']['success']}) | ![time]({data['files']['time']}) |")
    # ------------------------------------------------------------------ single goal
    add("")
    add("## Figs. 4 and 5: the single goal (-10, 50, -20)")
    add("")
    gs = data["goal_search"]
    best = gs["readings"][0]
    add(
        f"**Not reachable.** Dense search: FK of {gs['samples']:,} configurations uniform within the "
        f"limits, then bounded least squares from the {gs['refine_starts']} nearest samples, for "
        f"each of the 48 signed axis permutations of (a, b, c) = (-10, 50, -20) read in mm and in cm "
        f"({gs['elapsed_s']:.1f} s). Closest readings:"
    )
    add("")
    add("| unit | reading (x, y, z of the DH base frame) | goal (m) | closest tip distance (mm) |")
    add("|---|---|---|---|")
    for r in gs["readings"][:6]:
        g = ", ".join(f"{v:.3f}" for v in r["goal_m"])
        add(
            f"| {r['unit']} | {r['reading']}{' (paper y-up frame)' if r['paper_frame'] else ''} | ({g}) | {r['distance_m'] * 1e3:.3f} |"
        )
    for r in gs["paper_frame_reading"]:
        g = ", ".join(f"{v:.3f}" for v in r["goal_m"])
        add(
            f"| {r['unit']} | {r['reading']} (paper y-up frame) | ({g}) | {r['distance_m'] * 1e3:.3f} |"
        )
    add("")
    sub = data["substitute"]
    sp = sub["position_m"]
    add(
        f"No reading is within 1 mm (the nearest is {best['distance_m'] * 1e3:.3f} mm away, with joints on "
        f"their limits), so the figures use a **substitute goal**: q = q* + {sub['fraction']} (q_mid - q*), "
        f"where q* is the configuration nearest the closest reading; its tip is "
        f"({sp[0] * 1e3:.1f}, {sp[1] * 1e3:.1f}, {sp[2] * 1e3:.1f}) mm, strictly inside the limits "
        f"(q = ({', '.join(f'{math.degrees(v):.2f}' for v in sub['q_rad'])}) deg). "
        f"Each figure also shows sweep target 0, chosen before looking at the outcome. Tolerance 1 mm."
    )
    add("")
    add("| paper | ours |")
    add("|---|---|")
    f4, f5 = data["fig4"], data["fig5"]
    add(
        "| Fig. 4: end-effector error, Ki = Kd = 0, Kp = 0.0848 (dashed), 0.0847 (thin), 0.02 "
        "(thick); the text: higher gains drive joints to their limits and stall, 0.0847 is the "
        "highest that reaches the goal, lower gains need more iterations | "
        + (f"![fig4]({f4['figure']})" if "figure" in f4 else f"pending: {f4.get('pending')}")
        + " |"
    )
    add(
        "| Fig. 5: state-space error, hand-tuned (upper, ~100 iterations) and PSO-optimised "
        "(lower, ~350 iterations) | "
        + (f"![fig5]({f5['figure']})" if "figure" in f5 else f"pending: {f5.get('pending')}")
        + " |"
    )
    if "runs" in f4:
        add("")
        add("IK-PID runs of Fig. 4:")
        add("")
        add("| goal | gains | status | passes | final error (mm) |")
        add("|---|---|---|---|---|")
        for r in f4["runs"]:
            gains = f"Kp = {r['kp']:g}, Ki = Kd = 0" if "kp" in r else f"preset {r['preset']}"
            add(
                f"| {r['goal']} | {gains} | {r['status']} | {r['iterations']} | {r['position_error_m'] * 1e3:.3f} |"
            )
        ok = [s["kp"] for s in f4["kp_scan"] if s["success"]]
        bad = [s["kp"] for s in f4["kp_scan"] if not s["success"]]
        add("")
        add(
            f"Kp scan (Ki = Kd = 0) on the substitute: converges for Kp in {{{', '.join(f'{v:g}' for v in ok) or 'none'}}}; "
            f"fails for {{{', '.join(f'{v:g}' for v in bad) or 'none'}}}. The paper's 0.0847/0.0848 threshold "
            f"belongs to its own goal and does not transfer to a different one."
        )
    if "runs" in f5:
        add("")
        add("State-space runs of Fig. 5:")
        add("")
        add("| goal | preset | status | iterations | final error (mm) |")
        add("|---|---|---|---|---|")
        for r in f5["runs"]:
            add(
                f"| {r['goal']} | {r['preset']} | {r['status']} | {r['iterations']} | {r['position_error_m'] * 1e3:.3f} |"
            )
    # ------------------------------------------------------------------ fig 6
    add("")
    add("## Fig. 6: reachable workspace with the state-space solver's failures")
    add("")
    add("| paper | ours |")
    add("|---|---|")
    if data["fig6"]:
        for label, name in data["fig6"].items():
            r = _lookup(results, label, 1e-3 if 1e-3 in tols else min(tols))
            what = (
                "PSO-optimised system, 7 failures of 1000"
                if label == optimised
                else "(the paper shows only the optimised system; hand-tuned: 335 failures)"
            )
            add(
                f"| Fig. 6, {what} | `{label}`: {r['n'] - r['successes'] if r else '?'} failures of {n} ![fig6]({name}) |"
            )
    else:
        add("| Fig. 6 | pending: state-space unavailable |")
    # ------------------------------------------------------------------ 6.4
    add("")
    add("## Section 6.4: singularity of the planar arm")
    add("")
    sing = data["singularity"]
    if "pending" in sing:
        add(f"pending: {sing['pending']}")
    else:
        add(
            f"Bundled `planar_3dof` (`base_link` -> `tool0`, three 2 m links, +-60 deg), start q = 0 "
            f"(tip (6, 0, 0) m), goal (5, 0, 0) m. Jacobian at the start (x, y rows): {sing['jacobian_at_start']}; "
            f"the error (-1, 0) is orthogonal to its column space, so J^T e = 0 and eq. (12) is 0/0 "
            f"(the pseudo-inverse and DLS steps are zero too)."
        )
        add("")
        add("| solver | tolerance (m) | status | iterations | q (deg) | tip (m) |")
        add("|---|---|---|---|---|---|")
        for r in sing["runs"]:
            if "pending" in r:
                add(f"| `{r['solver']}` | | pending: {r['pending']} | | | |")
                continue
            q = ", ".join(f"{v:.1f}" for v in r["q_deg"])
            tip = ", ".join(f"{v:.3f}" for v in r["tip_m"][:2])
            add(
                f"| `{r['solver']}` | {r['tolerance_m']:g} | {r['status']} | {r['iterations']} | ({q}) | ({tip}) |"
            )
        pt = ", ".join(f"{v:.3f}" for v in sing["paper_answer_tip_m"][:2])
        add("")
        add(
            f"Paper: state-space answer (47.6, -60.0, -18.8) deg, whose tip is ({pt}) m: a loose stop "
            f"(about 0.02 m) on the branch of the exact solution "
            + (
                f"({', '.join(f'{v:.2f}' for v in sing['exact_branch_deg'])}) deg."
                if sing["exact_branch_deg"]
                else "(scipy unavailable)."
            )
        )
        if sing.get("figure"):
            add("")
            add("| paper | ours |")
            add("|---|---|")
            add(
                f"| Fig. 7: the arm reaching (5, 0) | ![singularity]({sing['figure']}) (error against iteration) |"
            )
    # ------------------------------------------------------------------ deviations
    add("")
    add("## Deviations from the paper, and why")
    add("")
    units_lines = []
    for label in ("ik-pid:paper", "ik-pid:paper-p"):
        if label in solvers:
            units_lines.append(
                f"`{label}`: {_params_text(solvers[label], ('kp', 'ki', 'kd', 'length_unit', 'angle_unit'))}"
            )
    for label in ("state-space:paper",):
        if label in solvers:
            units_lines.append(
                f"`{label}`: {_params_text(solvers[label], ('length_unit', 'angle_unit', 'error_frame', 'state_update'))}"
            )
    devs = [
        f"**Single goal.** (-10, 50, -20) is not reachable by the standard-DH arm within its limits in mm or cm under any signed axis permutation (nearest {best['distance_m'] * 1e3:.3f} mm, table above); Figs. 4 and 5 use the documented substitute and sweep target 0 instead.",
        "**Units.** The library is SI (m, rad); the report shows mm, ms and deg. The paper's gains are unit-dependent: IK-PID's gains act on errors in mm with steps in degrees, the hand-tuned state-space matrices on errors in the preset's length unit (below); these unit scales are solver parameters with the paper's values as preset defaults. "
        + "; ".join(units_lines),
        "**Frames.** The printed state-space B only fits an error in a y-up frame: the `paper` preset maps the position error to paper axes = (x, z, -y) of the DH base frame (`error_frame` above). Targets and results are in the chain's base frame (`right_base` = DH frame 0).",
        "**Start configuration.** Not given in the paper; every HydroLek solve starts at mid-range of the joint limits (the zero configuration violates joint 5's range). It changes the counts by a few per cent. The planar case starts at q = 0 as in the paper.",
        f"**Machine and language.** Python {env['python']} + Pinocchio {env['packages'].get('pin')} on {env['cpu']}, vs MATLAB on a desktop PC: absolute times are not comparable, ratios between methods are more meaningful. Times here are per solve, including the solver's Python overhead.",
        f"**Targets and seed.** The paper's 1000 points are not published: ours are FK of uniform joint-space samples, seed {data['seed']} (`numpy.random.default_rng`). Success counts near the boundary are sensitive to the 1 mm tolerance.",
        "**Table II statistic.** The paper's values are read as average ms per solve (1000 solves cannot take 0.8 ms). We give the mean over all targets and over the common set, plus median and p95.",
        "**Optimised state-space.** "
        + (
            "The paper's PSO-optimised matrices are not published; ours are the shipped "
            "preset `tuned`, made by `hydrolek-ik tune` (a gain-scheduled B table refined "
            "with nevergrad; its parameter file records the command, optimiser, seeds and "
            "held-out scores on targets disjoint from training). The 1000 targets here "
            "(seed 0) were never used for tuning."
            if optimised == "state-space:tuned"
            else f"The PSO-optimised matrices are not published and our tuning (preset `tuned`) is pending; `{optimised}` (model-derived B) stands in for the optimised system in the common set and Figs. 5-6, labelled as such."
        ),
        "**Iterations.** Each solver uses its own default iteration limit (below); IK-PID counts passes over the joints. The paper does not give its limits.",
        "**Section 6.4 tolerance.** The paper stopped at about 0.02; we report 1 mm and 0.02 m.",
    ]
    for d in devs:
        add(f"- {d}")
    add("")
    add("Solver settings:")
    add("")
    add("| solver | preset | iteration limit | parameters |")
    add("|---|---|---|---|")
    for label, s in solvers.items():
        params = json.dumps(s.parameters_dict(), default=str)
        if len(params) > 160:
            params = params[:157] + "..."
        add(f"| `{label}` | {s.preset} | {s.default_max_iterations} | `{params}` |")
    # ------------------------------------------------------------------ environment
    add("")
    add("## Environment")
    add("")
    add(f"- CPU: {env['cpu']} ({env['cpu_count']} logical CPUs, {env['cpus_usable']} usable)")
    add(f"- Platform: {env['platform']}, Python {env['python']} ({env['implementation']})")
    add("- Packages: " + ", ".join(f"{k} {v}" for k, v in env["packages"].items() if v))
    add("- Threads: " + ", ".join(f"{k}={v}" for k, v in env["threads"].items()))
    add("")
    return "\n".join(lines)


def _ratio(results: Any, tols: Sequence[float], a: str, b: str) -> str:
    parts = []
    for t in tols:
        ra, rb = _lookup(results, a, t), _lookup(results, b, t)
        if ra and rb and rb["mean_time_s"] > 0:
            parts.append(f"{_mm(t)} {100 * ra['mean_time_s'] / rb['mean_time_s']:.0f} %")
    return ", ".join(parts)


__all__ = [
    "FULL",
    "PAPER_COUNTS",
    "PAPER_GOAL",
    "PAPER_TABLE2",
    "QUICK",
    "Budget",
    "ReproduceResult",
    "plan_specs",
    "reproduce",
    "search_goal_readings",
    "singularity_case",
    "substitute_goal",
]
