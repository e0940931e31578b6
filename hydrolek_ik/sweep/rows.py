"""One row per solve: :class:`SweepRow` and the ``solutions.csv`` format (header, read, write).

Columns: ``solver, tolerance_m, index, success, status, iterations, position_error_m,
time_s, q_1 .. q_n, preset, attempts, orientation_error_rad``; floats in shortest
round-trip form, booleans ``true``/``false``, an absent orientation error empty.
"""

from __future__ import annotations

import csv
import io
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from hydrolek_ik.exceptions import UsageError
from hydrolek_ik.results import Result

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

#: What identifies a row: ``(solver label, tolerance_m, target index)``.
RowKey = tuple[str, float, int]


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
    def key(self) -> RowKey:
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
        k = len(LEADING_COLUMNS)
        expected = k + n + len(TRAILING_COLUMNS)
        if len(fields) != expected:
            raise ValueError(f"expected {expected} fields, got {len(fields)}")
        solver, tolerance, index, success, status, iterations, error, time_s = fields[:k]
        preset, attempts, ori = fields[k + n :]
        if success not in ("true", "false"):
            raise ValueError(f"success must be true/false, got {success!r}")
        return cls(
            solver=solver,
            tolerance_m=float(tolerance),
            index=int(index),
            success=success == "true",
            status=status,
            iterations=int(iterations),
            position_error_m=float(error),
            time_s=float(time_s),
            q=tuple(float(v) for v in fields[k : k + n]),
            preset=preset,
            attempts=int(attempts),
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


def csv_line(fields: Sequence[str]) -> str:
    """One CSV line (``\\n``-terminated) of ``fields``."""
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
    rows, _ = read_solution_lines(Path(path), n)
    return [r for r, _ in rows]


def read_solution_lines(path: Path, n: int | None) -> tuple[list[tuple[SweepRow, str]], int]:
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
