"""Sweeps: several solvers x tolerances x targets, timed per solve, resumable on disk.

A sweep solves every target of a :class:`~hydrolek_ik.targets.TargetSet` with every
solver (a registered name, optionally with a preset: ``"ik-pid:paper-p"``) at every
position tolerance, each solve started from the same configuration. Each solve is timed
by the solver itself (:attr:`Result.time_s`, wall clock around the whole solve, model
loading and one warm-up solve per solver excluded).

With an output directory the sweep writes, in ``DIR``:

* ``run.json``: the run's *fingerprint* (chain, target hash, solvers and their parameter
  hashes, tolerances, start, restarts, limits), written before the first solve;
* ``solutions.csv``: one row per (solver, tolerance, target), appended and flushed as
  each solve finishes, columns ``solver, tolerance_m, index, success, status,
  iterations, position_error_m, time_s, q_1 .. q_n`` then ``preset, attempts,
  orientation_error_rad``;
* ``summary.json``: the per-(solver, tolerance) statistics, derived from ``solutions.csv``
  alone, plus the environment (versions, CPU);
* PNG plots (see :mod:`hydrolek_ik.plots`).

An interrupted sweep keeps every finished row; ``resume=True`` skips the rows already
present and refuses (:class:`SweepMismatch`) when ``run.json`` records other settings.
Rows are always in the canonical order (solver, tolerance, index) at the end, so a
resumed run produces the same file as an uninterrupted one (up to the measured times).

Failure to converge is a row with ``success = false``; misuse (unknown solver, preset,
a solver that cannot handle the targets) raises a :class:`UsageError` before any solve
and before any file is written.

**``all``.** The solver name ``"all"`` stands for every registered solver not otherwise
listed. Those *implied* solvers are held to a lower bar than named ones: one that
cannot solve the targets (e.g. a position-only solver and targets with orientations) is
left out with a notice (recorded under ``skipped`` in ``summary.json``), and a preset
given for every solver (``presets="paper"``) is applied only to the implied solvers that
have it, the others running with their default preset (a notice each). A solver named
explicitly must take the targets and the preset, else the sweep is refused.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import os
import sys
from collections import Counter
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from hydrolek_ik.environment import environment_info
from hydrolek_ik.exceptions import (
    InvalidOption,
    ParameterFileError,
    PresetNotFound,
    UsageError,
)
from hydrolek_ik.model import Chain, FloatArray
from hydrolek_ik.results import Result
from hydrolek_ik.solvers.base import SolveOptions, Solver
from hydrolek_ik.solvers.registry import create_solver, solver_names
from hydrolek_ik.targets import TargetSet

RUN_FORMAT = "hydrolek-ik/sweep-run@1"
SUMMARY_FORMAT = "hydrolek-ik/sweep-summary@1"

#: The leading columns of ``solutions.csv`` (the contract), before ``q_1 .. q_n``.
LEADING_COLUMNS = (
    "solver",
    "tolerance_m",
    "index",
    "success",
    "status",
    "iterations",
    "position_error_m",
    "time_s",
)
#: Columns after ``q_1 .. q_n``.
TRAILING_COLUMNS = ("preset", "attempts", "orientation_error_rad")

RUN_FILE = "run.json"
SOLUTIONS_FILE = "solutions.csv"
SUMMARY_FILE = "summary.json"

#: Default wall-clock budget per solve in sweeps [s]. Generous on purpose: a solve that
#: stops on the clock gives a timing-dependent row, which would make runs irreproducible.
DEFAULT_SWEEP_TIMEOUT = 10.0

#: Called after each row is written: ``progress(completed, total)``, both counting the
#: rows of this run only (a resumed run does not count the rows it skipped).
ProgressCallback = Callable[[int, int], None]

#: The solver name that stands for every registered solver not otherwise listed.
ALL_SOLVERS = "all"


class SweepMismatch(UsageError):
    """``resume`` was asked for a directory whose run used other targets or settings."""


# ---------------------------------------------------------------------------- specs
@dataclass(frozen=True)
class SolverSpec:
    """A solver of a sweep: a registered name and optionally a preset.

    Attributes:
        name: Registered solver name (``hydrolek-ik solvers``).
        preset: Preset name or parameter-file path; None = the solver's default.
    """

    name: str
    preset: str | None = None

    @property
    def label(self) -> str:
        """What the ``solver`` column holds: ``name`` or ``name:preset``."""
        return self.name if self.preset is None else f"{self.name}:{self.preset}"

    @classmethod
    def parse(cls, text: str | SolverSpec) -> SolverSpec:
        """``"dls"`` or ``"ik-pid:paper-p"`` (name, then an optional ``:preset``)."""
        if isinstance(text, SolverSpec):
            return text
        if not isinstance(text, str) or not text.strip():
            raise InvalidOption(f"solver must be a non-empty name; got {text!r}")
        name, sep, preset = text.strip().partition(":")
        if not name or (sep and not preset):
            raise InvalidOption(f"solver must be NAME or NAME:PRESET; got {text!r}")
        return cls(name, preset if sep else None)


def resolve_specs(
    solvers: Iterable[str | SolverSpec], presets: str | Mapping[str, str] | None = None
) -> list[SolverSpec]:
    """Solver specs with ``presets`` applied to those that name none.

    Args:
        solvers: Names, ``name:preset`` strings or specs.
        presets: One preset for every solver, or a mapping ``solver name -> preset``.

    Raises:
        InvalidOption: No solver, a malformed name, or two specs with the same label.
    """
    specs = [SolverSpec.parse(s) for s in solvers]
    if not specs:
        raise InvalidOption("a sweep needs at least one solver")
    out = []
    for spec in specs:
        preset = spec.preset
        if preset is None and presets is not None:
            preset = presets if isinstance(presets, str) else presets.get(spec.name)
        out.append(SolverSpec(spec.name, preset))
    labels = [s.label for s in out]
    dupes = sorted({x for x in labels if labels.count(x) > 1})
    if dupes:
        raise InvalidOption(f"solver listed twice: {', '.join(dupes)}")
    return out


def expand_all(solvers: Iterable[str | SolverSpec]) -> list[tuple[SolverSpec, bool]]:
    """Parse solver entries, replacing :data:`ALL_SOLVERS` by the registered solvers.

    Returns:
        ``(spec, implied)`` pairs: the listed entries in order (``implied = False``),
        then, if ``"all"`` is among them, every registered solver whose name is not
        itself listed as an entry (``implied = True``).

    Raises:
        InvalidOption: A malformed entry.
    """
    entries: list[tuple[SolverSpec, bool]] = []
    want_all = False
    for s in solvers:
        if isinstance(s, str) and s.strip() == ALL_SOLVERS:
            want_all = True
            continue
        entries.append((SolverSpec.parse(s), False))
    if want_all:
        listed = {spec.label for spec, _ in entries}
        entries += [(SolverSpec(name), True) for name in solver_names() if name not in listed]
    return entries


@dataclass
class SolverPlan:
    """The solvers a sweep runs, decided before any solve or file.

    Attributes:
        specs: Specs of the solvers to run (presets resolved).
        solvers: Their instances, in the same order.
        skipped: ``{"solver", "reason"}`` of each solver implied by ``all`` and left out.
        notices: One line per decision worth telling the user (skips, presets not applied).
    """

    specs: list[SolverSpec]
    solvers: list[Solver]
    skipped: list[dict[str, str]] = field(default_factory=list)
    notices: list[str] = field(default_factory=list)


def target_incompatibility(solver: Solver, targets: TargetSet) -> str | None:
    """Why ``solver`` (with its current parameters) cannot solve ``targets``; None if it can."""
    return solver.orientation_unsupported_reason() if targets.has_orientation else None


def plan_solvers(
    chain: Chain,
    solvers: Iterable[str | SolverSpec],
    targets: TargetSet,
    presets: str | Mapping[str, str] | None = None,
) -> SolverPlan:
    """Build every solver of a sweep and check it against the targets (no solve, no file).

    Args:
        chain: The chain.
        solvers: Names, ``name:preset`` strings, specs, or ``"all"`` (see :func:`expand_all`).
        targets: The sweep's targets.
        presets: One preset for every solver that names none, or ``solver name -> preset``.

    Raises:
        InvalidOption: No solver, a malformed or duplicate entry, or a named solver that
            cannot solve the targets.
        UsageError: A named solver lacks the preset given for every solver (the message
            points at ``--preset SOLVER=NAME``), a preset given for every solver fits
            none of them, or no solver is left.
        PresetNotFound: A preset named for one solver (``name:preset`` or a mapping) that
            it lacks.
    """
    entries = expand_all(solvers)
    if not entries:
        raise InvalidOption("a sweep needs at least one solver")
    plan = SolverPlan([], [])
    shared = presets if isinstance(presets, str) else None
    shared_used = False
    shared_error: UsageError | None = None
    for spec, implied in entries:
        preset = spec.preset
        from_shared = False
        if preset is None and presets is not None:
            if isinstance(presets, str):
                preset, from_shared = presets, True
            else:
                preset = presets.get(spec.name)
        try:
            solver = create_solver(spec.name, chain, preset)
        except (PresetNotFound, ParameterFileError) as exc:
            if not from_shared:
                raise
            shared_error = shared_error or exc
            if not implied:
                raise UsageError(
                    f"{exc}; --preset {preset} applies to every solver of the sweep: give "
                    f"a preset to one solver only with --preset SOLVER=NAME "
                    f"(or --solver SOLVER:NAME)"
                ) from exc
            solver = create_solver(spec.name, chain)
            plan.notices.append(
                f"solver {spec.name!r} has no preset {preset!r}: running it with its "
                f"preset {solver.preset!r} (--preset SOLVER=NAME gives one solver a preset)"
            )
            preset = None
        else:
            shared_used = shared_used or from_shared
        final = SolverSpec(spec.name, preset)
        reason = target_incompatibility(solver, targets)
        if reason is not None:
            if not implied:
                raise InvalidOption(
                    f"cannot sweep {final.label!r}: the targets have orientations and "
                    f"{reason}; use position-only targets (header x,y,z) or another solver"
                )
            plan.skipped.append({"solver": final.label, "reason": reason})
            plan.notices.append(
                f"skipping {final.label!r} (the targets have orientations): {reason}"
            )
            continue
        plan.specs.append(final)
        plan.solvers.append(solver)
    if shared is not None and not shared_used and shared_error is not None:
        raise UsageError(
            f"no solver of the sweep has preset {shared!r} (e.g. {shared_error}); name a "
            f"preset for one solver with --preset SOLVER=NAME"
        )
    if not plan.specs:
        raise UsageError(
            "no solver of the sweep can solve these targets: "
            + "; ".join(f"{s['solver']}: {s['reason']}" for s in plan.skipped)
        )
    labels = [s.label for s in plan.specs]
    dupes = sorted({x for x in labels if labels.count(x) > 1})
    if dupes:
        raise InvalidOption(f"solver listed twice: {', '.join(dupes)}")
    return plan


def check_tolerances(tolerances: Iterable[float]) -> list[float]:
    """Tolerances [m] as floats, each finite and > 0, duplicates removed (order kept)."""
    out: list[float] = []
    for t in tolerances:
        if isinstance(t, bool) or not isinstance(t, (int, float, np.floating, np.integer)):
            raise InvalidOption(f"tolerance must be a number in metres; got {t!r}")
        value = float(t)
        if not math.isfinite(value) or value <= 0:
            raise InvalidOption(f"tolerance must be finite and > 0 m; got {t!r}")
        if value not in out:
            out.append(value)
    if not out:
        raise InvalidOption("a sweep needs at least one tolerance")
    return out


def resolve_start(chain: Chain, start: str | npt.ArrayLike) -> tuple[str, FloatArray]:
    """The start configuration of every solve: ``"mid"``, ``"zero"`` (clipped) or a vector.

    Returns:
        ``(kind, q)`` where ``kind`` is ``"mid"``, ``"zero"`` or ``"q0"``; a given vector
        is clipped to the limits as :meth:`Solver.solve` would.
    """
    if isinstance(start, str):
        if start == "mid":
            return "mid", chain.mid_configuration.copy()
        if start == "zero":
            return "zero", chain.zero_configuration.copy()
        raise InvalidOption(f"start must be 'mid', 'zero' or a joint vector; got {start!r}")
    return "q0", chain.clip(chain.check_configuration(start, "q0"))


# ---------------------------------------------------------------------------- rows
@dataclass(frozen=True)
class SweepRow:
    """One solve of a sweep (one line of ``solutions.csv``)."""

    solver: str
    tolerance_m: float
    index: int
    success: bool
    status: str
    iterations: int
    position_error_m: float
    time_s: float
    q: tuple[float, ...]
    preset: str
    attempts: int
    orientation_error_rad: float | None

    @property
    def key(self) -> tuple[str, float, int]:
        """``(solver, tolerance_m, index)``: what identifies a row."""
        return (self.solver, self.tolerance_m, self.index)

    def fields(self) -> list[str]:
        """CSV fields (floats in shortest round-trip form, booleans ``true``/``false``)."""
        return [
            self.solver,
            _fmt(self.tolerance_m),
            str(self.index),
            "true" if self.success else "false",
            self.status,
            str(self.iterations),
            _fmt(self.position_error_m),
            _fmt(self.time_s),
            *(_fmt(v) for v in self.q),
            self.preset,
            str(self.attempts),
            "" if self.orientation_error_rad is None else _fmt(self.orientation_error_rad),
        ]

    @classmethod
    def from_fields(cls, fields: Sequence[str], n: int) -> SweepRow:
        """Parse the fields of a CSV line written by :meth:`fields` (``n`` joints)."""
        if len(fields) != len(LEADING_COLUMNS) + n + len(TRAILING_COLUMNS):
            raise ValueError(f"expected {len(LEADING_COLUMNS) + n + 3} fields, got {len(fields)}")
        if fields[3] not in ("true", "false"):
            raise ValueError(f"success must be true/false, got {fields[3]!r}")
        k = len(LEADING_COLUMNS)
        ori = fields[k + n + 2]
        return cls(
            solver=fields[0],
            tolerance_m=float(fields[1]),
            index=int(fields[2]),
            success=fields[3] == "true",
            status=fields[4],
            iterations=int(fields[5]),
            position_error_m=float(fields[6]),
            time_s=float(fields[7]),
            q=tuple(float(v) for v in fields[k : k + n]),
            preset=fields[k + n],
            attempts=int(fields[k + n + 1]),
            orientation_error_rad=None if ori == "" else float(ori),
        )

    @classmethod
    def from_result(
        cls, result: Result, label: str, preset: str, tolerance: float, index: int
    ) -> SweepRow:
        """The row of one solve."""
        return cls(
            solver=label,
            tolerance_m=tolerance,
            index=index,
            success=bool(result.success),
            status=result.status.value,
            iterations=int(result.iterations),
            position_error_m=float(result.position_error),
            time_s=float(result.time_s),
            q=tuple(float(v) for v in result.q),
            preset=preset,
            attempts=int(result.attempts),
            orientation_error_rad=(
                None if result.orientation_error is None else float(result.orientation_error)
            ),
        )


def _fmt(value: float) -> str:
    return repr(float(value))


def csv_header(n: int) -> list[str]:
    """Header of ``solutions.csv`` for a chain of ``n`` joints."""
    return [*LEADING_COLUMNS, *(f"q_{i}" for i in range(1, n + 1)), *TRAILING_COLUMNS]


def _csv_line(fields: Sequence[str]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(fields)
    return buf.getvalue()


def read_solutions(path: str | os.PathLike[str], n: int | None = None) -> list[SweepRow]:
    """Rows of a ``solutions.csv`` (a partly written last line is ignored).

    Args:
        path: The file.
        n: Number of joints; None = infer from the ``q_*`` columns of the header.

    Raises:
        UsageError: The file is not a sweep's ``solutions.csv``.
    """
    rows, _ = _read_solution_lines(Path(path), n)
    return [r for r, _ in rows]


def _read_solution_lines(path: Path, n: int | None) -> tuple[list[tuple[SweepRow, str]], int]:
    """Parsed complete rows with their raw lines, and the byte length of the valid prefix."""
    data = path.read_bytes()
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise UsageError(f"{path}: not a sweep's solutions.csv (not UTF-8 text)") from exc
    lines = text.splitlines(keepends=True)
    if not lines or not lines[0].endswith("\n"):
        return [], 0
    header = next(csv.reader([lines[0]]))
    if n is None:
        n = sum(1 for h in header if h.startswith("q_"))
    if header != csv_header(n):
        raise UsageError(
            f"{path}: header does not match a sweep of a {n}-joint chain "
            f"(expected {','.join(csv_header(n))})"
        )
    out: list[tuple[SweepRow, str]] = []
    valid = len(lines[0].encode())
    for lineno, line in enumerate(lines[1:], start=2):
        if not line.endswith("\n"):  # the interrupted last write
            break
        try:
            row = SweepRow.from_fields(next(csv.reader([line])), n)
        except (ValueError, StopIteration) as exc:
            if lineno == len(lines):  # a damaged last line: treat as not written
                break
            raise UsageError(f"{path}:{lineno}: not a sweep row: {exc}") from exc
        out.append((row, line))
        valid += len(line.encode())
    return out, valid


# ---------------------------------------------------------------------------- summary
def summarize(
    rows: Sequence[SweepRow],
    labels: Sequence[str] | None = None,
    tolerances: Sequence[float] | None = None,
    common_over: Sequence[str] | None = None,
) -> list[dict[str, Any]]:
    """Per-(solver, tolerance) statistics of sweep rows.

    Times are per solve [s]: median, 95th percentile (``numpy.percentile``, linear) and
    mean over all targets; ``*_common`` over the targets that every solver of
    ``common_over`` (default: all) solved at that tolerance, as the paper's Table II does.

    Returns:
        One dictionary per (solver, tolerance), in the order of ``labels`` then
        ``tolerances`` (default: order of first appearance in ``rows``).
    """
    labels = list(dict.fromkeys(r.solver for r in rows)) if labels is None else list(labels)
    if tolerances is None:
        tolerances = list(dict.fromkeys(r.tolerance_m for r in rows))
    groups: dict[tuple[str, float], list[SweepRow]] = {}
    for r in rows:
        groups.setdefault((r.solver, r.tolerance_m), []).append(r)
    common_labels = labels if common_over is None else [x for x in common_over if x in labels]
    common: dict[float, set[int]] = {}
    for tol in tolerances:
        sets = [{r.index for r in groups.get((x, tol), []) if r.success} for x in common_labels]
        common[tol] = set.intersection(*sets) if sets else set()
    out = []
    for label in labels:
        for tol in tolerances:
            group = sorted(groups.get((label, tol), []), key=lambda r: r.index)
            if not group:
                continue
            times = np.array([r.time_s for r in group])
            iters = np.array([r.iterations for r in group], dtype=float)
            ok = np.array([r.success for r in group])
            errs = np.array([r.position_error_m for r in group])
            in_common = np.array([r.index in common[tol] for r in group])
            out.append(
                {
                    "solver": label,
                    "preset": group[0].preset,
                    "tolerance_m": tol,
                    "n": len(group),
                    "successes": int(ok.sum()),
                    "success_rate": float(ok.mean()),
                    "median_time_s": float(np.median(times)),
                    "p95_time_s": float(np.percentile(times, 95)),
                    "mean_time_s": float(times.mean()),
                    "median_iterations": float(np.median(iters)),
                    "median_iterations_success": _median_or_none(iters[ok]),
                    "median_position_error_m": float(np.median(errs)),
                    "max_position_error_success_m": (float(errs[ok].max()) if ok.any() else None),
                    "statuses": dict(sorted(Counter(r.status for r in group).items())),
                    "failed_indices": [r.index for r in group if not r.success],
                    "common_n": int(in_common.sum()),
                    "common_over": list(common_labels),
                    "mean_time_s_common": _mean_or_none(times[in_common]),
                    "median_time_s_common": _median_or_none(times[in_common]),
                }
            )
    return out


def _median_or_none(values: npt.NDArray[Any]) -> float | None:
    return float(np.median(values)) if len(values) else None


def _mean_or_none(values: npt.NDArray[Any]) -> float | None:
    return float(np.mean(values)) if len(values) else None


# ---------------------------------------------------------------------------- fingerprint
def targets_digest(targets: TargetSet) -> str:
    """SHA-256 of the target positions (and rotations), float64 little-endian."""
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(targets.positions, dtype="<f8").tobytes())
    if targets.rotations is not None:
        h.update(b"R")
        h.update(np.ascontiguousarray(targets.rotations, dtype="<f8").tobytes())
    return h.hexdigest()


def _json_ready(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, dict):
        return {str(k): _json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_ready(v) for v in value]
    return value


def _params_digest(params: dict[str, Any]) -> str:
    text = json.dumps(_json_ready(params), sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()


def _fingerprint(
    chain: Chain,
    targets: TargetSet,
    specs: Sequence[SolverSpec],
    solvers: Sequence[Solver],
    tolerances: Sequence[float],
    orientation_tolerance: float,
    start_kind: str,
    start: FloatArray,
    attempts: int,
    restart_seed: int,
    max_iterations: int | None,
    timeout: float,
) -> dict[str, Any]:
    return {
        "chain": {
            "robot": chain.robot.name,
            "base": chain.base_frame,
            "tip": chain.tip_frame,
            "joint_names": list(chain.joint_names),
            "model_hash": chain.robot.model_hash,
        },
        "targets": {
            "n": len(targets),
            "sha256": targets_digest(targets),
            "orientation": targets.has_orientation,
        },
        "solvers": [
            {
                "label": spec.label,
                "name": spec.name,
                "preset": solver.preset,
                "params_sha256": _params_digest(solver.parameters_dict()),
            }
            for spec, solver in zip(specs, solvers, strict=True)
        ],
        "tolerances_m": list(tolerances),
        "orientation_tolerance_rad": orientation_tolerance,
        "start": {"kind": start_kind, "q": [float(v) for v in start]},
        "attempts": attempts,
        "restart_seed": restart_seed,
        "max_iterations": max_iterations,
        "timeout_s": timeout,
    }


def restart_seed_for(restart_seed: int, index: int) -> int:
    """Seed of the random restarts of target ``index``: same for every solver and tolerance."""
    return int(np.random.SeedSequence([restart_seed, index]).generate_state(1, dtype=np.uint32)[0])


# ---------------------------------------------------------------------------- the sweep
@dataclass
class SweepSummary:
    """What :func:`run_sweep` returns.

    Attributes:
        results: One statistics dictionary per (solver, tolerance), see :func:`summarize`.
        rows: Every row of the sweep, in canonical order.
        environment: :func:`environment_info` of this process.
        run: The run's fingerprint (as in ``run.json``).
        targets: Description of the target set (n, seed, source, sha256).
        out_dir: Output directory, or None.
        files: Files written (name -> path).
        rows_skipped: Rows found on disk and not solved again (resume).
        skipped: ``{"solver", "reason"}`` of each solver implied by ``all`` that was left
            out because it cannot solve the targets.
        notices: The notices of the solver planning (see :func:`plan_solvers`).
    """

    results: list[dict[str, Any]]
    rows: list[SweepRow]
    environment: dict[str, Any]
    run: dict[str, Any]
    targets: dict[str, Any]
    out_dir: Path | None = None
    files: dict[str, str] = field(default_factory=dict)
    rows_skipped: int = 0
    skipped: list[dict[str, str]] = field(default_factory=list)
    notices: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        """The ``summary.json`` / ``sweep --json`` document."""
        return {
            "format": SUMMARY_FORMAT,
            "results": self.results,
            "environment": self.environment,
            "targets": self.targets,
            "run": self.run,
            "rows_skipped": self.rows_skipped,
            "skipped": [dict(s) for s in self.skipped],
            "notices": list(self.notices),
            "files": self.files,
        }

    def rows_for(self, solver: str, tolerance: float) -> list[SweepRow]:
        """Rows of one solver label and tolerance, by target index."""
        return [r for r in self.rows if r.solver == solver and r.tolerance_m == tolerance]


def run_sweep(
    chain: Chain,
    solvers: Sequence[str | SolverSpec],
    targets: TargetSet,
    tolerances: Sequence[float],
    start: str | npt.ArrayLike = "mid",
    attempts: int = 1,
    restart_seed: int = 0,
    presets: str | Mapping[str, str] | None = None,
    out_dir: str | os.PathLike[str] | None = None,
    resume: bool = False,
    progress: ProgressCallback | None = None,
    *,
    orientation_tolerance: float = 1e-3,
    max_iterations: int | None = None,
    timeout: float = DEFAULT_SWEEP_TIMEOUT,
    overwrite: bool = False,
    plots: bool = True,
    trace_indices: Sequence[int] = (0,),
    common_over: Sequence[str] | None = None,
    notice: Callable[[str], None] | None = None,
) -> SweepSummary:
    """Solve every target with every solver at every tolerance.

    Args:
        chain: The chain (targets are in its base frame).
        solvers: Solver names, ``"name:preset"`` strings or :class:`SolverSpec`; ``"all"``
            adds every other registered solver (see :func:`plan_solvers` for how those
            are held to the targets and presets).
        targets: The targets.
        tolerances: Position tolerances [m], each > 0.
        start: ``"mid"`` (mid-range of the limits), ``"zero"`` (clipped to the limits) or
            a joint vector ``(n,)``; every solve starts there.
        attempts: Starts per solve (the start, then seeded random restarts).
        restart_seed: Seed of the restarts (target ``i`` uses
            :func:`restart_seed_for` ``(restart_seed, i)`` with every solver).
        presets: Preset for the solvers that name none: one for all (solvers implied by
            ``"all"`` that lack it keep their default), or per solver name.
        out_dir: Directory for ``run.json``, ``solutions.csv``, ``summary.json`` and the
            plots; None = keep everything in memory.
        resume: Complete the sweep already in ``out_dir`` (same fingerprint required).
        progress: ``progress(completed, total)`` after each row (may raise to stop;
            finished rows stay on disk).
        orientation_tolerance: [rad], for targets with an orientation.
        max_iterations: Iteration limit per attempt; None = each solver's default.
        timeout: Wall-clock budget per solve [s].
        overwrite: Replace a sweep already in ``out_dir`` instead of refusing.
        plots: Write the PNG plots into ``out_dir``.
        trace_indices: Targets whose error-against-iteration traces are plotted.
        common_over: Solver labels whose common successes define the ``*_common`` times
            (default: all solvers of the sweep).
        notice: Called with each one-line notice of the solver planning (a solver
            skipped, a preset not applied), before any solve.

    Raises:
        UsageError: Bad arguments, unknown solver or preset, a named solver that cannot
            solve these targets, or a directory holding another sweep; always before any
            solve and before any file is written.
    """
    if not isinstance(targets, TargetSet):
        raise InvalidOption(f"targets must be a TargetSet; got {type(targets).__name__}")
    tols = check_tolerances(tolerances)
    start_kind, q_start = resolve_start(chain, start)
    # Validates attempts, seeds, timeout and the iteration limit in one place.
    SolveOptions(
        position_tolerance=tols[0],
        orientation_tolerance=orientation_tolerance,
        max_iterations=max_iterations,
        timeout=timeout,
        attempts=attempts,
        seed=restart_seed,
    )
    bad_traces = [i for i in trace_indices if not 0 <= int(i) < len(targets)]
    if bad_traces:
        raise InvalidOption(f"trace indices out of range 0..{len(targets) - 1}: {bad_traces}")
    # Every solver is built and checked against the targets before any solve or file.
    solver_plan = plan_solvers(chain, solvers, targets, presets)
    specs, instances = solver_plan.specs, solver_plan.solvers
    if notice is not None:
        for line in solver_plan.notices:
            notice(line)
    fingerprint = _fingerprint(
        chain,
        targets,
        specs,
        instances,
        tols,
        float(orientation_tolerance),
        start_kind,
        q_start,
        int(attempts),
        int(restart_seed),
        max_iterations,
        float(timeout),
    )
    env = environment_info()
    tinfo = {
        "n": len(targets),
        "seed": targets.seed,
        "source": targets.metadata.get("source", "sampled" if targets.seed is not None else None),
        "sha256": fingerprint["targets"]["sha256"],
        "orientation": targets.has_orientation,
    }
    plan = [
        (spec, solver, tol) for spec, solver in zip(specs, instances, strict=True) for tol in tols
    ]
    order = {
        (spec.label, tol, i): k
        for k, (spec, tol, i) in enumerate(
            (spec, tol, i) for spec, _, tol in plan for i in range(len(targets))
        )
    }
    done: dict[tuple[str, float, int], tuple[SweepRow, str]] = {}
    out = Path(out_dir) if out_dir is not None else None
    files: dict[str, str] = {}
    csv_path: Path | None = None
    if out is not None:
        csv_path = out / SOLUTIONS_FILE
        done = _prepare_directory(out, fingerprint, env, tinfo, instances, chain, resume, overwrite)
        stray = [k for k in done if k not in order]
        if stray:
            raise SweepMismatch(
                f"{csv_path} holds rows that are not part of this sweep (e.g. {stray[0]}); "
                f"use another --out directory"
            )
        files["run"] = str(out / RUN_FILE)
        files["solutions"] = str(csv_path)
    skipped = len(done)
    total = len(order) - skipped
    completed = 0
    new_rows: dict[tuple[str, float, int], tuple[SweepRow, str]] = {}
    fh = None
    try:
        if csv_path is not None:
            fh = csv_path.open("a", encoding="utf-8", newline="")
            if fh.tell() == 0:
                fh.write(_csv_line(csv_header(chain.n)))
                fh.flush()
        for spec, solver, tol in plan:
            todo = [i for i in range(len(targets)) if (spec.label, tol, i) not in done]
            if not todo:
                continue
            _warm_up(solver, targets, q_start, tol, orientation_tolerance, max_iterations, timeout)
            for i in todo:
                opts = SolveOptions(
                    position_tolerance=tol,
                    orientation_tolerance=orientation_tolerance,
                    max_iterations=max_iterations,
                    timeout=timeout,
                    attempts=attempts,
                    seed=restart_seed_for(restart_seed, i),
                )
                result = solver.solve(targets[i], q0=q_start, options=opts)
                row = SweepRow.from_result(result, spec.label, solver.preset, tol, i)
                line = _csv_line(row.fields())
                if fh is not None:
                    fh.write(line)
                    fh.flush()
                new_rows[row.key] = (row, line)
                completed += 1
                if progress is not None:
                    progress(completed, total)
    finally:
        if fh is not None:
            fh.close()
    merged = {**done, **new_rows}
    ordered = sorted(merged.items(), key=lambda kv: order[kv[0]])
    rows = [row for _, (row, _) in ordered]
    if csv_path is not None:
        _ensure_canonical_order(csv_path, chain.n, [line for _, (_, line) in ordered])
    results = summarize(rows, [s.label for s in specs], tols, common_over)
    summary = SweepSummary(
        results=results,
        rows=rows,
        environment=env,
        run=fingerprint,
        targets=tinfo,
        out_dir=out,
        files=files,
        rows_skipped=skipped,
        skipped=solver_plan.skipped,
        notices=solver_plan.notices,
    )
    if out is not None:
        if plots:
            from hydrolek_ik import plots as plotting

            written = plotting.sweep_plots(
                out,
                chain,
                targets,
                summary,
                instances,
                specs,
                q_start,
                trace_indices,
                orientation_tolerance,
                max_iterations,
                timeout,
            )
            files.update({k: str(v) for k, v in written.items()})
        files["summary"] = str(out / SUMMARY_FILE)
        _atomic_write_json(out / SUMMARY_FILE, summary.to_dict())
    return summary


def _warm_up(
    solver: Solver,
    targets: TargetSet,
    start: FloatArray,
    tol: float,
    ori_tol: float,
    max_iterations: int | None,
    timeout: float,
) -> None:
    """One untimed solve so that first-call costs (allocation, caches) stay out of the rows."""
    opts = SolveOptions(
        position_tolerance=tol,
        orientation_tolerance=ori_tol,
        max_iterations=max_iterations,
        timeout=timeout,
    )
    solver.solve(targets[0], q0=start, options=opts)


def _prepare_directory(
    out: Path,
    fingerprint: dict[str, Any],
    env: dict[str, Any],
    tinfo: dict[str, Any],
    solvers: Sequence[Solver],
    chain: Chain,
    resume: bool,
    overwrite: bool,
) -> dict[tuple[str, float, int], tuple[SweepRow, str]]:
    """Create or check ``out``; returns the rows already done (resume)."""
    if out.exists() and not out.is_dir():
        raise UsageError(f"output path {out} exists and is not a directory")
    out.mkdir(parents=True, exist_ok=True)
    run_path, csv_path = out / RUN_FILE, out / SOLUTIONS_FILE
    existing = run_path.exists() or csv_path.exists()
    done: dict[tuple[str, float, int], tuple[SweepRow, str]] = {}
    if existing and resume:
        if not run_path.exists():
            raise SweepMismatch(
                f"{out} has {SOLUTIONS_FILE} but no {RUN_FILE}: cannot check it is the same "
                f"sweep; use another --out directory"
            )
        try:
            previous = json.loads(run_path.read_text(encoding="utf-8"))
            old = previous["fingerprint"]
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise SweepMismatch(f"{run_path} is not a sweep's run file: {exc}") from exc
        if previous.get("format") != RUN_FORMAT or old != _json_ready(fingerprint):
            keys = (
                sorted(
                    k
                    for k in set(old) | set(fingerprint)
                    if old.get(k) != _json_ready(fingerprint.get(k))
                )
                if isinstance(old, dict)
                else ["format"]
            )
            raise SweepMismatch(
                f"cannot resume {out}: the existing run used different "
                f"{', '.join(keys) or 'settings'}; rerun with the same targets and settings, "
                f"or use another --out directory (or --overwrite)"
            )
        if csv_path.exists():
            lines, valid = _read_solution_lines(csv_path, chain.n)
            if valid == 0:
                csv_path.unlink()
            elif valid < csv_path.stat().st_size:  # drop the half-written last line
                with csv_path.open("r+b") as fh:
                    fh.truncate(valid)
            for row, line in lines:
                if row.key in done:
                    raise UsageError(f"{csv_path}: row {row.key} appears twice")
                done[row.key] = (row, line)
        return done
    if existing and not overwrite:
        raise UsageError(
            f"{out} already holds a sweep; pass --resume to complete it or --overwrite to "
            f"replace it"
        )
    for name in (RUN_FILE, SOLUTIONS_FILE, SUMMARY_FILE):
        (out / name).unlink(missing_ok=True)
    _atomic_write_json(
        run_path,
        {
            "format": RUN_FORMAT,
            "fingerprint": fingerprint,
            "targets": tinfo,
            "solver_parameters": {
                entry["label"]: _json_ready(s.parameters_dict())
                for entry, s in zip(fingerprint["solvers"], solvers, strict=True)
            },
            "environment": env,
            "command": sys.argv,
        },
    )
    return done


def _ensure_canonical_order(path: Path, n: int, lines: list[str]) -> None:
    """Rewrite ``path`` (atomically) if its rows are not already in canonical order."""
    current, _ = _read_solution_lines(path, n)
    if [line for _, line in current] == lines:
        return
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("w", encoding="utf-8", newline="") as fh:
        fh.write(_csv_line(csv_header(n)))
        fh.writelines(lines)
    os.replace(tmp, path)


def _atomic_write_json(path: Path, obj: Any) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(_json_ready(obj), indent=2) + "\n", encoding="utf-8")
    os.replace(tmp, path)


__all__ = [
    "ALL_SOLVERS",
    "DEFAULT_SWEEP_TIMEOUT",
    "LEADING_COLUMNS",
    "TRAILING_COLUMNS",
    "SolverPlan",
    "SolverSpec",
    "SweepMismatch",
    "SweepRow",
    "SweepSummary",
    "check_tolerances",
    "csv_header",
    "environment_info",
    "expand_all",
    "plan_solvers",
    "read_solutions",
    "resolve_specs",
    "resolve_start",
    "restart_seed_for",
    "run_sweep",
    "summarize",
    "target_incompatibility",
    "targets_digest",
]
