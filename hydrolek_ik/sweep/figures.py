"""The arrays behind a sweep's figures (statistics grids, failure masks, reachable points,
re-solved error traces), drawn by :mod:`hydrolek_ik.plots`.

:func:`write_sweep_plots` writes the PNGs of a sweep directory; the reproduction report
uses the chart helpers for its own figures.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt

from hydrolek_ik import plots
from hydrolek_ik.model import Chain
from hydrolek_ik.solvers.base import SolveOptions, Solver
from hydrolek_ik.sweep.config import SweepConfig
from hydrolek_ik.sweep.rows import SweepRow
from hydrolek_ik.sweep.specs import SolverPlan
from hydrolek_ik.sweep.stats import StatsTable
from hydrolek_ik.sweep.summary import SweepSummary
from hydrolek_ik.targets import TargetSet


# ---------------------------------------------------------------------------- arrays
def chart_axes(table: StatsTable) -> tuple[list[str], list[float]]:
    """Labels in table order and tolerances from loosest to tightest."""
    return table.labels(), sorted({float(s.tolerance_m) for s in table}, reverse=True)


def stats_grid(
    table: StatsTable, labels: Sequence[str], tolerances: Sequence[float], field: str
) -> npt.NDArray[np.float64]:
    """``field`` of each (label, tolerance) as a ``(labels, tolerances)`` array, NaN if absent."""
    grid = np.full((len(labels), len(tolerances)), np.nan)
    for i, label in enumerate(labels):
        for j, tol in enumerate(tolerances):
            stats = table.get(label, tol)
            if stats is not None:
                grid[i, j] = getattr(stats, field)
    return grid


def failed_mask(rows: Iterable[SweepRow], n: int) -> npt.NDArray[np.bool_]:
    """``(n,)`` bool, True at the target index of each failed row."""
    failed = np.zeros(n, dtype=bool)
    for r in rows:
        failed[r.index] = not r.success
    return failed


def reachable_cloud(chain: Chain, count: int = 4000, seed: int = 12345) -> npt.NDArray[np.float64]:
    """Tip positions [m] of ``count`` configurations uniform within the limits."""
    rng = np.random.default_rng(seed)
    return np.asarray(chain.fk_batch(chain.random_configurations(count, rng))[:, :3, 3])


def record_traces(
    solver: Solver,
    targets: TargetSet,
    indices: Sequence[int],
    q_start: npt.ArrayLike,
    options: SolveOptions,
) -> list[npt.NDArray[np.float64]]:
    """Re-solve ``indices`` with ``options`` (which record the trace); the ``(k, 2)`` traces."""
    out = []
    for i in indices:
        res = solver.solve(targets[int(i)], q0=q_start, options=options)
        out.append(np.zeros((0, 2)) if res.trace is None else np.asarray(res.trace))
    return out


# ---------------------------------------------------------------------------- charts
def success_chart(table: StatsTable, path: Path, title: str) -> Path:
    """Successes per solver and tolerance (:func:`hydrolek_ik.plots.plot_success`)."""
    labels, tols = chart_axes(table)
    n_max = max((s.n for s in table), default=0)
    successes = stats_grid(table, labels, tols, "successes")
    return plots.plot_success(labels, tols, successes, n_max, path, title)


def time_chart(table: StatsTable, path: Path, title: str) -> Path:
    """Median and p95 time per solve (:func:`hydrolek_ik.plots.plot_times`)."""
    labels, tols = chart_axes(table)
    median = stats_grid(table, labels, tols, "median_time_s")
    p95 = stats_grid(table, labels, tols, "p95_time_s")
    return plots.plot_times(labels, tols, median, p95, path, title)


# ---------------------------------------------------------------------------- a sweep's PNGs
def write_sweep_plots(
    out: Path,
    chain: Chain,
    targets: TargetSet,
    summary: SweepSummary,
    plan: SolverPlan,
    q_start: npt.ArrayLike,
    config: SweepConfig,
) -> dict[str, Path]:
    """The plots of a sweep directory: success, time, workspace per solver, traces."""
    written: dict[str, Path] = {}
    n = len(targets)
    written["success_plot"] = success_chart(
        summary.results, out / "success.png", f"Targets solved per solver and tolerance (n = {n})"
    )
    written["time_plot"] = time_chart(
        summary.results, out / "time.png", f"Time per solve (n = {n}, all targets)"
    )
    tightest = summary.tightest_tolerance
    cloud = reachable_cloud(chain)
    start_tip = chain.fk_position(np.asarray(q_start, dtype=float)).copy()
    for spec in plan.specs:
        key = f"workspace_{plots.safe_name(spec.label)}"
        written[key] = plots.plot_workspace(
            targets.positions,
            failed_mask(summary.rows_for(spec.label, tightest), n),
            out / f"{key}.png",
            f"{spec.label}: targets at {tightest * 1e3:g} mm tolerance",
            cloud=cloud,
            start=start_tip,
            failed_label=f"failed ({spec.label})",
        )
    if config.trace_indices:
        options = config.single_start_options(tightest, record_trace=True)
        panels = _trace_panels(targets, plan, q_start, config.trace_indices, options)
        written["traces_plot"] = plots.plot_traces(
            panels, out / "traces.png", "Error against iteration from the sweep's start"
        )
    return written


def _trace_panels(
    targets: TargetSet,
    plan: SolverPlan,
    q_start: npt.ArrayLike,
    indices: Sequence[int],
    options: SolveOptions,
) -> list[plots.TracePanel]:
    """One panel per traced target, one series per solver."""
    traces = {
        spec.label: record_traces(solver, targets, indices, q_start, options)
        for spec, solver in zip(plan.specs, plan.solvers, strict=True)
    }
    panels = []
    for k, i in enumerate(indices):
        pos = targets.positions[int(i)] * 1e3
        series = [plots.TraceSeries(label, tr[k]) for label, tr in traces.items()]
        panels.append(
            plots.TracePanel(
                f"target {int(i)} at ({pos[0]:.1f}, {pos[1]:.1f}, {pos[2]:.1f}) mm",
                series,
                options.position_tolerance,
                "iteration (one trace sample per error evaluation)",
            )
        )
    return panels
