"""Markdown pieces every report shares: table rows, tables, section headings.

The reproduce report (:mod:`hydrolek_ik.reproduce.markdown` adds its unit formatting) and
the studies' pages (:mod:`hydrolek_ik.studies`) build their text from these.
"""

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
