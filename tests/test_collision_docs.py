"""The Python examples of docs/collision.md and of the package docstring run as written."""

from __future__ import annotations

import re
import textwrap
from pathlib import Path

import pytest

import hydrolek_ik.collision

ROOT = Path(__file__).resolve().parents[1]


def test_collision_md_examples_run(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)  # the examples name docs/examples/scene.yaml
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "docs" / "collision.md").read_text(), re.S)
    assert blocks
    for block in blocks:
        exec(compile(block, "docs/collision.md", "exec"), {})


def test_package_quick_start_runs(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    doc = hydrolek_ik.collision.__doc__ or ""
    match = re.search(r"Quick start::\n\n(.*?)\n\n\S", doc, re.S)
    assert match
    exec(compile(textwrap.dedent(match.group(1)), "hydrolek_ik.collision", "exec"), {})
