"""Writing output files safely: strict JSON, atomic writes, output locations checked up front.

Every command that writes uses these, so that (a) a location that cannot be written is
reported in one line *before* any expensive work, (b) a file is never left half-written
(temp file in the same directory, then an atomic rename), and (c) every JSON document is
standard JSON: non-finite numbers become ``null`` (the document's status fields say why),
never ``NaN``/``Infinity``, which strict parsers reject.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from hydrolek_ik.exceptions import OutputError


def _process_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


#: Permission bits of new files (mkstemp creates 0600; written files get the usual 0666 & ~umask).
_FILE_MODE = 0o666 & ~_process_umask()


def json_ready(obj: Any) -> Any:
    """``obj`` with numpy values as Python ones and every non-finite float as None."""
    if isinstance(obj, Mapping):
        return {str(k): json_ready(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_ready(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return json_ready(obj.tolist())
    if isinstance(obj, np.generic):
        return json_ready(obj.item())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, Path):
        return str(obj)
    return obj


def dumps(obj: Any, indent: int | None = 2) -> str:
    """Standard JSON text of ``obj`` (see :func:`json_ready`); raises for unknown types."""
    return json.dumps(json_ready(obj), indent=indent, allow_nan=False)


def _reason(exc: OSError) -> str:
    if isinstance(exc, (FileExistsError, NotADirectoryError)) and exc.filename:
        for parent in (Path(exc.filename), *Path(exc.filename).parents):
            if parent.is_file():
                return f"{parent} is a file, not a directory"
    return exc.strerror or type(exc).__name__


def blocking_file(path: str | os.PathLike[str]) -> Path | None:
    """The file that stops ``path`` from being a directory: ``path`` itself or its nearest
    existing ancestor when that is not a directory; None when nothing blocks it."""
    p = Path(path)
    for candidate in (p, *p.parents):
        if candidate.exists():
            return None if candidate.is_dir() else candidate
    return None


def check_output_dir(path: str | os.PathLike[str]) -> Path:
    """Create ``path`` (and parents) if needed and prove a file can be written in it.

    Raises:
        OutputError: One line naming the location and why it cannot be written.
    """
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise OutputError(f"cannot write to {p}: {p} is a file, not a directory")
    try:
        p.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=p, prefix=".write-check-"):
            pass
    except OSError as exc:
        raise OutputError(f"cannot write to {p}: {_reason(exc)}") from exc
    return p


def check_output_file(path: str | os.PathLike[str]) -> Path:
    """Check that ``path`` can be (re)written: its directory writable, itself not a directory.

    Raises:
        OutputError: One line naming the file and why it cannot be written.
    """
    p = Path(path)
    if p.is_dir():
        raise OutputError(f"cannot write {p}: it is a directory")
    try:
        check_output_dir(p.parent if str(p.parent) else Path("."))
    except OutputError as exc:
        raise OutputError(f"cannot write {p}: {str(exc).split(': ', 1)[-1]}") from exc
    return p


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temp file in the same directory and a rename.

    Readers see the old file or the new one, never a partial one.

    Raises:
        OutputError: The directory or file cannot be written (nothing is left behind).
    """
    p = Path(path)
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=f".{p.name}.", suffix=".tmp")
    except OSError as exc:
        raise OutputError(f"cannot write {p}: {_reason(exc)}") from exc
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
        os.chmod(tmp, _FILE_MODE)
        os.replace(tmp, p)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise OutputError(f"cannot write {p}: {_reason(exc)}") from exc
    return p


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """:func:`atomic_write_bytes` of ``text`` encoded as UTF-8 (newlines written as given)."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_json(path: str | os.PathLike[str], obj: Any) -> Path:
    """:func:`atomic_write_text` of :func:`dumps` ``obj`` plus a final newline."""
    return atomic_write_text(path, dumps(obj) + "\n")
