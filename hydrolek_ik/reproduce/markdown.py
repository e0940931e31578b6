"""Markdown pieces of the report: table rows, tables, section headings, unit formatting.

Rows, tables and headings are :mod:`hydrolek_ik.markdown`'s (re-exported here); the unit
formatting is the report's own.
"""

from __future__ import annotations

from collections.abc import Iterable

from hydrolek_ik.markdown import row, section, table

__all__ = ["mm", "ms", "row", "section", "table", "xyz"]


def ms(value: float | None, digits: int = 3) -> str:
    """Seconds as milliseconds, ``n/a`` for None."""
    return "n/a" if value is None else f"{value * 1e3:.{digits}f}"


def mm(tol: float) -> str:
    """A tolerance in metres as ``"1 mm"``."""
    return f"{tol * 1e3:g} mm"


def xyz(values: Iterable[float], digits: int = 3) -> str:
    """``"1.000, 2.000, 3.000"``."""
    return ", ".join(f"{v:.{digits}f}" for v in values)
