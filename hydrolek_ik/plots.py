"""Figures of sweeps and of the paper reproduction (matplotlib, Agg canvas, PNG).

The functions only draw the arrays they are given (computing them, solving included, is
the caller's job: :mod:`hydrolek_ik.sweep.figures`, :mod:`hydrolek_ik.reproduce`). They
build figures with matplotlib's object-oriented API on an Agg canvas, so they never touch
pyplot's global state or the user's interactive backend. Quantities arrive in SI (m, s,
rad) and are shown in mm and ms, as the paper does, with the unit in every axis label.
Every PNG is written atomically (:func:`hydrolek_ik.files.atomic_write_bytes`).
"""

from __future__ import annotations

import io
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from hydrolek_ik import files

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

DPI = 110
_FLOOR_MM = 1e-6  # errors are drawn on a log axis: exact zeros are shown at this floor
#: Largest coordinate [mm] the 3-D workspace plot draws: matplotlib's 3-D projection
#: multiplies axis ranges, so they must stay well below the square root of the largest
#: float (at 1e200 m it meets a singular matrix; 1e100 m still draws).
_MAX_DRAWABLE_MM = 1e150


def _figure(width: float, height: float) -> Figure:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Figure, path: str | Path) -> Path:
    """Render ``fig`` as PNG in memory, then write it atomically (never a partial file)."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    return files.atomic_write_bytes(path, buffer.getvalue())


def safe_name(label: str) -> str:
    """A file-name-safe form of a solver label (``ik-pid:paper-p`` -> ``ik-pid_paper-p``)."""
    return re.sub(r"[^A-Za-z0-9._-]+", "_", label).strip("_") or "solver"


# ---------------------------------------------------------------------------- traces
@dataclass
class TraceSeries:
    """One error trace to draw.

    Attributes:
        label: Legend entry.
        trace: ``(k, 2)`` per-iteration errors: position [m], orientation [rad] (NaN if none).
        style: Extra matplotlib line keywords (``linestyle``, ``linewidth``, ``color``...).
    """

    label: str
    trace: npt.NDArray[np.float64]
    style: dict[str, Any] = field(default_factory=dict)


@dataclass
class TracePanel:
    """A subplot of :func:`plot_traces`."""

    title: str
    series: list[TraceSeries]
    tolerance_m: float | None = None
    xlabel: str = "iteration"


def plot_traces(
    panels: Sequence[TracePanel], path: str | Path, title: str, log: bool = True
) -> Path:
    """Tip position error [mm] against iteration, one subplot per panel (Figs. 4, 5).

    Orientation errors, when any series has them, are drawn in a second column [deg].
    """
    with_ori = any(
        s.trace.size and np.isfinite(s.trace[:, 1]).any() for p in panels for s in p.series
    )
    from matplotlib.ticker import MaxNLocator

    cols = 2 if with_ori else 1
    fig = _figure(7.5 * cols if with_ori else 8.0, 3.4 * len(panels) + 0.6)
    axes = np.atleast_2d(np.asarray(fig.subplots(len(panels), cols, squeeze=False)))
    fig.suptitle(title)
    for row, panel in enumerate(panels):
        ax: Axes = axes[row, 0]
        for s in panel.series:
            err = np.maximum(np.asarray(s.trace[:, 0], dtype=float) * 1e3, _FLOOR_MM)
            ax.plot(np.arange(len(err)), err, label=f"{s.label} ({len(err)} samples)", **s.style)
        if panel.tolerance_m is not None:
            ax.axhline(
                panel.tolerance_m * 1e3,
                color="0.3",
                linestyle=":",
                linewidth=1,
                label=f"tolerance {panel.tolerance_m * 1e3:g} mm",
            )
        if log:
            ax.set_yscale("log")
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_xlabel(panel.xlabel)
        ax.set_ylabel("position error (mm)")
        ax.set_title(panel.title)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize="small", loc="best")
        if with_ori:
            ax2: Axes = axes[row, 1]
            for s in panel.series:
                ori = np.degrees(np.asarray(s.trace[:, 1], dtype=float))
                if np.isfinite(ori).any():
                    ax2.plot(
                        np.arange(len(ori)), np.maximum(ori, _FLOOR_MM), label=s.label, **s.style
                    )
            ax2.set_yscale("log")
            ax2.set_xlabel(panel.xlabel)
            ax2.set_ylabel("orientation error (deg)")
            ax2.set_title(panel.title + ": orientation")
            ax2.grid(True, which="both", alpha=0.3)
    return _save(fig, path)


# ---------------------------------------------------------------------------- workspace
def plot_workspace(
    positions: npt.ArrayLike,
    failed: npt.ArrayLike,
    path: str | Path,
    title: str,
    cloud: npt.ArrayLike | None = None,
    start: npt.ArrayLike | None = None,
    failed_label: str = "failed targets",
) -> Path:
    """Targets in 3-D with the failed ones circled (Fig. 6); positions in metres, drawn in mm.

    Args:
        positions: Target positions ``(N, 3)`` [m] in the chain's base frame.
        failed: ``(N,)`` bool, True where the solver failed.
        path: PNG to write.
        title: Figure title.
        cloud: Optional extra reachable points ``(M, 3)`` [m] (FK of random configurations).
        start: Optional tip position of the start configuration ``(3,)`` [m].
        failed_label: Legend entry of the failed targets.

    Raises:
        ValueError: A coordinate beyond 1e150 mm (or not finite), or an extent that
            overflows: targets too far to draw; nothing is written.
    """
    with np.errstate(over="ignore", invalid="ignore"):  # refused below if not finite in mm
        p = np.asarray(positions, dtype=float) * 1e3
        pts = p if cloud is None else np.vstack([p, np.asarray(cloud, dtype=float) * 1e3])
        extent = np.ptp(pts, axis=0)
    if not np.all(np.abs(pts) <= _MAX_DRAWABLE_MM) or not np.all(np.isfinite(extent)):
        raise ValueError(
            f"target coordinates beyond {_MAX_DRAWABLE_MM:g} mm cannot be drawn in 3-D"
        )
    bad = np.asarray(failed, dtype=bool)
    fig = _figure(8.5, 7.0)
    ax: Any = fig.add_subplot(projection="3d")
    if cloud is not None:
        c = np.asarray(cloud, dtype=float) * 1e3
        ax.scatter(
            c[:, 0], c[:, 1], c[:, 2], s=1, c="0.75", alpha=0.25, label="reachable (FK samples)"
        )
    good = ~bad
    ax.scatter(
        p[good, 0],
        p[good, 1],
        p[good, 2],
        s=6,
        c="tab:blue",
        alpha=0.7,
        label=f"solved targets ({int(good.sum())})",
    )
    if bad.any():
        ax.scatter(
            p[bad, 0],
            p[bad, 1],
            p[bad, 2],
            s=60,
            facecolors="none",
            edgecolors="tab:red",
            linewidths=1.5,
            label=f"{failed_label} ({int(bad.sum())})",
        )
    if start is not None:
        s = np.asarray(start, dtype=float) * 1e3
        ax.scatter([s[0]], [s[1]], [s[2]], s=90, marker="*", c="k", label="tip at start")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_zlabel("z (mm)")
    ax.set_title(title)
    ax.legend(loc="upper left", fontsize="small")
    ax.set_box_aspect(tuple(np.maximum(extent, 1e-9)))  # equal scale on x, y, z
    ax.view_init(elev=22, azim=-60)
    return _save(fig, path)


# ---------------------------------------------------------------------------- per-solver charts
def plot_success(
    labels: Sequence[str],
    tolerances_m: Sequence[float],
    successes: npt.ArrayLike,
    n_max: int,
    path: str | Path,
    title: str,
) -> Path:
    """Successes per solver, one bar per tolerance (grouped bar chart).

    Args:
        labels: Solver labels (x axis).
        tolerances_m: Tolerances [m], one bar per solver each.
        successes: ``(len(labels), len(tolerances_m))`` targets solved; NaN = not run.
        n_max: Targets per solver (the y axis reaches a little above it).
        path: PNG to write.
        title: Figure title.
    """
    vals = np.asarray(successes, dtype=float)
    tols = list(tolerances_m)
    fig = _figure(max(7.0, 1.1 * len(labels) + 3), 4.6)
    ax = fig.add_subplot()
    width = 0.8 / max(len(tols), 1)
    x = np.arange(len(labels))
    for k, tol in enumerate(tols):
        bars = ax.bar(
            x + (k - (len(tols) - 1) / 2) * width, vals[:, k], width, label=f"{tol * 1e3:g} mm"
        )
        ax.bar_label(bars, fmt="%g", fontsize=6, rotation=90, padding=2)
    ax.set_xticks(x, labels, rotation=25, ha="right")
    ax.set_ylabel(f"targets solved (of {n_max})")
    ax.set_ylim(0, n_max * 1.15 if n_max else 1)
    ax.set_xlabel("solver")
    ax.set_title(title)
    ax.legend(title="tolerance", fontsize="small", loc="lower right")
    ax.grid(True, axis="y", alpha=0.3)
    return _save(fig, path)


def plot_times(
    labels: Sequence[str],
    tolerances_m: Sequence[float],
    median_s: npt.ArrayLike,
    p95_s: npt.ArrayLike,
    path: str | Path,
    title: str,
) -> Path:
    """Median (left) and 95th-percentile (right) time per solve [ms] against tolerance.

    Args:
        labels: Solver labels, one line each.
        tolerances_m: Tolerances [m] (x axis, in this order).
        median_s: ``(len(labels), len(tolerances_m))`` median times [s]; NaN = not run.
        p95_s: The same for the 95th percentiles.
        path: PNG to write.
        title: Figure title.
    """
    tols = list(tolerances_m)
    fig = _figure(11.0, 4.8)
    axes = fig.subplots(1, 2, sharey=True)
    x = np.arange(len(tols))
    markers = "osD^v<>pPX*h"
    grids = (np.asarray(median_s, dtype=float), np.asarray(p95_s, dtype=float))
    for k, label in enumerate(labels):
        style = {"color": f"C{k % 10}", "marker": markers[k % len(markers)]}
        for ax, grid in zip(axes, grids, strict=True):
            ax.plot(x, grid[k] * 1e3, label=label, **style)
    for ax, what in zip(axes, ("median", "95th percentile"), strict=True):
        ax.set_xticks(x, [f"{t * 1e3:g}" for t in tols])
        ax.set_xlabel("position tolerance (mm)")
        ax.set_yscale("log")
        ax.set_title(f"{what} over all targets")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("time per solve (ms)")
    axes[1].legend(fontsize="small", loc="center left", bbox_to_anchor=(1.02, 0.5), title="solver")
    fig.suptitle(title)
    return _save(fig, path)


# ---------------------------------------------------------------------------- tracking
def plot_joint_trajectory(
    times_s: npt.ArrayLike,
    q: npt.ArrayLike,
    lower: npt.ArrayLike,
    upper: npt.ArrayLike,
    names: Sequence[str],
    revolute: Sequence[bool],
    path: str | Path,
    title: str,
) -> Path:
    """Each joint against time with its limits: one panel per joint.

    Args:
        times_s: Waypoint times ``(N,)`` [s].
        q: Joint positions ``(N, n)`` [rad or m] (revolute joints drawn in degrees,
            prismatic ones in mm).
        lower, upper: Joint limits ``(n,)`` [rad or m], drawn as dashed lines.
        names: Joint names; revolute: per joint, True for a revolute joint.
        path: PNG to write. title: Figure title.
    """
    t = np.asarray(times_s, dtype=float)
    values = np.asarray(q, dtype=float)
    n = values.shape[1]
    cols = 2 if n > 3 else 1
    rows = (n + cols - 1) // cols
    fig = _figure(6.0 * cols, 2.2 * rows + 0.8)
    axes = np.atleast_1d(np.asarray(fig.subplots(rows, cols, squeeze=False))).ravel()
    for i in range(n):
        ax: Axes = axes[i]
        scale, unit = (180.0 / np.pi, "deg") if revolute[i] else (1e3, "mm")
        ax.plot(t, values[:, i] * scale, color="C0", linewidth=1.2, label="joint")
        for limit in (np.asarray(lower)[i], np.asarray(upper)[i]):
            ax.axhline(limit * scale, color="C3", linestyle="--", linewidth=1)
        ax.set_title(names[i], fontsize="small")
        ax.set_ylabel(f"position ({unit})")
        ax.grid(True, alpha=0.3)
    for ax in axes[n:]:
        ax.set_visible(False)
    for ax in axes[max(0, n - cols) : n]:
        ax.set_xlabel("time (s)")
    fig.suptitle(title + " (dashed: joint limits)")
    return _save(fig, path)


def plot_tracking_error(
    times_s: npt.ArrayLike,
    position_error_m: npt.ArrayLike,
    tracked: npt.ArrayLike,
    tolerance_m: float,
    path: str | Path,
    title: str,
) -> Path:
    """Tip position error [mm] against time, waypoints not tracked marked in red.

    Args:
        times_s: Waypoint times ``(N,)`` [s].
        position_error_m: Tip-to-target distance per waypoint [m] (log axis; exact zeros
            are drawn at a floor).
        tracked: Per waypoint, True when tracked.
        tolerance_m: Drawn as a dotted line [m].
        path: PNG to write. title: Figure title.
    """
    t = np.asarray(times_s, dtype=float)
    err = np.maximum(np.asarray(position_error_m, dtype=float) * 1e3, _FLOOR_MM)
    ok = np.asarray(tracked, dtype=bool)
    fig = _figure(8.0, 3.8)
    ax: Axes = fig.add_subplot()
    ax.plot(t, err, color="C0", linewidth=1.0, label="position error")
    if (~ok).any():
        ax.scatter(t[~ok], err[~ok], s=6, color="C3", zorder=3, label="not tracked")
    ax.axhline(
        tolerance_m * 1e3, color="0.3", linestyle=":", label=f"tolerance {tolerance_m * 1e3:g} mm"
    )
    ax.set_yscale("log")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("position error (mm)")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small", loc="best")
    return _save(fig, path)


__all__ = [
    "TracePanel",
    "TraceSeries",
    "plot_joint_trajectory",
    "plot_success",
    "plot_times",
    "plot_traces",
    "plot_tracking_error",
    "plot_workspace",
    "safe_name",
]
