"""Every number of a reproduction: :class:`ReproduceData` (``data.json``, ``reproduce --json``)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from hydrolek_ik.sweep import StatsTable

REPRODUCE_FORMAT = "hydrolek-ik/reproduce@1"


@dataclass(frozen=True)
class GoalSearch:
    """The dense search for the paper's single goal.

    Attributes:
        samples: Configurations sampled uniformly within the limits.
        refine_starts: Nearest samples refined by least squares per reading.
        readings: The nearest readings, nearest first (see
            :func:`~hydrolek_ik.reproduce.search_goal_readings`).
        paper_frame_reading: The readings in the paper's y-up frame.
        elapsed_s: Wall time of the search [s].
    """

    samples: int
    refine_starts: int
    readings: tuple[dict[str, Any], ...]
    paper_frame_reading: tuple[dict[str, Any], ...]
    elapsed_s: float

    @property
    def best(self) -> dict[str, Any]:
        """The nearest reading."""
        return self.readings[0]

    def to_dict(self) -> dict[str, Any]:
        return {
            "samples": self.samples,
            "refine_starts": self.refine_starts,
            "readings": list(self.readings),
            "paper_frame_reading": list(self.paper_frame_reading),
            "elapsed_s": self.elapsed_s,
        }


@dataclass(frozen=True)
class SubstituteGoal:
    """The reachable stand-in for the paper's goal (:func:`~hydrolek_ik.reproduce.substitute_goal`)."""

    position_m: tuple[float, ...]
    q_rad: tuple[float, ...]
    fraction: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "position_m": list(self.position_m),
            "q_rad": list(self.q_rad),
            "fraction": self.fraction,
        }


@dataclass(frozen=True)
class ReproduceData:
    """Every number of the report, computed in the run.

    Attributes:
        quick: A ``--quick`` run.
        n: Targets of the sweep.
        seed: Their sampling seed.
        tolerances_m: The sweep's tolerances.
        chain: ``robot``, ``base``, ``tip`` of the arm.
        start: The start of every sweep solve (``"mid"``).
        solvers: Labels swept.
        missing: Wanted labels not swept, with the reason.
        optimised_stand_in: The label playing the paper's optimised state-space system.
        common_over: Labels whose common successes define the common set.
        results: The sweep's statistics.
        goal_search: The search for the single goal.
        substitute: Its reachable substitute.
        fig4: What :func:`~hydrolek_ik.reproduce.figures.figure4` returned.
        fig5: What :func:`~hydrolek_ik.reproduce.figures.figure5` returned.
        fig6: ``label -> PNG`` of the workspace figures.
        singularity: What :func:`~hydrolek_ik.reproduce.singularity_case` returned.
        singularity_study: The singularity study's summary (``singularity/summary.json``).
        robots_study: The cross-robot study's summary (``robots/robots.json``).
        files: ``success`` and ``time`` chart PNGs.
        environment: :func:`~hydrolek_ik.environment.environment_info`.
        sweep_s: Wall time of the sweep [s].
        elapsed_s: Wall time of the reproduction up to the report [s].
    """

    quick: bool
    n: int
    seed: int
    tolerances_m: tuple[float, ...]
    chain: Mapping[str, str]
    start: str
    solvers: tuple[str, ...]
    missing: Mapping[str, str]
    optimised_stand_in: str | None
    common_over: tuple[str, ...]
    results: StatsTable
    goal_search: GoalSearch
    substitute: SubstituteGoal
    fig4: Mapping[str, Any]
    fig5: Mapping[str, Any]
    fig6: Mapping[str, str]
    singularity: Mapping[str, Any]
    singularity_study: Mapping[str, Any]
    robots_study: Mapping[str, Any]
    files: Mapping[str, str]
    environment: Mapping[str, Any]
    sweep_s: float
    elapsed_s: float

    @property
    def tolerance_1mm(self) -> float:
        """The tolerance of the counts and Fig. 6: 1 mm if swept, else the tightest."""
        return 1e-3 if 1e-3 in self.tolerances_m else min(self.tolerances_m)

    def to_dict(self) -> dict[str, Any]:
        """The ``data.json`` document."""
        return {
            "format": REPRODUCE_FORMAT,
            "quick": self.quick,
            "n": self.n,
            "seed": self.seed,
            "tolerances_m": list(self.tolerances_m),
            "chain": dict(self.chain),
            "start": self.start,
            "solvers": list(self.solvers),
            "missing": dict(self.missing),
            "optimised_stand_in": self.optimised_stand_in,
            "common_over": list(self.common_over),
            "results": self.results.to_dict(),
            "goal_search": self.goal_search.to_dict(),
            "substitute": self.substitute.to_dict(),
            "fig4": self.fig4,
            "fig5": self.fig5,
            "fig6": dict(self.fig6),
            "singularity": self.singularity,
            "singularity_study": self.singularity_study,
            "robots_study": self.robots_study,
            "files": dict(self.files),
            "environment": self.environment,
            "sweep_s": self.sweep_s,
            "elapsed_s": self.elapsed_s,
        }
