"""Which of the paper's solver configurations this install can run, and why the others not."""

from __future__ import annotations

from typing import Any

from hydrolek_ik.exceptions import HydrolekError
from hydrolek_ik.model import Chain
from hydrolek_ik.solvers.base import Solver
from hydrolek_ik.solvers.registry import create_solver, discover
from hydrolek_ik.sweep import SolverSpec

#: The configurations swept, in report order: (solver name, preset).
WANTED: tuple[tuple[str, str | None], ...] = (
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
)


def available_presets(name: str, chain: Chain) -> tuple[Solver | None, list[str], str | None]:
    """``(solver with its default preset, its presets, None)``, or ``(None, [], why not)``."""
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
    cache: dict[str, tuple[Solver | None, list[str], str | None]] = {}
    for name, preset in WANTED:
        if name not in cache:
            cache[name] = available_presets(name, chain)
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
