"""The settings of a sweep other than its solvers, targets and tolerances: :class:`SweepConfig`."""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy.typing as npt

from hydrolek_ik.solvers.base import SolveOptions
from hydrolek_ik.sweep.specs import Presets

#: Default wall-clock budget per solve in sweeps [s]. Generous on purpose: a solve that
#: stops on the clock gives a timing-dependent row, which would make runs irreproducible.
DEFAULT_SWEEP_TIMEOUT = 10.0

#: Called after each row is written: ``progress(completed, total)``, both counting the
#: rows of this run only (a resumed run does not count the rows it skipped).
ProgressCallback = Callable[[int, int], None]


@dataclass(frozen=True)
class SweepConfig:
    """How a sweep solves, where it writes, and whom it tells.

    Attributes:
        start: ``"mid"`` (mid-range of the limits), ``"zero"`` (clipped to the limits) or
            a joint vector ``(n,)``; every solve starts there.
        attempts: Starts per solve (the start, then seeded random restarts).
        restart_seed: Seed of the restarts (target ``i`` uses
            :func:`~hydrolek_ik.sweep.restart_seed_for` ``(restart_seed, i)`` with every
            solver).
        presets: Preset for the solvers that name none: one for all (solvers implied by
            ``"all"`` that lack it keep their default), or per solver name.
        orientation_tolerance: [rad], for targets with an orientation.
        max_iterations: Iteration limit per attempt; None = each solver's default.
        timeout: Wall-clock budget per solve [s].
        collision: A :class:`~hydrolek_ik.collision.CollisionChecker` for the chain: every
            solver checks its answers with it (rows get ``min_clearance_m`` and
            ``closest_pair``; ``in_collision`` answers are failures), or None.
        out_dir: Directory for ``run.json``, ``targets.csv``, ``solutions.csv``,
            ``summary.json`` and the plots; None = keep everything in memory.
        resume: Complete the sweep already in ``out_dir`` (same fingerprint required; an
            empty or new directory starts the sweep).
        overwrite: Replace a sweep already in ``out_dir`` instead of refusing.
        plots: Write the PNG plots into ``out_dir``.
        trace_indices: Targets whose error-against-iteration traces are plotted.
        common_over: Solver labels whose common successes define the ``*_common`` times
            (default: all solvers of the sweep).
        progress: ``progress(completed, total)`` after each row (may raise to stop;
            finished rows stay on disk).
        notice: Called with each one-line notice: of the solver planning (a solver
            skipped, a preset not applied) before any solve, then of floating-point
            errors while solving and of plots skipped.
    """

    start: str | npt.ArrayLike = "mid"
    attempts: int = 1
    restart_seed: int = 0
    presets: Presets = None
    orientation_tolerance: float = 1e-3
    max_iterations: int | None = None
    timeout: float = DEFAULT_SWEEP_TIMEOUT
    collision: Any = None
    out_dir: str | os.PathLike[str] | None = None
    resume: bool = False
    overwrite: bool = False
    plots: bool = True
    trace_indices: Sequence[int] = (0,)
    common_over: Sequence[str] | None = None
    progress: ProgressCallback | None = None
    notice: Callable[[str], None] | None = None

    @classmethod
    def build(cls, config: SweepConfig | None, options: Mapping[str, Any]) -> SweepConfig:
        """``config`` (default: all defaults) with the fields named in ``options`` replaced."""
        if config is None:
            return cls(**options)
        if not isinstance(config, SweepConfig):
            raise TypeError(f"config must be a SweepConfig; got {type(config).__name__}")
        return dataclasses.replace(config, **options) if options else config

    def solve_options(self, tolerance: float, seed: int | None = None) -> SolveOptions:
        """Options of a timed solve; ``seed`` is the target's restart seed (None: ``restart_seed``).

        Raises:
            InvalidOption: A bad ``attempts``, seed, ``timeout``, tolerance or iteration limit.
        """
        return SolveOptions(
            position_tolerance=tolerance,
            orientation_tolerance=self.orientation_tolerance,
            max_iterations=self.max_iterations,
            timeout=self.timeout,
            attempts=self.attempts,
            seed=self.restart_seed if seed is None else seed,
        )

    def single_start_options(self, tolerance: float, record_trace: bool = False) -> SolveOptions:
        """Options of an untimed solve from the start alone (warm-up, traces)."""
        return SolveOptions(
            position_tolerance=tolerance,
            orientation_tolerance=self.orientation_tolerance,
            max_iterations=self.max_iterations,
            timeout=self.timeout,
            record_trace=record_trace,
        )
