"""The singularity study's solving: every solver configuration on one family's cases.

:func:`run_family` solves every case of a family (:mod:`~hydrolek_ik.studies.families`)
with every built-in solver and preset that takes the family's kind of target, and
measures the distance to the singular set at each start, each target's source and each
answer; :func:`case_rows` gives the ``cases.csv`` rows. The whole study (families,
summary, files) is :func:`hydrolek_ik.studies.singularity_study.run_singularity`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from hydrolek_ik.exceptions import InvalidOption
from hydrolek_ik.model import FloatArray
from hydrolek_ik.solvers.base import SolveOptions
from hydrolek_ik.studies.cases import Outcome, solve_cases, solver_configs
from hydrolek_ik.studies.conditioning import manipulability, sigma_min
from hydrolek_ik.studies.families import FAMILIES, Family

SINGULARITY_FORMAT = "hydrolek-ik/singularity@1"

#: Columns of ``cases.csv`` (units in the names).
CASE_COLUMNS = (
    "family",
    "solver",
    "case",
    "group",
    "start_offset_rad",
    "sigma_start",
    "sigma_source",
    "sigma_answer",
    "manipulability_start",
    "manipulability_answer",
    "success",
    "status",
    "iterations",
    "position_error_m",
    "orientation_error_rad",
    "time_s",
)


@dataclass(frozen=True)
class SingularityConfig:
    """Settings of :func:`run_singularity`.

    Attributes:
        n: Cases per family.
        seed: Seed of every family.
        tolerance: Position tolerance [m].
        orientation_tolerance: Orientation tolerance [rad] (pose families).
        families: Family names (:data:`~hydrolek_ik.studies.families.FAMILIES`).
        timeout: Wall-clock limit per solve [s].
        quick: Smaller searches for the conditioning facts and the set points (tests,
            ``reproduce --quick``).
    """

    n: int = 120
    seed: int = 0
    tolerance: float = 1e-3
    orientation_tolerance: float = 1e-3
    families: tuple[str, ...] = FAMILIES
    timeout: float = 10.0
    quick: bool = False

    def validate(self) -> None:
        """Raise :class:`InvalidOption` for out-of-range settings."""
        if not isinstance(self.n, int) or self.n < 1:
            raise InvalidOption(f"n must be an integer >= 1; got {self.n!r}")
        for name in ("tolerance", "orientation_tolerance", "timeout"):
            v = getattr(self, name)
            if not math.isfinite(v) or v <= 0:
                raise InvalidOption(f"{name} must be a finite number > 0; got {v!r}")
        bad = [f for f in self.families if f not in FAMILIES]
        if bad or not self.families:
            raise InvalidOption(f"families must be among {', '.join(FAMILIES)}; got {bad}")


@dataclass(frozen=True)
class FamilyRun:
    """One family and every solver configuration's outcome on it.

    Attributes:
        family: The family.
        outcomes: One per solver configuration, in report order.
        sigma_start: ``(N,)`` at the starts.
        sigma_source: ``(N,)`` at the targets' source configurations.
        manipulability_start: ``(N,)`` at the starts.
        sigma_answer: ``label -> (N,)`` at each configuration's answers.
        manipulability_answer: ``label -> (N,)``.
    """

    family: Family
    outcomes: list[Outcome]
    sigma_start: FloatArray
    sigma_source: FloatArray
    manipulability_start: FloatArray
    sigma_answer: dict[str, FloatArray]
    manipulability_answer: dict[str, FloatArray]


def run_family(
    family: Family, config: SingularityConfig, say: Callable[[str], None] = lambda _m: None
) -> FamilyRun:
    """Every solver configuration that takes the family's targets, on every case."""
    chain, rows = family.chain, family.rows
    pose = family.cases.targets.has_orientation
    options = SolveOptions(
        position_tolerance=config.tolerance,
        orientation_tolerance=config.orientation_tolerance,
        timeout=config.timeout,
    )
    outcomes, sig_ans, man_ans = [], {}, {}
    for cfg in solver_configs(chain, pose):
        t0 = time.perf_counter()
        out = solve_cases(cfg.create(chain), cfg.label, family.cases, options)
        outcomes.append(out)
        sig_ans[cfg.label] = sigma_min(chain, out.q, rows)
        man_ans[cfg.label] = manipulability(chain, out.q, rows)
        say(
            f"  {family.name} {cfg.label}: {int(out.success.sum())}/{len(out.success)} "
            f"({time.perf_counter() - t0:.1f} s)"
        )
    return FamilyRun(
        family=family,
        outcomes=outcomes,
        sigma_start=family.sigma_start,
        sigma_source=family.sigma_source,
        manipulability_start=manipulability(chain, family.cases.starts, rows),
        sigma_answer=sig_ans,
        manipulability_answer=man_ans,
    )


def case_rows(run: FamilyRun) -> list[list[Any]]:
    """The ``cases.csv`` rows of one family (:data:`CASE_COLUMNS`)."""
    fam = run.family
    rows = []
    for out in run.outcomes:
        for i in range(len(fam.cases)):
            rows.append(
                [
                    fam.name,
                    out.label,
                    i,
                    fam.cases.groups[i],
                    fam.offset[i],
                    run.sigma_start[i],
                    run.sigma_source[i],
                    run.sigma_answer[out.label][i],
                    run.manipulability_start[i],
                    run.manipulability_answer[out.label][i],
                    int(out.success[i]),
                    out.status[i],
                    int(out.iterations[i]),
                    out.position_error[i],
                    out.orientation_error[i],
                    out.time_s[i],
                ]
            )
    return rows


def groups_in_order(values: Sequence[str]) -> list[str]:
    """Distinct group labels, mid-range first, then by increasing start offset."""

    def key(label: str) -> float:
        if "offset" not in label:
            return -1.0
        return float(label.split("offset ")[1].split(" ")[0])

    return sorted(set(values), key=key)
