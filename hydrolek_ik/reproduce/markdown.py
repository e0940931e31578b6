"""Markdown pieces of the report: table rows, tables, section headings, unit formatting."""

from __future__ import annotations

from collections.abc import Iterable, Sequence


def row(cells: Iterable[object]) -> str:
    """``| a | b |``; an empty cell is a single space (``| |``)."""
    return "|" + "|".join(f" {c} " if str(c) else " " for c in cells) + "|"


def table(header: Sequence[object], rows: Iterable[Iterable[object]] = ()) -> list[str]:
    """A table: header, the ``|---|`` line, then the rows."""
    return [row(header), "|" + "---|" * len(header), *(row(r) for r in rows)]


def section(title: str) -> list[str]:
    """A ``##`` heading with a blank line on each side."""
    return ["", f"## {title}", ""]


def ms(value: float | None, digits: int = 3) -> str:
    """Seconds as milliseconds, ``n/a`` for None."""
    return "n/a" if value is None else f"{value * 1e3:.{digits}f}"


def mm(tol: float) -> str:
    """A tolerance in metres as ``"1 mm"``."""
    return f"{tol * 1e3:g} mm"


def xyz(values: Iterable[float], digits: int = 3) -> str:
    """``"1.000, 2.000, 3.000"``."""
    return ", ".join(f"{v:.{digits}f}" for v in values)
