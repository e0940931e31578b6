"""Sweeps with collision checking: clearance columns, in_collision counts, resume checks."""

from __future__ import annotations

import csv
import json
from pathlib import Path

from click.testing import CliRunner

from hydrolek_ik.cli import main

SCENE = str(Path(__file__).resolve().parents[1] / "docs" / "examples" / "scene.yaml")


def _sweep(out: Path, *extra: str) -> str:
    args = ["--scene", SCENE, "sweep", "--solver", "dls", "--n", "30", "--out", str(out),
            "--no-plots", *extra]  # fmt: skip
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 0, res.output
    return res.output


def test_rows_carry_clearance_and_statuses_count_collisions(tmp_path: Path) -> None:
    out = tmp_path / "run"
    _sweep(out)
    with (out / "solutions.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 30
    assert all(r["min_clearance_m"] != "" and "|" in r["closest_pair"] for r in rows)
    summary = json.loads((out / "summary.json").read_text())
    entry = summary["results"][0]
    in_collision = sum(r["status"] == "in_collision" for r in rows)
    assert entry["statuses"].get("in_collision", 0) == in_collision
    assert all(r["success"] == "false" for r in rows if r["status"] == "in_collision")
    run = json.loads((out / "run.json").read_text())
    assert run["fingerprint"]["collision"]["margin_m"] == 0.02
    assert {o["name"] for o in run["fingerprint"]["collision"]["obstacles"]} >= {"drum"}


def test_resume_needs_the_same_collision_settings(tmp_path: Path) -> None:
    out = tmp_path / "run"
    _sweep(out)
    res = CliRunner().invoke(main, ["sweep", "--out", str(out), "--resume"])
    assert res.exit_code == 2 and "--scene" in res.output
    res = CliRunner().invoke(main, ["--scene", SCENE, "sweep", "--out", str(out), "--resume"])
    assert res.exit_code == 0, res.output


def test_without_checking_the_clearance_columns_are_empty(tmp_path: Path) -> None:
    out = tmp_path / "plain"
    res = CliRunner().invoke(main, ["sweep", "--solver", "dls", "--n", "5", "--out", str(out),
                                    "--no-plots"])  # fmt: skip
    assert res.exit_code == 0, res.output
    with (out / "solutions.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert all(r["min_clearance_m"] == "" and r["closest_pair"] == "" for r in rows)
