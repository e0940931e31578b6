"""Tests of ``hydrolek-ik sweep`` and :mod:`hydrolek_ik.sweep`: files, JSON schema,
re-derivable summaries, interrupt + resume, bad inputs."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from hydrolek_ik.cli import main
from hydrolek_ik.exceptions import InvalidOption, UsageError
from hydrolek_ik.model import Chain
from hydrolek_ik.solvers import solver_names
from hydrolek_ik.sweep import (
    LEADING_COLUMNS,
    SweepMismatch,
    plan_solvers,
    read_solutions,
    run_sweep,
    summarize,
)
from hydrolek_ik.targets import TargetSet, sample_targets, write_targets


def _runner() -> CliRunner:
    """A runner with stderr kept apart from stdout (click 8.1 needs mix_stderr=False)."""
    try:
        return CliRunner(mix_stderr=False)  # type: ignore[call-arg]
    except TypeError:  # click >= 8.2 always separates them
        return CliRunner()


N = 10
TOLS = (5e-3, 1e-3)


def _solvers() -> list[str]:
    """Two solver entries that exist in any install with the built-in dls."""
    return ["dls", "pinv" if "pinv" in solver_names() else "dls:default"]


def _read_csv(path: Path) -> tuple[list[str], list[dict[str, str]]]:
    with path.open(newline="") as fh:
        reader = csv.DictReader(fh)
        return list(reader.fieldnames or []), list(reader)


def _without_time(path: Path) -> list[list[str]]:
    with path.open(newline="") as fh:
        rows = list(csv.reader(fh))
    k = rows[0].index("time_s")
    return [r[:k] + r[k + 1 :] for r in rows]


def _run(args: list[str]):
    return _runner().invoke(main, args, catch_exceptions=False)


# ---------------------------------------------------------------------------- CLI end to end
def test_sweep_cli_writes_files_and_json(tmp_path: Path, right_arm: Chain) -> None:
    out = tmp_path / "run"
    args = ["sweep", "--n", str(N), "--seed", "3", "--out", str(out), "--json"]
    for s in _solvers():
        args += ["--solver", s]
    for t in TOLS:
        args += ["--tol", str(t)]
    res = _run(args)
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)  # stdout is exactly one JSON document
    assert set(doc) >= {"results", "environment"}
    env = doc["environment"]
    assert {"python", "cpu", "packages", "platform"} <= set(env)
    assert env["packages"]["pin"]
    assert len(doc["results"]) == len(_solvers()) * len(TOLS)
    for r in doc["results"]:
        for key in (
            "solver",
            "tolerance_m",
            "n",
            "successes",
            "median_time_s",
            "p95_time_s",
            "median_iterations",
        ):
            assert key in r
        assert r["n"] == N
    for name in (
        "summary.json",
        "solutions.csv",
        "run.json",
        "targets.csv",
        "success.png",
        "time.png",
        "traces.png",
    ):
        assert (out / name).is_file(), name
    assert list(out.glob("workspace_*.png"))
    assert json.loads((out / "summary.json").read_text())["results"] == doc["results"]

    header, rows = _read_csv(out / "solutions.csv")
    n = right_arm.n
    q_columns = [f"q_{name}" for name in right_arm.joint_names]
    assert q_columns[0] == "q_right_joint_1"
    assert header[: len(LEADING_COLUMNS) + n] == [*LEADING_COLUMNS, *q_columns]
    assert len(rows) == len(_solvers()) * len(TOLS) * N
    assert {r["success"] for r in rows} <= {"true", "false"}
    assert sorted({int(r["index"]) for r in rows}) == list(range(N))

    # Every summary number re-derived from solutions.csv alone.
    for r in doc["results"]:
        group = [
            x
            for x in rows
            if x["solver"] == r["solver"] and float(x["tolerance_m"]) == r["tolerance_m"]
        ]
        times = np.array([float(x["time_s"]) for x in group])
        iters = np.array([int(x["iterations"]) for x in group])
        assert len(group) == r["n"]
        assert sum(x["success"] == "true" for x in group) == r["successes"]
        assert r["median_time_s"] == pytest.approx(float(np.median(times)), rel=1e-12)
        assert r["p95_time_s"] == pytest.approx(float(np.percentile(times, 95)), rel=1e-12)
        assert r["mean_time_s"] == pytest.approx(float(times.mean()), rel=1e-12)
        assert r["median_iterations"] == pytest.approx(float(np.median(iters)))
        for x in group:  # success is the tolerance test, and q is within the limits
            q = np.array([float(x[c]) for c in q_columns])
            assert right_arm.within_limits(q)
            if x["success"] == "true":
                assert float(x["position_error_m"]) <= r["tolerance_m"]
                err = np.linalg.norm(
                    right_arm.fk_position(q)
                    - sample_targets(right_arm, N, 3).positions[int(x["index"])]
                )
                assert err == pytest.approx(float(x["position_error_m"]), abs=1e-12)


def test_sweep_cli_table_and_target_files(tmp_path: Path, right_arm: Chain) -> None:
    targets = sample_targets(right_arm, 4, 11)
    csv_file = tmp_path / "t.csv"
    write_targets(csv_file, targets)
    npy_file = tmp_path / "t.npy"
    np.save(npy_file, targets.positions)
    for f in (csv_file, npy_file):
        res = _run(
            ["sweep", "--solver", "dls", "--targets", str(f), "--tol", "0.002", "--start", "zero"]
        )
        assert res.exit_code == 0, res.output
        assert "dls" in res.stdout and "/4" in res.stdout


def test_sweep_all_solvers_and_q0(tmp_path: Path, right_arm: Chain) -> None:
    q0 = ",".join(str(v) for v in right_arm.mid_configuration)
    res = _run(["sweep", "--solver", "dls", "--n", "3", "--q0", q0, "--json", "--attempts", "2"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    assert doc["run"]["start"]["kind"] == "q0"
    assert doc["run"]["attempts"] == 2


# ---------------------------------------------------------------------------- resume
@pytest.fixture(scope="module")
def small_targets(right_arm: Chain) -> TargetSet:
    return sample_targets(right_arm, N, 5)


def _full_run(chain: Chain, targets: TargetSet, out: Path) -> Path:
    run_sweep(chain, _solvers(), targets, TOLS, out_dir=out, plots=False)
    return out / "solutions.csv"


def test_interrupted_sweep_resumes_to_the_same_file(
    tmp_path: Path, right_arm: Chain, small_targets: TargetSet
) -> None:
    reference = _full_run(right_arm, small_targets, tmp_path / "ref")
    out = tmp_path / "cut"
    k = 13  # stops inside the second (solver, tolerance) block

    def stop(done: int, total: int) -> None:
        if done == k:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(
            right_arm, _solvers(), small_targets, TOLS, out_dir=out, plots=False, progress=stop
        )
    assert len(read_solutions(out / "solutions.csv")) == k
    summary = run_sweep(
        right_arm, _solvers(), small_targets, TOLS, out_dir=out, plots=False, resume=True
    )
    assert summary.rows_skipped == k
    assert _without_time(out / "solutions.csv") == _without_time(reference)
    # The summary covers every row, not only the resumed ones.
    assert sum(r["n"] for r in summary.results) == len(_solvers()) * len(TOLS) * N


def test_truncated_file_resumes_through_the_cli(tmp_path: Path, right_arm: Chain) -> None:
    out = tmp_path / "trunc"
    base = ["sweep", "--n", str(N), "--seed", "5", "--out", str(out), "--no-plots"]
    for s in _solvers():
        base += ["--solver", s]
    for t in TOLS:
        base += ["--tol", str(t)]
    assert _run(base).exit_code == 0
    path = out / "solutions.csv"
    reference = _without_time(path)
    lines = path.read_text().splitlines(keepends=True)
    k = 7
    path.write_text("".join(lines[: 1 + k]) + lines[1 + k][:25])  # k rows + half a line
    res = _run([*base, "--resume", "--json"])
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["rows_skipped"] == k
    assert _without_time(path) == reference
    rows = read_solutions(path)
    again = summarize(rows)
    on_disk = json.loads((out / "summary.json").read_text())["results"]
    assert [r["successes"] for r in again] == [r["successes"] for r in on_disk]


def test_resume_refuses_other_settings(
    tmp_path: Path, right_arm: Chain, small_targets: TargetSet
) -> None:
    out = tmp_path / "a"
    _full_run(right_arm, small_targets, out)
    with pytest.raises(SweepMismatch, match="tolerances_m"):
        run_sweep(
            right_arm, _solvers(), small_targets, (2e-3,), out_dir=out, plots=False, resume=True
        )
    other = sample_targets(right_arm, N, 6)
    with pytest.raises(SweepMismatch, match="targets"):
        run_sweep(right_arm, _solvers(), other, TOLS, out_dir=out, plots=False, resume=True)
    res = _runner().invoke(
        main,
        ["sweep", "--solver", "dls", "--n", str(N), "--seed", "6", "--out", str(out), "--resume"],
    )
    assert res.exit_code == 2
    assert "cannot resume" in res.stderr and len(res.stderr.strip().splitlines()) == 1
    # Without --resume an existing run is not silently replaced.
    res = _runner().invoke(main, ["sweep", "--solver", "dls", "--n", "2", "--out", str(out)])
    assert res.exit_code == 2 and "--resume" in res.stderr
    res = _runner().invoke(
        main,
        ["sweep", "--solver", "dls", "--n", "2", "--out", str(out), "--overwrite", "--no-plots"],
    )
    assert res.exit_code == 0, res.output
    assert len(read_solutions(out / "solutions.csv")) == 2


# ---------------------------------------------------------------------------- bad inputs
def _invoke(args: list[str]):
    return _runner().invoke(main, args)


def test_unknown_solver_lists_available() -> None:
    res = _invoke(["sweep", "--solver", "nope", "--n", "2"])
    assert res.exit_code == 2
    assert "nope" in res.stderr and "dls" in res.stderr and "available" in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1


def test_unknown_preset_is_a_usage_error() -> None:
    res = _invoke(["sweep", "--solver", "dls:nonexistent", "--n", "2"])
    assert res.exit_code == 2
    assert "preset" in res.stderr and "default" in res.stderr


@pytest.mark.parametrize(
    "content",
    [
        b"a,b,c\n1,2,3\n",
        b"x,y,z\n1,2\n",
        b"x,y,z\n1,2,zz\n",
        b"\xff\xfe\x00\x01garbage",
        b"",
        b"x,y,z\n",
    ],
    ids=["header", "short-row", "not-a-number", "binary", "empty", "no-rows"],
)
def test_bad_targets_file(tmp_path: Path, content: bytes) -> None:
    f = tmp_path / "bad.csv"
    f.write_bytes(content)
    res = _invoke(["sweep", "--solver", "dls", "--targets", str(f)])
    assert res.exit_code == 2, res.output
    assert len(res.stderr.strip().splitlines()) == 1
    assert res.stderr.startswith("error:")


def test_bad_npy_and_missing_targets(tmp_path: Path) -> None:
    f = tmp_path / "s.npy"
    np.save(f, np.array([["a", "b", "c"]]))
    g = tmp_path / "wrong.npy"
    np.save(g, np.zeros((3, 4)))
    for path in (f, g, tmp_path / "missing.csv"):
        res = _invoke(["sweep", "--solver", "dls", "--targets", str(path)])
        assert res.exit_code == 2, res.output
        assert len(res.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("tol", ["0", "-0.001", "nan", "inf"])
def test_non_positive_tolerance_rejected(tol: str) -> None:
    res = _invoke(["sweep", "--solver", "dls", "--n", "2", "--tol", tol])
    assert res.exit_code == 2
    assert "tolerance" in res.stderr
    assert "'--tol'" in res.stderr  # the CLI option, not an internal field name


@pytest.mark.parametrize(
    ("option", "value"),
    [("--max-iterations", "0"), ("--orientation-tol", "0"), ("--timeout", "nan")],
)
def test_option_errors_name_the_option(option: str, value: str) -> None:
    res = _invoke(["sweep", "--solver", "dls", "--n", "2", option, value])
    assert res.exit_code == 2
    assert f"'{option}'" in res.stderr


def test_conflicting_and_malformed_options(tmp_path: Path) -> None:
    f = tmp_path / "t.csv"
    f.write_text("x,y,z\n0.9,0,-0.3\n")
    assert _invoke(["sweep", "--targets", str(f), "--n", "5"]).exit_code == 2
    assert _invoke(["sweep", "--q0", "0,0", "--n", "2", "--solver", "dls"]).exit_code == 2
    assert _invoke(["sweep", "--q0", "0,0,0,0,0,0", "--start", "mid", "--n", "2"]).exit_code == 2
    assert _invoke(["sweep", "--resume", "--n", "2"]).exit_code == 2
    assert _invoke(["sweep", "--solver", "dls", "--solver", "dls", "--n", "2"]).exit_code == 2
    assert (
        _invoke(
            [
                "sweep",
                "--solver",
                "dls",
                "--n",
                "2",
                "--trace-index",
                "5",
                "--out",
                str(tmp_path / "o"),
            ]
        ).exit_code
        == 2
    )


def test_library_rejects_bad_arguments(right_arm: Chain, small_targets: TargetSet) -> None:
    from hydrolek_ik.exceptions import UsageError

    for tols in ((), (0.0,), (-1e-3,), (float("nan"),)):
        with pytest.raises(UsageError):
            run_sweep(right_arm, ["dls"], small_targets, tols)
    with pytest.raises(UsageError):
        run_sweep(right_arm, [], small_targets, (1e-3,))
    with pytest.raises(UsageError):
        run_sweep(right_arm, ["dls"], small_targets, (1e-3,), start="sideways")
    summary = run_sweep(right_arm, ["dls"], small_targets, (1e-3, 1e-3))  # in memory, deduped
    assert [r["tolerance_m"] for r in summary.results] == [1e-3]
    assert summary.out_dir is None and len(summary.rows) == N


# ---------------------------------------------------------------------------- solver planning
@pytest.fixture(scope="module")
def pose_file(tmp_path_factory: pytest.TempPathFactory, right_arm: Chain) -> Path:
    path = tmp_path_factory.mktemp("pose") / "poses.csv"
    write_targets(path, sample_targets(right_arm, 2, 3, orientation=True))
    return path


def test_all_skips_solvers_that_cannot_take_pose_targets(tmp_path: Path, pose_file: Path) -> None:
    """With `all` (the default), state-space's n x 3 B is left out with a notice."""
    out = tmp_path / "run"
    res = _invoke(["sweep", "--targets", str(pose_file), "--out", str(out), "--no-plots"])
    assert res.exit_code == 0, res.output
    notices = [line for line in res.stderr.splitlines() if "state-space" in line]
    assert len(notices) == 1 and notices[0].startswith("note: skipping 'state-space'")
    doc = json.loads((out / "summary.json").read_text())
    assert [s["solver"] for s in doc["skipped"]] == ["state-space"]
    assert "(6, 6)" in doc["skipped"][0]["reason"]
    labels = {r["solver"] for r in doc["results"]}
    assert "state-space" not in labels and "dls" in labels
    _, rows = _read_csv(out / "solutions.csv")
    assert rows and all(r["solver"] != "state-space" for r in rows)


def test_named_incompatible_solver_fails_before_writing(tmp_path: Path, pose_file: Path) -> None:
    out = tmp_path / "run"
    res = _invoke(["sweep", "--solver", "state-space", "--targets", str(pose_file), "--out", str(out)])  # fmt: skip
    assert res.exit_code == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ")
    assert "'state-space'" in lines[0] and "orientations" in lines[0] and "(6, 6)" in lines[0]
    assert not out.exists()


def test_library_checks_solvers_before_any_file(tmp_path: Path, right_arm: Chain) -> None:
    poses = sample_targets(right_arm, 2, 3, orientation=True)
    out = tmp_path / "run"
    with pytest.raises(InvalidOption, match="state-space"):
        run_sweep(right_arm, ["dls", "state-space"], poses, (1e-3,), out_dir=out)
    assert not out.exists()
    plan = plan_solvers(right_arm, ["dls", "all"], poses)
    assert [s["solver"] for s in plan.skipped] == ["state-space"]
    assert [s.label for s in plan.specs] == ["dls", *(n for n in solver_names() if n not in ("dls", "state-space"))]  # fmt: skip
    with pytest.raises(InvalidOption, match=r"'state-space:jacobian'.*\(6, 6\)"):
        plan_solvers(right_arm, ["state-space:jacobian", "all"], poses)
    with pytest.raises(UsageError, match="SOLVER=NAME"):
        plan_solvers(right_arm, ["dls", "all"], poses, presets="paper")


def test_shared_preset_with_all_applies_where_it_exists() -> None:
    """`sweep --preset paper` (default `all`): only ik-pid and state-space have it."""
    res = _invoke(["sweep", "--preset", "paper", "--n", "2", "--tol", "0.005", "--no-plots", "--json"])  # fmt: skip
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    labels = [r["solver"] for r in doc["results"]]
    assert "ik-pid:paper" in labels and "state-space:paper" in labels and "dls" in labels
    assert doc["skipped"] == []
    assert any("'dls' has no preset 'paper'" in line for line in res.stderr.splitlines())
    assert any("'dls' has no preset 'paper'" in n for n in doc["notices"])


def test_shared_preset_missing_on_a_named_solver() -> None:
    res = _invoke(["sweep", "--solver", "dls", "--preset", "paper", "--n", "2"])
    assert res.exit_code == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1
    assert "'dls'" in lines[0] and "'paper'" in lines[0] and "--preset SOLVER=NAME" in lines[0]
    res = _invoke(["sweep", "--preset", "no-such-preset", "--n", "2"])
    assert res.exit_code == 2 and "no solver of the sweep has preset" in res.stderr


# ---------------------------------------------------------------------------- typed results
def test_stats_table_round_trips_through_its_json(
    right_arm: Chain, small_targets: TargetSet
) -> None:
    from hydrolek_ik.sweep import StatsTable, SweepConfig

    cfg = SweepConfig(common_over=["dls"])
    summary = run_sweep(right_arm, ["dls", "pinv"], small_targets, TOLS, cfg)
    table = summary.results
    doc = table.to_dict()
    assert StatsTable.from_dicts(json.loads(json.dumps(doc))).to_dict() == doc
    assert [(s.solver, s.tolerance_m) for s in table] == [
        (x, t) for x in ("dls", "pinv") for t in TOLS
    ]
    stats = table.get("pinv", 1e-3)
    assert stats is not None and stats.n == N == stats["n"]
    assert stats.common_over == ("dls",) and doc[-1]["common_over"] == ["dls"]
    assert stats.failures == len(stats.failed_indices)
    assert table.get("pinv", 2e-3) is None and table.get("lm", 1e-3) is None
    # Keywords replace fields of a given config.
    again = run_sweep(right_arm, ["dls", "pinv"], small_targets, (1e-3,), cfg, common_over=None)
    first = again.results.get("dls", 1e-3)
    assert first is not None and first.common_over == ("dls", "pinv")
    assert cfg.common_over == ["dls"]


# ---------------------------------------------------------------------------- the folder alone
def test_resume_with_only_out_completes_a_pose_sweep(tmp_path: Path, right_arm: Chain) -> None:
    """Pose targets, a shared preset, restarts: `sweep --out DIR --resume` needs nothing else."""
    poses = tmp_path / "poses.csv"
    write_targets(poses, sample_targets(right_arm, 6, 8, orientation=True))
    args = ["sweep", "--targets", str(poses), "--solver", "dls", "--solver", "ik-pid",
            "--preset", "paper", "--tol", "0.002", "--attempts", "2", "--restart-seed", "3",
            "--max-iterations", "400", "--orientation-tol", "0.01", "--no-plots"]  # fmt: skip
    ref = tmp_path / "ref"
    res = _runner().invoke(main, [*args, "--out", str(ref)])
    assert res.exit_code == 2 and "--preset SOLVER=NAME" in res.stderr  # dls has no 'paper'
    args[args.index("paper")] = "ik-pid=paper"
    assert _run([*args, "--out", str(ref)]).exit_code == 0
    cut = tmp_path / "cut"
    assert _run([*args, "--out", str(cut)]).exit_code == 0
    path = cut / "solutions.csv"
    lines = path.read_text().splitlines(keepends=True)
    path.write_text("".join(lines[:8]))  # 7 of the 12 rows
    (cut / "summary.json").unlink()
    res = _run(["sweep", "--out", str(cut), "--resume", "--json", "--no-plots"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    assert doc["rows_skipped"] == 7
    assert _without_time(path) == _without_time(ref / "solutions.csv")
    again = json.loads((ref / "summary.json").read_text())
    assert doc["run"] == again["run"] and doc["targets"] == again["targets"]
    assert [r["successes"] for r in doc["results"]] == [r["successes"] for r in again["results"]]
    # The recorded settings, and explicit options that repeat them, are accepted.
    res = _run(["sweep", "--out", str(cut), "--resume", "--attempts", "2", "--tol", "0.002",
                "--solver", "dls", "--solver", "ik-pid:paper", "--no-plots"])  # fmt: skip
    assert res.exit_code == 0, res.output


def test_targets_csv_reads_back_bit_identical(tmp_path: Path, right_arm: Chain) -> None:
    from hydrolek_ik.targets import read_targets

    targets = sample_targets(right_arm, 25, 4)
    out = tmp_path / "run"
    run_sweep(right_arm, ["dls"], targets, (1e-3,), out_dir=out, plots=False)
    text = (out / "targets.csv").read_text()
    assert text.splitlines()[0] == "x,y,z"
    back = read_targets(out / "targets.csv")
    assert back.positions.tobytes() == targets.positions.tobytes()
    doc = json.loads((out / "run.json").read_text())
    assert doc["format"] == "hydrolek-ik/sweep-run@2"
    assert doc["chain_source"] and doc["planning"] == {"skipped": [], "notices": []}
    # Pose targets: written once, they read back and write again bit-identical.
    from hydrolek_ik.targets import targets_csv_text

    poses = sample_targets(right_arm, 25, 4, orientation=True)
    write_targets(tmp_path / "p.csv", poses)
    first = read_targets(tmp_path / "p.csv")
    assert targets_csv_text(first) == (tmp_path / "p.csv").read_text()
    again = read_targets(tmp_path / "p.csv")
    assert first.rotations is not None and again.rotations is not None
    assert first.rotations.tobytes() == again.rotations.tobytes()
    assert first.positions.tobytes() == poses.positions.tobytes()


def _strict(text: str) -> object:
    def refuse(name: str) -> None:
        raise AssertionError(f"non-standard JSON constant {name}")

    return json.loads(text, parse_constant=refuse)


@pytest.mark.parametrize(
    ("content", "skipped"),
    [
        (b"x,y,z\n1e200,0,0\n0.9,0,-0.3\n-1e200,1e200,3e200\n", "workspace_<solver>.png"),
        (b"x,y,z\n1.7e308,-1.7e308,0\n0.9,0,-0.3\n", "workspace_<solver>.png"),
        (b"x,y,z\n0.9,0.1,-0.3\n", None),
    ],
    ids=["1e200", "1.7e308", "single"],
)
def test_odd_targets_keep_rows_and_summary(
    tmp_path: Path, content: bytes, skipped: str | None
) -> None:
    """Enormous or single targets: every row and a strict summary; undrawable plots skipped."""
    f = tmp_path / "t.csv"
    f.write_bytes(content)
    out = tmp_path / "run"
    n = content.count(b"\n") - 1
    res = _runner().invoke(main, ["sweep", "--solver", "dls", "--solver", "lm", "--targets", str(f),
                                   "--tol", "0.002", "--tol", "0.001", "--out", str(out)])  # fmt: skip
    assert res.exit_code == 0, res.output
    assert "Traceback" not in res.stderr and "Warning" not in res.stderr
    lines = res.stderr.splitlines()
    assert all(line.startswith("note: ") for line in lines), res.stderr
    assert len(read_solutions(out / "solutions.csv")) == 2 * 2 * n
    summary = _strict((out / "summary.json").read_text())
    _strict((out / "run.json").read_text())
    assert isinstance(summary, dict) and len(summary["results"]) == 4
    for r in summary["results"]:
        for key, value in r.items():
            if value is None:
                assert key in r["null_reasons"], key
    if skipped is None:
        assert (
            lines == [] and (out / "traces.png").is_file() and (out / "workspace_lm.png").is_file()
        )
        assert summary["results"][0]["null_reasons"] == {}
    else:
        assert any(skipped in line for line in lines)
        assert sum("skipped workspace" in line for line in lines) == 1
        assert not list(out.glob("workspace_*.png"))
        assert any("median_position_error_m" in r["null_reasons"] for r in summary["results"])
        assert summary["notices"] and all(n in res.stderr for n in summary["notices"])
    assert (out / "success.png").is_file() and (out / "time.png").is_file()


def test_statistics_of_no_successes_are_null_with_a_reason(right_arm: Chain) -> None:
    far = TargetSet(np.array([[50.0, 0, 0], [0, 60.0, 0]]))
    summary = run_sweep(right_arm, ["dls"], far, (1e-3,), max_iterations=5)
    entry = summary.results.to_dict()[0]
    assert entry["successes"] == 0
    assert entry["max_position_error_success_m"] is None
    assert entry["null_reasons"]["max_position_error_success_m"] == "no successes"
    assert "common_over" in entry["null_reasons"]["mean_time_s_common"]


def test_interrupt_says_how_to_resume(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import hydrolek_ik.sweep as sweep_module

    def interrupted(*args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(sweep_module, "run_sweep", interrupted)
    out = tmp_path / "run"
    res = _runner().invoke(main, ["--tip", "right_flange", "sweep", "--solver", "dls", "--n", "2", "--out", str(out)])  # fmt: skip
    assert res.exit_code == 130
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and str(out / "solutions.csv") in lines[0]
    assert f"hydrolek-ik --tip right_flange sweep --out {out} --resume" in lines[0]


def test_sweep_batches_equal_single_solves_with_their_seeds(
    right_arm: Chain, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Rows come from solve_batch (compiled solvers: parallel rounds, per-target times), with
    # the answers of one solve() per target with its own restart seed.
    from hydrolek_ik.solvers import SolveOptions, create_solver
    from hydrolek_ik.solvers.compiled import CompiledSolver
    from hydrolek_ik.sweep import restart_seed_for

    batched: list[int] = []
    original = CompiledSolver.solve_batch

    def spy(self, targets, *args, **kwargs):  # type: ignore[no-untyped-def]
        batched.append(len(targets))
        return original(self, targets, *args, **kwargs)

    monkeypatch.setattr(CompiledSolver, "solve_batch", spy)
    targets = sample_targets(right_arm, 30, seed=21)
    labels = ["lm", "state-space:paper", "dls"]
    summary = run_sweep(
        right_arm, labels, targets, (1e-3,), attempts=3, restart_seed=5, max_iterations=8,
        plots=False,
    )  # fmt: skip
    assert batched.count(30) == len(labels)
    solvers = {}
    for label in labels:
        name, _, preset = label.partition(":")
        solvers[label] = create_solver(name, right_arm, preset=preset or None)
    for row in summary.rows:
        opts = SolveOptions(attempts=3, max_iterations=8, timeout=10.0,
                            seed=restart_seed_for(5, row.index))  # fmt: skip
        single = solvers[row.solver].solve(targets[row.index], options=opts)
        assert row.success == single.success and row.status == single.status.value
        assert (row.iterations, row.attempts) == (single.iterations, single.attempts)
        np.testing.assert_allclose(row.q, single.q, rtol=0, atol=1e-9)
        assert row.time_s > 0
    assert sum(r.attempts > 1 for r in summary.rows) > 5  # restarts happened
