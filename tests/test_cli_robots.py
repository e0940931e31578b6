"""The global --robot option and the robots command (example-robot-data arms, bundled robots)."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from hydrolek_ik.cli import main
from hydrolek_ik.example_robots import EXAMPLE_ROBOTS


def _run(*args: str) -> tuple[int, str]:
    result = CliRunner().invoke(main, list(args))
    return result.exit_code, result.output


@pytest.mark.parametrize("name", sorted(EXAMPLE_ROBOTS))
def test_robot_selects_the_usual_chain(name: str) -> None:
    code, out = _run("--robot", name, "solve", "--target", "0.3", "0.1", "0.3", "--json",
                     "--attempts", "20")  # fmt: skip
    assert code in (0, 1), out  # some arms cannot reach the point: still a clean result
    doc = json.loads(out)
    assert (doc["base"], doc["tip"]) == EXAMPLE_ROBOTS[name][1:]


def test_explicit_tip_overrides_the_robot_default() -> None:
    code, out = _run("--robot", "ur5", "--tip", "wrist_3_link", "solve", "--target", "0.3", "0.2",
                     "0.4", "--json")  # fmt: skip
    assert code == 0, out
    assert json.loads(out)["tip"] == "wrist_3_link"


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["--robot", "pnda", "solve", "--target", "0", "0", "0"], "unknown --robot 'pnda'"),
        (["--robot", "ur5", "--urdf", "x.urdf", "solve", "--target", "0", "0", "0"], "not both"),
    ],
)
def test_robot_errors_are_usage_errors(args: list[str], fragment: str) -> None:
    code, out = _run(*args)
    assert code == 2 and fragment in out and "Traceback" not in out


def test_robots_lists_bundled_and_example_arms() -> None:
    code, out = _run("robots", "--json")
    assert code == 0
    rows = {r["name"]: r for r in json.loads(out)}
    assert rows["brokk_hydrolek"]["base"] == "right_base"
    assert rows["planar_3dof"]["tip"] == "tool0"
    assert set(EXAMPLE_ROBOTS) <= set(rows)
    assert all(r["available"] for r in rows.values())  # the test extra installs the wheel
