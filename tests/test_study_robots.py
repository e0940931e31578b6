"""The cross-robot study: the continuous-joint treatment and the command."""

from __future__ import annotations

import json
import math
from pathlib import Path

from click.testing import CliRunner

from hydrolek_ik.cli import main
from hydrolek_ik.studies.robot_models import STUDY_ROBOTS, limited_urdf, load_study_chain

CONTINUOUS = """<robot name="r">
  <link name="a"/><link name="b"/><link name="c"/>
  <joint name="j1" type="continuous"><parent link="a"/><child link="b"/>
    <axis xyz="0 0 1"/><limit effort="1" velocity="1" lower="-6.28" upper="6.28"/></joint>
  <joint name="f" type="fixed"><parent link="b"/><child link="c"/><axis xyz="0 0 0"/></joint>
</robot>"""


def test_limited_urdf_rewrites_continuous_joints() -> None:
    xml, changes = limited_urdf(CONTINUOUS)
    assert 'type="revolute"' in xml and 'type="continuous"' not in xml
    assert f'lower="{-math.pi!r}"' in xml and f'upper="{math.pi!r}"' in xml
    assert '<axis xyz="0 0 0"' not in xml
    assert len(changes) == 2 and "j1: continuous -> revolute" in changes[0]
    assert limited_urdf('<robot name="r"><link name="a"/></robot>') == (
        '<robot name="r"><link name="a"/></robot>',
        [],
    )


def test_every_study_robot_loads() -> None:
    for name in STUDY_ROBOTS:
        chain, changes = load_study_chain(name)
        assert chain.n >= 6
        if name == "kinova":  # joints 1, 4, 6 were continuous
            assert sum("continuous" in c for c in changes) == 3
            assert [chain.upper[i] for i in (0, 3, 5)] == [math.pi] * 3
        else:
            assert changes == []


def test_study_robots_command(tmp_path: Path) -> None:
    out = tmp_path / "rob"
    res = CliRunner().invoke(
        main,
        ["study-robots", "--out", str(out), "--robot", "kinova", "--n", "6",
         "--tune-budget", "2", "--tune-train", "10", "--json"],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    assert [r["name"] for r in doc["robots"]] == ["kinova"]
    labels = {(r["mode"], r["solver"]) for r in doc["robots"][0]["rows"]}
    assert ("position", "state-space:tuned") in labels and ("pose", "ik-pid:tuned") in labels
    assert ("pose", "state-space:jacobian-pose") in labels
    assert ("pose", "state-space:tuned") not in labels  # its B is n x 3
    assert (out / "tuned" / "kinova-state-space.json").is_file()
    text = (out / "robots.md").read_text()
    assert "| robot | mode |" in text and "continuous -> revolute" in text
    rows = (out / "robots.csv").read_text().splitlines()
    assert rows[0].startswith("robot,mode,solver,preset,n,solved")
    assert len(rows) == 1 + 9 + 8
    for mode in ("position", "pose"):
        assert (out / f"robots_{mode}.png").stat().st_size > 10_000


def test_study_robots_command_errors(tmp_path: Path) -> None:
    res = CliRunner().invoke(main, ["study-robots", "--out", str(tmp_path), "--robot", "r2d2"])
    assert res.exit_code == 2 and "robots must be among" in res.stderr
