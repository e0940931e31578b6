"""Cases (target + its own start) and the solver configurations a study runs on a chain.

A :class:`CaseSet` is a list of targets, each with its own start configuration and its
source configuration (the joint values the target is the FK of). :func:`solver_configs`
lists every built-in solver with every preset that can take the set's kind of target on
the chain; :func:`solve_cases` runs one configuration on every case and returns the
outcome as arrays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from hydrolek_ik.exceptions import HydrolekError, InvalidOption
from hydrolek_ik.model import Chain, FloatArray
from hydrolek_ik.results import STATUS_FROM_CODE
from hydrolek_ik.solvers.base import SolveOptions, Solver
from hydrolek_ik.solvers.registry import create_solver, discover
from hydrolek_ik.targets import Target, TargetSet

#: Built-in solvers in report order (Jacobian baselines, lm, mink, the paper's two).
BUILT_IN = ("pinv", "transpose", "dls", "lm", "mink", "ik-pid", "state-space")

#: The Jacobian methods the paper compares against (Table II).
JACOBIAN_METHODS = ("pinv", "transpose", "dls")

#: The paper's two solvers.
PAPER_SOLVERS = ("ik-pid", "state-space")


@dataclass(frozen=True)
class CaseSet:
    """Targets, each with its own start.

    Attributes:
        targets: The targets (position or pose), in the chain's base frame.
        starts: ``(N, n)`` start configuration of each case, within the limits.
        sources: ``(N, n)`` configuration each target is the FK of.
        groups: ``(N,)`` label of each case's kind (e.g. the start perturbation).
    """

    targets: TargetSet
    starts: FloatArray
    sources: FloatArray
    groups: npt.NDArray[np.str_]

    def __len__(self) -> int:
        return len(self.targets)


@dataclass(frozen=True)
class SolverConfig:
    """One solver with one preset: ``name:preset`` (the sweep's label style)."""

    name: str
    preset: str

    @property
    def label(self) -> str:
        return f"{self.name}:{self.preset}" if self.preset != "default" else self.name

    def create(self, chain: Chain) -> Solver:
        return create_solver(self.name, chain, None if self.preset == "default" else self.preset)


def _takes(solver: Solver, chain: Chain, pose: bool) -> bool:
    """True when ``solver`` accepts this kind of target on ``chain`` (one trivial solve)."""
    q = chain.mid_configuration
    pos, rot = chain.fk_pose(q)
    try:
        solver.solve(Target(pos, rot if pose else None), q0=q)
    except InvalidOption:
        return False
    return True


def solver_configs(
    chain: Chain, pose: bool, names: tuple[str, ...] = BUILT_IN, presets: bool = True
) -> list[SolverConfig]:
    """Every solver of ``names`` (with every preset, unless ``presets`` is False) that can
    solve ``pose`` (or position) targets on ``chain``; unavailable ones are left out."""
    registered = discover()
    out: list[SolverConfig] = []
    for name in names:
        info = registered.get(name)
        if info is None or info.cls is None:
            continue
        try:
            base = create_solver(name, chain)
        except HydrolekError:
            continue
        choices = sorted(base.available_presets()) if presets else [base.preset]
        for preset in choices:
            config = SolverConfig(name, preset)
            try:
                solver = config.create(chain)
            except HydrolekError:
                continue
            if _takes(solver, chain, pose):
                out.append(config)
    return out


@dataclass(frozen=True)
class Outcome:
    """One solver configuration on every case of a :class:`CaseSet` (arrays of length N).

    Attributes:
        label: The configuration's label.
        success: Reached within tolerance, joints within limits (re-checked by FK).
        status: The result's status value.
        iterations: Iterations used.
        position_error: Final position error [m].
        orientation_error: Final orientation error [rad] (NaN for position targets).
        time_s: Wall time per solve [s].
        q: ``(N, n)`` the answers.
    """

    label: str
    success: npt.NDArray[np.bool_]
    status: npt.NDArray[np.str_]
    iterations: FloatArray
    position_error: FloatArray
    orientation_error: FloatArray
    time_s: FloatArray
    q: FloatArray


def solve_cases(
    solver: Solver,
    label: str,
    cases: CaseSet,
    options: SolveOptions,
) -> Outcome:
    """Solve every case from its own start with ``options`` (one attempt each)."""
    batch = solver.solve_batch(cases.targets, q0=cases.starts, options=options)
    ori = batch.orientation_error
    return Outcome(
        label=label,
        success=np.asarray(batch.success, dtype=bool),
        status=np.asarray([STATUS_FROM_CODE[int(c)].value for c in batch.status]),
        iterations=np.asarray(batch.iterations, dtype=float),
        position_error=np.asarray(batch.position_error, dtype=float),
        orientation_error=np.asarray(ori, dtype=float),
        time_s=np.asarray(batch.time_s, dtype=float),
        q=np.asarray(batch.q, dtype=float),
    )
