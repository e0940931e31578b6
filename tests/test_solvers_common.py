"""Contract tests run against every registered solver (built-in or plugin).

Each test is parametrised over every entry point of the ``hydrolek_ik.solvers`` group,
including solvers that fail to load: those fail here. The built-in solvers (modules under
``hydrolek_ik.``) all ship with the package, so a missing one always fails; only a
third-party plugin whose own module does not exist yet is an expected failure.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hydrolek_ik.exceptions import (
    InvalidConfiguration,
    InvalidOption,
    InvalidTarget,
    PresetNotFound,
    UsageError,
)
from hydrolek_ik.model import Chain
from hydrolek_ik.results import STATUS_CODES, Result, Status
from hydrolek_ik.solvers import SolveOptions, Solver, create_solver, discover
from hydrolek_ik.targets import TargetSet, sample_targets

HYPOTHESIS = settings(
    max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
FAR = np.array([10.0, 0.0, 0.0])  # 10 m from the arm base: out of reach [m]
#: Starts per round-trip target. The state-space solver's paper preset is a constant-gain
#: mapping that succeeds from roughly 70 % of starts (paper: 665/1000), so it gets more
#: restarts; the success criterion itself is the same for every solver.
ROUND_TRIP_ATTEMPTS = {"state-space": 20}


def _not_written_yet(name: str) -> bool:
    """True when a plugin's entry point points at a module that does not exist yet.

    Never for a built-in solver: those ship with the package and must load.
    """
    info = discover()[name]
    if info.cls is not None:
        return False
    module = info.value.split(":")[0]
    if module.startswith("hydrolek_ik."):
        return False
    return "ModuleNotFoundError" in (info.error or "") and module in (info.error or "")


def _solver_params() -> list[Any]:
    params: list[Any] = []
    for name in sorted(discover()):
        marks = []
        if _not_written_yet(name):
            marks.append(
                pytest.mark.xfail(reason="module not written yet", raises=UsageError, strict=True)
            )
        params.append(pytest.param(name, marks=marks, id=name))
    return params


ALL_SOLVERS = _solver_params()


@pytest.fixture(scope="session")
def make_solver() -> Callable[[str, Chain], Solver]:
    """Factory caching one default-preset solver per (name, chain)."""
    cache: dict[tuple[str, int], Solver] = {}

    def make(name: str, chain: Chain) -> Solver:
        key = (name, id(chain))
        if key not in cache:
            cache[key] = create_solver(name, chain)
        return cache[key]

    return make


# ---------------------------------------------------------------------- round trip
@pytest.mark.parametrize("name", ALL_SOLVERS)
def test_round_trip_right_arm(name: str, right_arm: Chain, make_solver) -> None:
    """FK -> IK on seeded targets from mid-range, re-checked by two independent FKs."""
    solver = make_solver(name, right_arm)
    targets = sample_targets(right_arm, 10, seed=11)
    options = SolveOptions(attempts=ROUND_TRIP_ATTEMPTS.get(name, 5), timeout=10.0)
    for i in range(len(targets)):
        result = solver.solve(targets[i], options=options)
        assert result.success, f"target {i}: {result.status}, error {result.position_error:.3g} m"
        assert result.status is Status.CONVERGED
        assert right_arm.within_limits(result.q)
        tip = right_arm.fk(result.q)[:3, 3]
        assert np.linalg.norm(tip - targets.positions[i]) <= 1e-3
        # The NumPy batched FK does not share code with Pinocchio's.
        tip_np = right_arm.fk_batch(result.q[None, :])[0, :3, 3]
        assert np.linalg.norm(tip_np - targets.positions[i]) <= 1e-3 + 1e-9


# ---------------------------------------------------------------------- bad inputs
@pytest.mark.parametrize("name", ALL_SOLVERS)
@HYPOTHESIS
@given(
    shape=st.lists(st.integers(0, 4), min_size=0, max_size=3).filter(lambda s: s != [3]),
)
def test_wrong_target_shape_raises(name: str, shape: list[int], right_arm, make_solver) -> None:
    solver = make_solver(name, right_arm)
    with pytest.raises(InvalidTarget):
        solver.solve(np.full(shape, 0.5))


@pytest.mark.parametrize("name", ALL_SOLVERS)
@HYPOTHESIS
@given(
    index=st.integers(0, 2),
    bad=st.sampled_from([np.nan, np.inf, -np.inf]),
)
def test_non_finite_target_raises(name: str, index: int, bad: float, right_arm, make_solver):
    solver = make_solver(name, right_arm)
    position = np.array([0.8, 0.0, 0.2])
    position[index] = bad
    with pytest.raises(InvalidTarget):
        solver.solve(position)


@pytest.mark.parametrize("name", ALL_SOLVERS)
@HYPOTHESIS
@given(length=st.integers(0, 12))
def test_wrong_q0_length_raises(name: str, length: int, right_arm, make_solver) -> None:
    if length == right_arm.n:
        return
    solver = make_solver(name, right_arm)
    with pytest.raises(InvalidConfiguration):
        solver.solve(np.array([0.8, 0.0, 0.2]), q0=np.zeros(length))


@pytest.mark.parametrize("name", ALL_SOLVERS)
def test_non_finite_q0_raises(name: str, right_arm, make_solver) -> None:
    solver = make_solver(name, right_arm)
    q0 = right_arm.mid_configuration.copy()
    q0[2] = np.nan
    with pytest.raises(InvalidConfiguration):
        solver.solve(np.array([0.8, 0.0, 0.2]), q0=q0)


@pytest.mark.parametrize("name", ALL_SOLVERS)
def test_unknown_parameter_raises(name: str, right_arm) -> None:
    with pytest.raises(InvalidOption, match="no_such_parameter"):
        create_solver(name, right_arm, no_such_parameter=1.0)


@pytest.mark.parametrize("name", ALL_SOLVERS)
def test_bad_options_raise(name: str, right_arm, make_solver) -> None:
    solver = make_solver(name, right_arm)
    with pytest.raises(InvalidOption):
        solver.solve(np.array([0.8, 0.0, 0.2]), options={"timeout": 1.0})  # type: ignore[arg-type]
    for bad in (
        {"timeout": -1.0},
        {"timeout": float("nan")},
        {"position_tolerance": 0.0},
        {"attempts": 0},
        {"max_iterations": 0},
        {"seed": -1},
    ):
        with pytest.raises(InvalidOption):
            SolveOptions(**bad)  # type: ignore[arg-type]


@pytest.mark.parametrize("name", ALL_SOLVERS)
def test_unknown_preset_lists_presets(name: str, right_arm, make_solver) -> None:
    available = make_solver(name, right_arm).presets()
    with pytest.raises(PresetNotFound) as info:
        create_solver(name, right_arm, preset="no-such-preset")
    message = str(info.value)
    assert "no-such-preset" in message
    for preset in available:
        assert preset in message


@pytest.mark.parametrize("name", ALL_SOLVERS)
def test_orientation_support_declared(name: str, right_arm, make_solver, monkeypatch) -> None:
    """``supports_orientation`` is a promise about the solver's current parameters.

    True: a reachable pose target gives a Result (solved or not), never InvalidOption.
    False: pose targets raise InvalidOption before any attempt runs, single and batched.
    """
    solver = make_solver(name, right_arm)
    targets = sample_targets(right_arm, 2, seed=3, orientation=True)  # FK'd: reachable
    options = SolveOptions(timeout=2.0)
    if solver.supports_orientation:
        result = solver.solve(targets[0], options=options)
        assert isinstance(result, Result) and result.orientation_error is not None
        batch = solver.solve_batch(targets, options=options)
        assert len(batch) == len(targets)
        return

    def must_not_run(*args: Any, **kwargs: Any) -> Any:
        raise AssertionError("a position-only solver started an attempt on a pose target")

    monkeypatch.setattr(solver, "_solve_once", must_not_run)
    with pytest.raises(InvalidOption, match="position-only"):
        solver.solve(targets[0], options=options)
    with pytest.raises(InvalidOption, match="position-only"):
        solver.solve_batch(targets, options=options)


# ---------------------------------------------------------------------- failure and timeouts
@pytest.mark.parametrize("name", ALL_SOLVERS)
def test_unreachable_target_is_a_result(name: str, right_arm, make_solver) -> None:
    solver = make_solver(name, right_arm)
    result = solver.solve(FAR, options=SolveOptions(timeout=2.0))
    assert isinstance(result, Result)
    assert not result.success
    assert result.status is not Status.CONVERGED
    assert result.status in STATUS_CODES
    assert np.all(np.isfinite(result.q)) and right_arm.within_limits(result.q)
    assert result.position_error > 8.0


@pytest.mark.parametrize("name", ALL_SOLVERS)
def test_timeout_is_honoured(name: str, right_arm, make_solver) -> None:
    solver = make_solver(name, right_arm)
    solver.solve(FAR, options=SolveOptions(timeout=0.01))  # warm-up
    # The TIMEOUT status is the check. Without the budget 1000 attempts on an unreachable
    # target take seconds (most solvers); the wall-clock bound only catches a runaway and
    # leaves room for a loaded machine.
    t0 = time.perf_counter()
    result = solver.solve(FAR, options=SolveOptions(timeout=1e-4, attempts=1000))
    elapsed = time.perf_counter() - t0
    assert elapsed < 2.0
    assert result.status is Status.TIMEOUT
    assert not result.success
    assert right_arm.within_limits(result.q)
    # A single attempt also stops early, with whatever status it reached.
    t0 = time.perf_counter()
    result = solver.solve(FAR, options=SolveOptions(timeout=1e-4))
    assert time.perf_counter() - t0 < 2.0
    assert isinstance(result, Result) and not result.success


# ---------------------------------------------------------------------- batches
@pytest.mark.parametrize("name", ALL_SOLVERS)
def test_solve_batch_equals_solve(name: str, right_arm, make_solver) -> None:
    solver = make_solver(name, right_arm)
    sampled = sample_targets(right_arm, 4, seed=5)
    tset = TargetSet(np.vstack([sampled.positions, FAR]))
    options = SolveOptions(attempts=2, timeout=10.0)
    batch = solver.solve_batch(tset, options=options)
    assert len(batch) == len(tset)
    # The default batch loops over solve(): bitwise equal. A vectorised override may
    # differ by rounding only.
    exact = type(solver).solve_batch is Solver.solve_batch
    for i in range(len(tset)):
        single = solver.solve(tset[i], options=options)
        assert batch[i].success == single.success
        assert batch[i].status is single.status
        if exact:
            np.testing.assert_array_equal(batch.q[i], single.q)
            assert batch[i].iterations == single.iterations
            assert batch[i].attempts == single.attempts
            assert batch.position_error[i] == single.position_error
        else:
            np.testing.assert_allclose(batch.q[i], single.q, rtol=0, atol=1e-8)
            assert batch.position_error[i] == pytest.approx(single.position_error, abs=1e-8)
    assert not batch.success[-1]
