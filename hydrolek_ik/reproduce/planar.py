"""Section 6.4: the singular start of the bundled planar arm, from q = 0 (tip (6, 0, 0))
to (5, 0, 0), where the Jacobian methods stall and ``state-space:paper-planar`` converges."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from hydrolek_ik import plots
from hydrolek_ik.description import bundled_urdf
from hydrolek_ik.exceptions import HydrolekError
from hydrolek_ik.model import Chain, FloatArray, RobotModel
from hydrolek_ik.reproduce.availability import available_presets
from hydrolek_ik.reproduce.figures import result_dict
from hydrolek_ik.reproduce.paper import PAPER_PLANAR_ANSWER_DEG, PLANAR_TARGET
from hydrolek_ik.solvers.base import SolveOptions
from hydrolek_ik.solvers.registry import create_solver
from hydrolek_ik.sweep import SolverSpec
from hydrolek_ik.targets import Target

#: The solvers of section 6.4 with their trace styles.
_PLANAR_SOLVERS: tuple[tuple[str, str | None, dict[str, Any]], ...] = (
    ("transpose", None, {"marker": "o", "markersize": 9, "linestyle": "-", "fillstyle": "none"}),
    ("pinv", None, {"marker": "s", "markersize": 6, "linestyle": "--"}),
    ("dls", None, {"marker": "x", "markersize": 6, "linestyle": ":"}),
    ("state-space", "paper-planar", {"linewidth": 2.0}),
)


def singularity_case(out: Path, tolerances: Sequence[float] = (1e-3, 0.02)) -> dict[str, Any]:
    """Section 6.4 on the bundled planar arm: from q = 0 (tip (6, 0, 0)) to (5, 0, 0).

    Returns:
        ``runs`` (one entry per solver and tolerance), ``figure`` (the traces at the first
        tolerance, or None), ``matrices`` (A, B, C, error_rows of ``paper-planar``: chosen
        in this project, not printed in the paper), ``jacobian_at_start`` (x, y rows),
        ``exact_branch_deg``,
        ``paper_answer_deg`` and ``paper_answer_tip_m``; or ``{"pending": why}``.
    """
    try:
        chain = RobotModel.load(bundled_urdf("planar_3dof")).chain("base_link", "tool0")
    except HydrolekError as exc:
        return {"pending": f"planar_3dof unavailable: {exc}"}
    q0 = np.zeros(chain.n)
    goal = np.array(PLANAR_TARGET)
    runs, series = _planar_runs(chain, q0, goal, tolerances)
    exact = _planar_exact(chain, goal)
    fig = None
    if series:
        fig = plots.plot_traces(
            [
                plots.TracePanel(
                    "planar 3-DOF arm, q0 = 0 (tip at (6, 0)), goal (5, 0) as in the paper",
                    series,
                    tolerances[0],
                    "iteration",
                )
            ],
            out / "fig7_singularity.png",
            "Section 6.4: a singular start (links in line with the goal)",
        ).name
    j0 = chain.jacobian(q0)[:2]
    params = create_solver("state-space", chain, "paper-planar").parameters_dict()
    return {
        "matrices": {k: params[k] for k in ("A", "B", "C", "error_rows")},
        "runs": runs,
        "figure": fig,
        "jacobian_at_start": np.round(j0, 12).tolist(),
        "exact_branch_deg": exact,
        "paper_answer_deg": list(PAPER_PLANAR_ANSWER_DEG),
        "paper_answer_tip_m": np.asarray(
            chain.fk_position(np.radians(PAPER_PLANAR_ANSWER_DEG))
        ).tolist(),
    }


def _planar_runs(
    chain: Chain, q0: FloatArray, goal: FloatArray, tolerances: Sequence[float]
) -> tuple[list[dict[str, Any]], list[plots.TraceSeries]]:
    """Every solver of section 6.4 at every tolerance; the traces at the first tolerance."""
    runs: list[dict[str, Any]] = []
    series: list[plots.TraceSeries] = []
    for name, preset, style in _PLANAR_SOLVERS:
        solver0, presets, why = available_presets(name, chain)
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
                    **result_dict(res),
                    "q_deg": np.degrees(res.q).tolist(),
                    "tip_m": np.asarray(tip).tolist(),
                }
            )
            if tol == tolerances[0] and res.trace is not None:
                series.append(
                    plots.TraceSeries(f"{label}: {res.status.value}", np.asarray(res.trace), style)
                )
    return runs, series


def _planar_exact(chain: Chain, goal: FloatArray) -> list[float]:
    """The exact solution on the paper's branch (theta2 = -60 deg), by 1-D least squares."""
    q2 = -math.pi / 3

    def res(x: FloatArray) -> FloatArray:
        return np.asarray(chain.fk_position(np.array([x[0], q2, x[1]])) - goal)[:2]

    sol = least_squares(
        res, np.radians([47.6, -18.8]), bounds=(chain.lower[[0, 2]], chain.upper[[0, 2]])
    )
    return list(np.degrees([sol.x[0], q2, sol.x[1]]).tolist())
