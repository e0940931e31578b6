"""A sweep on disk: the run's fingerprint (``run.json``), resume checks and atomic writes.

``run.json`` records the fingerprint of a run (chain, target hash, solvers and their
parameter hashes, tolerances, start, restarts, limits) before the first solve; resuming
requires the same fingerprint, so that the rows already in ``solutions.csv`` belong to the
sweep being completed.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from hydrolek_ik.exceptions import UsageError
from hydrolek_ik.model import Chain, FloatArray
from hydrolek_ik.solvers.base import Solver
from hydrolek_ik.sweep.config import SweepConfig
from hydrolek_ik.sweep.rows import RowKey, SweepRow, csv_header, csv_line, read_solution_lines
from hydrolek_ik.sweep.specs import SolverPlan
from hydrolek_ik.targets import TargetSet

RUN_FORMAT = "hydrolek-ik/sweep-run@1"

RUN_FILE = "run.json"
SOLUTIONS_FILE = "solutions.csv"
SUMMARY_FILE = "summary.json"

#: Rows found on disk: key -> (row, its line as written).
DoneRows = dict[RowKey, tuple[SweepRow, str]]


class SweepMismatch(UsageError):
    """``resume`` was asked for a directory whose run used other targets or settings."""


# ---------------------------------------------------------------------------- fingerprint
def targets_digest(targets: TargetSet) -> str:
    """SHA-256 of the target positions (and rotations), float64 little-endian."""
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(targets.positions, dtype="<f8").tobytes())
    if targets.rotations is not None:
        h.update(b"R")
        h.update(np.ascontiguousarray(targets.rotations, dtype="<f8").tobytes())
    return h.hexdigest()


def json_ready(value: Any) -> Any:
    """``value`` with numpy arrays and scalars as lists and Python numbers, tuples as lists."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    return value


def _params_digest(params: dict[str, Any]) -> str:
    text = json.dumps(json_ready(params), sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()


def fingerprint(
    chain: Chain,
    targets: TargetSet,
    plan: SolverPlan,
    tolerances: Sequence[float],
    start: tuple[str, FloatArray],
    config: SweepConfig,
) -> dict[str, Any]:
    """What makes two runs the same sweep (the ``fingerprint`` of ``run.json``).

    Args:
        chain: The chain.
        targets: The targets.
        plan: The solvers.
        tolerances: The checked tolerances.
        start: ``(kind, q)`` from :func:`~hydrolek_ik.sweep.resolve_start`.
        config: The sweep's settings (restarts, limits, orientation tolerance).
    """
    start_kind, q_start = start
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
            for spec, solver in zip(plan.specs, plan.solvers, strict=True)
        ],
        "tolerances_m": list(tolerances),
        "orientation_tolerance_rad": float(config.orientation_tolerance),
        "start": {"kind": start_kind, "q": [float(v) for v in q_start]},
        "attempts": int(config.attempts),
        "restart_seed": int(config.restart_seed),
        "max_iterations": config.max_iterations,
        "timeout_s": float(config.timeout),
    }


def targets_info(targets: TargetSet, run: dict[str, Any]) -> dict[str, Any]:
    """The ``targets`` section of ``run.json`` and ``summary.json`` (n, seed, source, hash)."""
    return {
        "n": len(targets),
        "seed": targets.seed,
        "source": targets.metadata.get("source", "sampled" if targets.seed is not None else None),
        "sha256": run["targets"]["sha256"],
        "orientation": targets.has_orientation,
    }


def run_document(
    run: dict[str, Any],
    targets: dict[str, Any],
    solvers: Sequence[Solver],
    environment: dict[str, Any],
) -> dict[str, Any]:
    """The content of ``run.json``: fingerprint, targets, full solver parameters, environment."""
    return {
        "format": RUN_FORMAT,
        "fingerprint": run,
        "targets": targets,
        "solver_parameters": {
            entry["label"]: json_ready(s.parameters_dict())
            for entry, s in zip(run["solvers"], solvers, strict=True)
        },
        "environment": environment,
        "command": sys.argv,
    }


# ---------------------------------------------------------------------------- the directory
class SweepDirectory:
    """The files of one sweep: ``run.json``, ``solutions.csv``, ``summary.json`` in ``root``.

    Args:
        root: The directory.
        n_joints: Joints of the chain (the ``q_*`` columns).
    """

    def __init__(self, root: Path, n_joints: int) -> None:
        self.root = root
        self.n_joints = n_joints
        self.run_path = root / RUN_FILE
        self.solutions_path = root / SOLUTIONS_FILE
        self.summary_path = root / SUMMARY_FILE

    def prepare(
        self, run: dict[str, Any], document: dict[str, Any], resume: bool, overwrite: bool
    ) -> DoneRows:
        """Create or check the directory; the rows already done (resume).

        A new sweep (or ``overwrite``) removes the files of an earlier one and writes
        ``document`` as ``run.json``; ``resume`` checks that ``run.json`` holds ``run``
        and drops a half-written last line of ``solutions.csv``.

        Raises:
            SweepMismatch: ``resume`` of a directory holding another sweep.
            UsageError: The path is a file, or holds a sweep and neither ``resume`` nor
                ``overwrite`` is given.
        """
        out = self.root
        if out.exists() and not out.is_dir():
            raise UsageError(f"output path {out} exists and is not a directory")
        out.mkdir(parents=True, exist_ok=True)
        existing = self.run_path.exists() or self.solutions_path.exists()
        if existing and resume:
            self._check_same_run(run)
            return self._done_rows()
        if existing and not overwrite:
            raise UsageError(
                f"{out} already holds a sweep; pass --resume to complete it or --overwrite to "
                f"replace it"
            )
        for path in (self.run_path, self.solutions_path, self.summary_path):
            path.unlink(missing_ok=True)
        atomic_write_json(self.run_path, document)
        return {}

    def _check_same_run(self, run: dict[str, Any]) -> None:
        """Refuse to resume unless ``run.json`` records the fingerprint ``run``."""
        out, run_path = self.root, self.run_path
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
        if previous.get("format") == RUN_FORMAT and old == json_ready(run):
            return
        keys = (
            sorted(k for k in set(old) | set(run) if old.get(k) != json_ready(run.get(k)))
            if isinstance(old, dict)
            else ["format"]
        )
        raise SweepMismatch(
            f"cannot resume {out}: the existing run used different "
            f"{', '.join(keys) or 'settings'}; rerun with the same targets and settings, "
            f"or use another --out directory (or --overwrite)"
        )

    def _done_rows(self) -> DoneRows:
        """The complete rows of ``solutions.csv``, after cutting off a half-written last line."""
        csv_path = self.solutions_path
        done: DoneRows = {}
        if not csv_path.exists():
            return done
        lines, valid = read_solution_lines(csv_path, self.n_joints)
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

    @contextmanager
    def appending(self) -> Iterator[Callable[[str], None]]:
        """``write(line)``: append one line to ``solutions.csv`` and flush it (header first)."""
        with self.solutions_path.open("a", encoding="utf-8", newline="") as fh:
            if fh.tell() == 0:
                fh.write(csv_line(csv_header(self.n_joints)))
                fh.flush()

            def write(line: str) -> None:
                fh.write(line)
                fh.flush()

            yield write

    def ensure_canonical_order(self, lines: list[str]) -> None:
        """Rewrite ``solutions.csv`` (atomically) if its rows are not already ``lines``."""
        path, n = self.solutions_path, self.n_joints
        current, _ = read_solution_lines(path, n)
        if [line for _, line in current] == lines:
            return
        tmp = path.with_name(path.name + ".tmp")
        with tmp.open("w", encoding="utf-8", newline="") as fh:
            fh.write(csv_line(csv_header(n)))
            fh.writelines(lines)
        os.replace(tmp, path)

    def write_summary(self, document: dict[str, Any]) -> None:
        """Write ``summary.json`` atomically."""
        atomic_write_json(self.summary_path, document)


def atomic_write_json(path: Path, obj: Any) -> None:
    """Write ``obj`` as indented JSON through a temporary file and a rename."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(json_ready(obj), indent=2) + "\n", encoding="utf-8")
    os.replace(tmp, path)
