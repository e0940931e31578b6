"""Compiling the kernels ahead of use (hydrolek_ik.solvers.precompile, hatch_build.py).

The default suite checks what the precompile step covers and the twin kernels of
``jit_called``; the slow test precompiles into an empty cache and then runs the commands
a first-time user runs, which must not compile anything.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import hydrolek_ik as hik
from hydrolek_ik.kernels.kinematics import jit_called
from hydrolek_ik.solvers.compiled import CompiledSolver
from hydrolek_ik.solvers.lm import kernels as lm_kernels
from hydrolek_ik.solvers.precompile import Job, jobs, main, run_job, solver_class
from hydrolek_ik.solvers.registry import discover
from hydrolek_ik.solvers.state_space import kernels as ss_kernels

ROOT = Path(__file__).resolve().parents[1]


def test_jobs_cover_every_compiled_solver_and_preset() -> None:
    work = jobs()
    chain = hik.load_chain()
    for kind in ("attempt", "batch"):
        listed = {m[0]: m for job in work if job.kind == kind for m in job.solvers}
        for name, info in discover().items():
            assert info.cls is not None, name
            if not issubclass(info.cls, CompiledSolver):
                assert name not in listed
                continue
            assert listed[name][1] == info.value
            assert set(listed[name][2]) == set(info.cls(chain).available_presets()), name
    assert work[-1].kind == "collision"
    assert [job.cost for job in work[:-1]] == sorted((job.cost for job in work[:-1]), reverse=True)
    (jacobian,) = [j for j in work if j.kind == "batch" and "pinv" in {m[0] for m in j.solvers}]
    assert {m[0] for m in jacobian.solvers} == {"pinv", "transpose", "dls"}  # one package


def test_jobs_take_the_build_hooks_entry_points() -> None:
    only = jobs({"lm": "hydrolek_ik.solvers.lm.solver:LMSolver"})
    assert [job.label for job in only] == ["lm batch", "lm attempt", "collision"]
    not_compiled = jobs({"mink": "hydrolek_ik.solvers.mink.solver:MinkSolver"})
    assert [job.label for job in not_compiled] == ["collision"]


@pytest.mark.parametrize("bad", ["hydrolek_ik.solvers.lm.solver", ":LMSolver", ""])
def test_a_malformed_solver_is_refused(bad: str) -> None:
    with pytest.raises(ValueError, match="expected module:Class"):
        solver_class(bad)


def test_an_unknown_job_kind_is_refused() -> None:
    with pytest.raises(ValueError, match="attempt, batch or collision"):
        run_job(Job("nonsense"))


def test_called_twins_are_the_same_code_under_their_own_name() -> None:
    for inlined, called in (
        (lm_kernels.lm_iterations, lm_kernels.lm_iterations_called),
        (ss_kernels.state_space_steps, ss_kernels.state_space_steps_called),
    ):
        assert called.py_func.__code__ is inlined.py_func.__code__
        assert called.py_func.__qualname__ == inlined.py_func.__qualname__ + "_called"
        assert called.targetoptions.get("inline", "never") == "never"
        assert inlined.targetoptions["inline"] == "always"
    twin = jit_called(lm_kernels.lm_iterations)
    assert twin.py_func.__name__ == "lm_iterations_called"


def test_single_solves_equal_the_batch_that_inlines_the_same_attempt() -> None:
    """The single solve runs the called twin, the batch chunk its inlined copy: the same
    answers, bit for bit (lm and state-space, which have a twin each)."""
    chain = hik.load_chain()
    targets = hik.sample_targets(chain, 40, seed=3)
    for name in ("lm", "state-space"):
        solver = hik.create_solver(name, chain)
        batch = solver.solve_batch(targets)
        for k in range(len(targets)):
            one = solver.solve(targets[k])
            assert one.success == bool(batch.success[k]), (name, k)
            assert np.array_equal(one.q, batch.q[k]), (name, k)
            assert one.iterations == int(batch.iterations[k]), (name, k)


def test_main_rejects_a_bad_solver_option(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(ValueError, match="expected module:Class"):
        main(["--solver", "lm=nomodule"])


@pytest.mark.slow
def test_after_precompile_a_first_run_compiles_nothing(tmp_path: Path) -> None:
    """Precompile into an empty cache, then the first-time user's commands: no compile
    note on stderr (the note fires only when Numba really compiles)."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"), MPLBACKEND="Agg")
    subprocess.run(
        [sys.executable, "-m", "hydrolek_ik.solvers.precompile"], env=env, check=True, cwd=ROOT
    )
    cli = [str(Path(sys.executable).parent / "hydrolek-ik")]
    target = ["--target", "0.9", "0.1", "-0.3"]
    line = ["--line", "0.9", "0.1", "-0.3", "0.9", "0.3", "-0.3", "--duration", "1"]
    commands = [
        ["solve", "--solver", "lm", *target],
        ["solve", "--solver", "state-space", *target],
        ["solve", "--solver", "ik-pid", *target],
        ["solve", "--solver", "dls", *target, "--axis", "0", "0", "-1"],
        ["sweep", "--solver", "all", "--n", "20", "--no-plots", "--out", str(tmp_path / "s")],
        ["track", *line, "--out", str(tmp_path / "t")],
        ["track", *line, "--axis", "0", "0", "-1", "--out", str(tmp_path / "a")],
        ["--collision", "solve", "--solver", "lm", *target],
    ]
    for command in commands:
        done = subprocess.run(
            [*cli, *command], env=env, cwd=tmp_path, capture_output=True, text=True
        )
        assert done.returncode in (0, 1), (command, done.stderr)
        assert "note: compiling" not in done.stderr, (command, done.stderr)
