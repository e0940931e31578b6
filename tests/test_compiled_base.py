"""The compiled-solver base: reference dispatch, batch rounds, per-target batch times."""

from __future__ import annotations

import time

import numba
import numpy as np
import pytest

from hydrolek_ik.exceptions import InvalidOption
from hydrolek_ik.model import Chain
from hydrolek_ik.solvers import SolveOptions, create_solver
from hydrolek_ik.solvers import kinematics as kernels
from hydrolek_ik.solvers.compiled import CompiledSolver
from hydrolek_ik.targets import sample_targets


@pytest.mark.parametrize("name", ["pinv", "transpose", "dls", "lm"])
def test_compiled_solvers_have_a_reference(name: str, right_arm: Chain) -> None:
    solver = create_solver(name, right_arm)
    assert isinstance(solver, CompiledSolver)
    target = sample_targets(right_arm, 1, seed=0)[0]
    # A budget far above the run time: the first kernel-FK reference may compile (cold cache).
    opts = SolveOptions(timeout=120.0)
    for kinematics in ("pinocchio", "kernel"):
        ref = solver.solve_reference(target, options=opts, kinematics=kinematics)
        compiled = solver.solve(target, options=opts)
        assert ref.success and compiled.success
        assert ref.iterations == compiled.iterations
        np.testing.assert_allclose(ref.q, compiled.q, rtol=0, atol=1e-9)


def test_unknown_reference_kinematics(right_arm: Chain) -> None:
    solver = create_solver("lm", right_arm)
    with pytest.raises(InvalidOption, match="kinematics"):
        solver.solve_reference(np.zeros(3), kinematics="mujoco")


def test_batch_times_are_per_target(right_arm: Chain) -> None:
    targets = sample_targets(right_arm, 400, seed=2)
    solver = create_solver("lm", right_arm)
    opts = SolveOptions(attempts=3)
    t0 = time.perf_counter()
    batch = solver.solve_batch(targets, options=opts)
    wall = time.perf_counter() - t0
    assert len(np.unique(batch.time_s)) > len(targets) // 2
    assert np.all(batch.time_s > 0)
    # Each target's own compute time: they sum to at most (threads x wall).
    assert batch.time_s.sum() <= numba.get_num_threads() * wall * 1.05


def test_batch_times_fall_back_to_shared_wall_time(
    right_arm: Chain, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(kernels.TickClock, "MIN_CALIBRATION_S", 1e9)  # never calibrated
    targets = sample_targets(right_arm, 50, seed=2)
    t0 = time.perf_counter()
    batch = create_solver("lm", right_arm).solve_batch(targets)
    wall = time.perf_counter() - t0
    assert np.all(batch.time_s > 0)
    assert batch.time_s.sum() <= wall
