"""The README's Python examples run as written (from the repository root)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BLOCKS = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)


def test_readme_has_python_examples() -> None:
    assert len(BLOCKS) >= 3


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_readme_python_block_runs(index: int, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    namespace: dict[str, object] = {}
    # Blocks build on the first one (``import hydrolek_ik as hik``), as a reader runs them.
    for block in (BLOCKS[0], BLOCKS[index]) if index else BLOCKS[:1]:
        exec(compile(block, f"README.md block {index}", "exec"), namespace)
    assert "hik" in namespace
