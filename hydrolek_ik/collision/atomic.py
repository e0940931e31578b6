"""Atomic file replacement: write a temporary sibling file, then rename it over the target.

Readers never see a half-written file, and a failed run leaves the old file in place.
The temporary file is opened up front, so a command can refuse an unwritable
destination *before* it does expensive work.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from hydrolek_ik.exceptions import UsageError

__all__ = ["AtomicFile"]


class AtomicFile:
    """A file to be replaced atomically by :meth:`commit` (or abandoned by :meth:`discard`).

    Args:
        path: The destination.

    Raises:
        UsageError: ``path`` is a directory, its folder does not exist or is not writable.
    """

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        folder = self.path.parent
        if self.path.is_dir():
            raise UsageError(f"cannot write {self.path}: it is a directory")
        if not folder.is_dir():
            raise UsageError(f"cannot write {self.path}: folder {folder} does not exist")
        try:
            # Not a context manager: the file outlives __init__ until commit() or discard().
            self._handle = tempfile.NamedTemporaryFile(  # noqa: SIM115
                "w",
                encoding="utf-8",
                dir=folder,
                prefix=f".{self.path.name}.",
                suffix=".tmp",
                delete=False,
            )
        except OSError as exc:
            raise UsageError(f"cannot write {self.path}: {exc.strerror or exc}") from exc

    def commit(self, text: str) -> None:
        """Write ``text`` and move it over the destination.

        Raises:
            UsageError: Writing or renaming failed (the destination is left unchanged).
        """
        name = self._handle.name
        try:
            with self._handle:
                self._handle.write(text)
            # NamedTemporaryFile creates the file 0600; a description file is world-readable.
            os.chmod(name, 0o644)
            os.replace(name, self.path)
        except OSError as exc:
            self.discard()
            raise UsageError(f"cannot write {self.path}: {exc.strerror or exc}") from exc

    def discard(self) -> None:
        """Close and delete the temporary file (the destination is untouched)."""
        self._handle.close()
        Path(self._handle.name).unlink(missing_ok=True)
