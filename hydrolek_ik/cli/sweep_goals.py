"""``hydrolek-ik sweep --targets GOALS.csv``: a sweep of multi-goal problems.

A ``--targets`` CSV whose header has ``<frame>.x,<frame>.y,<frame>.z`` columns (optional
``<frame>.qx..qw``) holds one goal set per row; each row is solved with every solver, the
tips together from ``--base`` (default: the URDF's root link), jointly collision-free
with ``--scene``/``--collision`` (see :mod:`hydrolek_ik.sweep.goal_sweep`); ``--resume``
completes one when the command is given again with the same goal file and options. A
plain ``x,y,z`` file keeps the single-chain sweep.
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from hydrolek_ik.cli.common import CLIContext
from hydrolek_ik.cli.sweep_args import explicit, parse_presets
from hydrolek_ik.exceptions import UsageError
from hydrolek_ik.multi import is_goal_header, read_goal_sets

if TYPE_CHECKING:
    from hydrolek_ik.sweep import SweepSummary


def is_goal_file(path: str | None) -> bool:
    """Whether ``path`` is a CSV with a goal-set header (``<frame>.x`` columns)."""
    if path is None or Path(path).suffix.lower() == ".npy":
        return False
    try:
        with open(path, encoding="utf-8", newline="") as fh:
            header = next(csv.reader([fh.readline()]), [])
    except (OSError, UnicodeDecodeError, csv.Error):
        return False  # the single-chain reader reports it
    return is_goal_header(header)


def _refuse_single_chain_options(ctx: click.Context, obj: CLIContext) -> None:
    if "tip" in obj.explicit:
        raise UsageError("--tip selects one chain; a goal file names its tip frames")
    if explicit(ctx, "trace_indices"):
        raise UsageError("--trace-index: goal sweeps draw no plots")


def run_goal_file(ctx: click.Context, obj: CLIContext, progress: Any) -> SweepSummary:
    """Run the goal sweep of ``--targets`` with the command's options."""
    from hydrolek_ik.cli.common import parse_floats
    from hydrolek_ik.sweep import run_goal_sweep

    _refuse_single_chain_options(ctx, obj)
    p = ctx.params
    goal_sets = read_goal_sets(p["targets_file"])
    start: Any = p["start"] or "mid"
    if p["q0"] is not None:
        start = parse_floats(p["q0"], "--q0")
    return run_goal_sweep(
        obj.robot(),
        list(p["solvers"]) or ["all"],
        goal_sets,
        p["tolerances"] or (1e-3,),
        base=obj.goal_base(),
        collision=obj.collision_model(),
        hold=obj.hold,
        start=start,
        attempts=p["attempts"],
        restart_seed=p["restart_seed"],
        presets=parse_presets(p["presets"]),
        orientation_tolerance=p["orientation_tol"],
        max_iterations=p["max_iterations"],
        timeout=p["timeout"],
        out_dir=p["out_dir"],
        resume=p["resume"],
        overwrite=p["overwrite"],
        plots=False,
        progress=progress,
        notice=lambda msg: click.echo(f"note: {msg}", err=True),
    )
