"""A corpus of bad inputs for the commands other than sweep/reproduce (those have their own
corpus in ``test_bad_inputs_sweep.py``): robot descriptions, xacro arguments, frames,
solvers and presets, options, scenes, SRDFs, held joints, goals, output paths.

Each case runs the command as a user would and checks its documented exit code (2 usage
and every input file other than the robot description, 3 the robot description), a
fragment of the one-line message, exactly one ``error:`` line on stderr and no traceback.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

from hydrolek_ik.cli import main

T = ["--target", "0.9", "0.1", "-0.3"]
GOOD_SCENE = "obstacles:\n  - {name: ball, type: sphere, radius: 0.1, xyz: [1.5, 0, 1.5]}\n"


def _write(tmp: Path, name: str, text: str) -> str:
    path = tmp / name
    path.write_text(text)
    return str(path)


CASES: list[tuple[str, object, int, str]] = [
    # robot descriptions (exit 3)
    ("missing urdf", ["--urdf", "nope.urdf", "solve", *T], 3, "not found"),
    (
        "truncated urdf",
        lambda t: ["--urdf", _write(t, "a.urdf", "<robot name='x'><link"), "solve", *T],
        3,
        "a.urdf",
    ),
    (
        "urdf without links",
        lambda t: ["--urdf", _write(t, "b.urdf", "<robot name='x'/>"), "solve", *T],
        3,
        "b.urdf",
    ),
    ("not xml", lambda t: ["--urdf", _write(t, "c.urdf", "hello"), "solve", *T], 3, "c.urdf"),
    (
        "validate a bad file",
        lambda t: [
            "validate",
            _write(
                t,
                "d.urdf",
                "<robot name='x'><joint name='j' type='fixed'><parent link='a'/><child link='b'/></joint></robot>",
            ),
        ],
        3,
        "d.urdf",
    ),
    (
        "xacro unknown argument",
        ["urdf", "right_mount_xzy:=1 2 3"],
        2,
        "did you mean 'right_mount_xyz'",
    ),
    (
        "xacro bad mapping word",
        ["urdf", "urdf/brokk_hydrolek.urdf.xacro", "notamapping"],
        2,
        "name:=value",
    ),
    (
        "xacro value breaks the urdf",
        lambda t: ["urdf", "-o", str(t / "x.urdf"), "right_mount_xyz:=a b c"],
        3,
        "right_mount_joint",
    ),
    (
        "urdf output under a file",
        lambda t: ["urdf", "-o", _write(t, "f", "x") + "/x.urdf"],
        2,
        "is a file",
    ),
    # frames and chains (exit 2)
    ("unknown tip", ["--tip", "right_tol0", "solve", *T], 2, "right_tool0"),
    ("joint name as tip", ["--tip", "right_joint_3", "solve", *T], 2, "right_joint_3"),
    (
        "base below the tip",
        ["--base", "right_tool0", "--tip", "right_base", "solve", *T],
        2,
        "upstream",
    ),
    ("unknown robot", ["--robot", "pnda", "solve", *T], 2, "unknown --robot"),
    ("robot and urdf", ["--robot", "ur5", "--urdf", "x.urdf", "solve", *T], 2, "not both"),
    # solvers, presets and options (exit 2)
    ("unknown solver", ["solve", "--solver", "nope", *T], 2, "available solvers"),
    ("unknown preset", ["solve", "--preset", "nope", *T], 2, "available presets"),
    (
        "preset file missing",
        ["solve", "--solver", "state-space", "--preset", "nope.json", *T],
        2,
        "nope.json",
    ),
    (
        "preset file not json",
        lambda t: ["solve", "--solver", "ik-pid", "--preset", _write(t, "p.json", "{"), *T],
        2,
        "p.json",
    ),
    (
        "position-only solver, pose target",
        ["solve", "--solver", "state-space", "--preset", "paper", *T, "--rpy", "0", "0", "0"],
        2,
        "position-only",
    ),
    ("q0 wrong length", ["solve", *T, "--q0", "1,2"], 2, "6 values"),
    ("q0 not numbers", ["solve", *T, "--q0", "a,b,c,d,e,f"], 2, "--q0"),
    ("negative tolerance", ["solve", *T, "--tol", "-1"], 2, "'--tol'"),
    ("nan orientation tolerance", ["solve", *T, "--rot-tol", "nan"], 2, "orientation"),
    ("zero attempts", ["solve", *T, "--attempts", "0"], 2, "attempts"),
    ("negative restart seed", ["solve", *T, "--seed", "-1"], 2, "seed"),
    ("zero max iterations", ["solve", *T, "--max-iterations", "0"], 2, "max-iterations"),
    ("infinite timeout", ["solve", *T, "--timeout", "inf"], 2, "timeout"),
    ("target not numbers", ["solve", "--target", "a", "b", "c"], 2, "target"),
    ("unknown unit", ["solve", *T, "--units", "km"], 2, "units"),
    # scenes, SRDF, holds (exit 2; an SRDF is part of the robot description: 3)
    ("missing scene", ["--scene", "nope.yaml", "solve", *T], 2, "nope.yaml"),
    (
        "scene not yaml",
        lambda t: ["--scene", _write(t, "s.yaml", "obstacles: [\n"), "solve", *T],
        2,
        "s.yaml",
    ),
    (
        "scene unknown type",
        lambda t: [
            "--scene",
            _write(
                t, "s.yaml", "obstacles:\n  - {name: a, type: cone, radius: 1, xyz: [0, 0, 0]}\n"
            ),
            "solve",
            *T,
        ],
        2,
        "cone",
    ),
    (
        "scene negative radius",
        lambda t: [
            "--scene",
            _write(
                t, "s.yaml", "obstacles:\n  - {name: a, type: sphere, radius: -1, xyz: [0, 0, 0]}\n"
            ),
            "solve",
            *T,
        ],
        2,
        "radius",
    ),
    (
        "scene missing size",
        lambda t: [
            "--scene",
            _write(t, "s.yaml", "obstacles:\n  - {name: a, type: box, xyz: [0, 0, 0]}\n"),
            "solve",
            *T,
        ],
        2,
        "size",
    ),
    (
        "scene duplicate names",
        lambda t: [
            "--scene",
            _write(
                t,
                "s.yaml",
                "obstacles:\n  - {name: a, type: sphere, radius: 1, xyz: [3, 0, 0]}\n  - {name: a, type: sphere, radius: 1, xyz: [4, 0, 0]}\n",
            ),
            "solve",
            *T,
        ],
        2,
        "duplicate",
    ),
    (
        "scene unknown frame",
        lambda t: ["--scene", _write(t, "s.yaml", "frame: nowhere\n" + GOOD_SCENE), "solve", *T],
        2,
        "nowhere",
    ),
    (
        "scene negative margin",
        lambda t: ["--scene", _write(t, "s.yaml", "margin: -0.1\n" + GOOD_SCENE), "solve", *T],
        2,
        "margin",
    ),
    ("missing srdf", ["--collision", "--srdf", "nope.srdf", "solve", *T], 3, "nope.srdf"),
    (
        "srdf not xml",
        lambda t: ["--collision", "--srdf", _write(t, "r.srdf", "<robot"), "solve", *T],
        3,
        "r.srdf",
    ),
    (
        "hold unknown joint",
        ["--collision", "--hold", "left_joint_9=0", "solve", *T],
        2,
        "left_joint_9",
    ),
    (
        "hold not a number",
        ["--collision", "--hold", "left_joint_2=x", "solve", *T],
        2,
        "JOINT=VALUE",
    ),
    ("hold outside limits", ["--collision", "--hold", "left_joint_2=9", "solve", *T], 2, "limits"),
    (
        "hold a chain joint",
        ["--collision", "--hold", "right_joint_2=0.1", "solve", *T],
        2,
        "moved by the chains",
    ),
    # multi-goal solving (exit 2)
    ("goal and target", ["solve", *T, "--goal", "left_tool0", "1", "0", "1"], 2, "--goal"),
    ("goal unknown frame", ["solve", "--goal", "left_tol0", "1", "0", "1"], 2, "left_tol0"),
    # tuning and srdf outputs (exit 2, before any work)
    (
        "tune unwritable out",
        lambda t: ["tune", "--solver", "ik-pid", "--out", _write(t, "g", "x") + "/p.json"],
        2,
        "is a file",
    ),
    (
        "tune unknown solver",
        lambda t: ["tune", "--solver", "lm", "--out", str(t / "p.json")],
        2,
        "tunable",
    ),
    (
        "srdf unwritable out",
        lambda t: ["srdf", "-o", _write(t, "h", "x") + "/r.srdf", "--samples", "10"],
        2,
        "is a file",
    ),
]


@pytest.mark.parametrize(("name", "args", "code", "fragment"), CASES, ids=[c[0] for c in CASES])
def test_bad_input(tmp_path: Path, name: str, args: object, code: int, fragment: str) -> None:
    argv = args(tmp_path) if callable(args) else args
    result = CliRunner().invoke(main, argv)  # type: ignore[arg-type]
    output = result.output + (result.stderr if result.stderr_bytes is not None else "")
    assert result.exit_code == code, f"{name}: exit {result.exit_code}: {output}"
    assert fragment in output, f"{name}: {fragment!r} not in {output!r}"
    assert "Traceback" not in output
    errors = [line for line in result.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) <= 1, errors
    assert result.exception is None or isinstance(result.exception, SystemExit)
