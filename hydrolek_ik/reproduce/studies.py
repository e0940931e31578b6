"""The studies the reproduction runs beside the paper's case study (their folders in ``out``).

``singularity/`` (:func:`~hydrolek_ik.studies.singularity_study.run_singularity`) and
``robots/`` (:func:`~hydrolek_ik.studies.robots_report.run_robots`), at the sizes of the
reproduction's :class:`~hydrolek_ik.reproduce.run.Budget`; the report reads their
summaries (``report_studies``). A study that cannot run is recorded as
``{"pending": why}``, like the paper's own parts.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from hydrolek_ik.exceptions import HydrolekError
from hydrolek_ik.model import Chain


def singularity_study(
    chain: Chain,
    out: Path,
    n: int,
    families: tuple[str, ...],
    quick: bool,
    log: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """The singularity study's summary (``out/singularity``), or ``{"pending": why}``."""
    from hydrolek_ik.studies.singularity import SingularityConfig
    from hydrolek_ik.studies.singularity_study import run_singularity

    config = SingularityConfig(n=n, families=families, quick=quick, figures=not quick)
    try:
        study = run_singularity(out / "singularity", chain, config, log)
    except HydrolekError as exc:
        return {"pending": f"singularity study failed: {exc}"}
    return {**study.summary, "folder": "singularity"}


def robots_study(
    out: Path,
    robots: tuple[str, ...],
    n: int,
    tune: bool,
    log: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """The cross-robot study's summary (``out/robots``), or ``{"pending": why}``."""
    from hydrolek_ik.studies.robots import RobotsConfig
    from hydrolek_ik.studies.robots_report import run_robots

    try:
        summary, _, _ = run_robots(out / "robots", RobotsConfig(robots=robots, n=n, tune=tune), log)
    except HydrolekError as exc:
        return {"pending": f"robots study failed: {exc}"}
    return {**summary, "folder": "robots"}
