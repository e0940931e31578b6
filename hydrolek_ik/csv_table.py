"""Reading the numeric CSV files of the project (target files, path files): one header
line from a fixed set, then rows of numbers; blank rows skipped; errors name the line.

Each reader checks its own value rules (finiteness, units) on the rows returned here and
raises its own exception class, passed in.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence

from hydrolek_ik.exceptions import HydrolekError


def numeric_rows(
    text: str,
    source: str,
    headers: Sequence[Sequence[str]],
    header_rule: str,
    error: type[HydrolekError],
) -> tuple[list[str], list[tuple[int, list[float]]]]:
    """The header and the ``(line number, values)`` of every non-blank data row of ``text``.

    Args:
        text: The file's content.
        source: Where it came from (the prefix of every message).
        headers: The accepted headers (column names, compared after stripping spaces).
        header_rule: How the accepted headers are described in the message.
        error: The exception class raised for every problem.

    Raises:
        error: Not CSV, empty, a header not in ``headers``, a row of another length than
            the header, or a value that is not a number.
    """
    try:
        rows = list(csv.reader(io.StringIO(text, newline="")))
    except csv.Error as exc:
        raise error(f"{source}: not valid CSV: {exc}") from exc
    if not rows:
        raise error(f"{source}: empty file")
    header = [h.strip() for h in rows[0]]
    if header not in [list(h) for h in headers]:
        raise error(f"{source}: header must be {header_rule}; got {','.join(header)!r}")
    out = []
    for lineno, row in enumerate(rows[1:], start=2):
        if not row or all(not c.strip() for c in row):
            continue
        if len(row) != len(header):
            raise error(f"{source}:{lineno}: expected {len(header)} values, got {len(row)}")
        try:
            out.append((lineno, [float(c) for c in row]))
        except ValueError as exc:
            raise error(f"{source}:{lineno}: {exc}") from exc
    return header, out


__all__ = ["numeric_rows"]
