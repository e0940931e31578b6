"""The solver base class: re-check, restarts, numerical failures, budgets."""

from __future__ import annotations

import time
from types import SimpleNamespace

import numpy as np
import pytest

from hydrolek_ik.exceptions import InvalidOption, UsageError
from hydrolek_ik.model import Chain
from hydrolek_ik.results import Status
from hydrolek_ik.solvers import create_solver
from hydrolek_ik.solvers.base import Problem, SolveOptions, Solver, _random_start
from hydrolek_ik.targets import Target, sample_targets


class _Scripted(Solver):
    """Test double: each attempt writes the next scripted configuration and status."""

    name = "scripted"

    def setup(self) -> None:
        self.script: list[tuple[np.ndarray, Status]] = []
        self.starts: list[np.ndarray] = []

    def _solve_once(self, problem: Problem, q: np.ndarray) -> tuple[Status, int]:
        self.starts.append(q.copy())
        value, status = self.script.pop(0)
        q[:] = value
        return status, 7


def test_claimed_success_is_rechecked(right_arm: Chain) -> None:
    solver = _Scripted(right_arm)
    solver.script = [(right_arm.mid_configuration, Status.CONVERGED)]
    target = Target(right_arm.fk(right_arm.zero_configuration)[:3, 3])
    result = solver.solve(target)
    assert not result.success and result.status is Status.RECHECK_FAILED
    assert result.position_error == pytest.approx(
        np.linalg.norm(right_arm.fk(right_arm.mid_configuration)[:3, 3] - target.position)
    )


def test_nan_answer_is_a_numerical_error_at_its_own_start(right_arm: Chain) -> None:
    solver = _Scripted(right_arm)
    far = np.full(6, 10.0)  # clipped to the upper limits by the base
    solver.script = [(far, Status.STALLED), (np.full(6, np.nan), Status.CONVERGED)]
    result = solver.solve(np.array([5.0, 0.0, 0.0]), options=SolveOptions(attempts=2))
    assert result.attempts == 2 and result.iterations == 14
    # The NaN attempt is replaced by its own start (not the first attempt's), finite.
    assert np.all(np.isfinite(result.q))
    if np.array_equal(result.q, solver.starts[1]):
        assert result.status is Status.NUMERICAL_ERROR
    else:
        np.testing.assert_array_equal(result.q, right_arm.upper)
        assert result.status is Status.STALLED


def test_answers_are_clipped_to_the_limits(right_arm: Chain) -> None:
    solver = _Scripted(right_arm)
    solver.script = [(right_arm.upper + 1.0, Status.CONVERGED)]
    result = solver.solve(Target(right_arm.fk(right_arm.upper)[:3, 3]))
    assert result.success
    np.testing.assert_array_equal(result.q, right_arm.upper)


def test_restarts_are_seeded_uniform_samples(right_arm: Chain) -> None:
    solver = _Scripted(right_arm)
    solver.script = [(right_arm.mid_configuration, Status.STALLED)] * 3
    solver.solve(np.array([5.0, 0.0, 0.0]), options=SolveOptions(attempts=3, seed=42))
    expected = right_arm.random_configurations(2, np.random.default_rng(42))
    np.testing.assert_array_equal(solver.starts[0], right_arm.mid_configuration)
    np.testing.assert_allclose(solver.starts[1:], expected)


def test_start_outside_limits_is_clipped(right_arm: Chain) -> None:
    solver = _Scripted(right_arm)
    solver.script = [(right_arm.mid_configuration, Status.STALLED)]
    solver.solve(np.array([5.0, 0.0, 0.0]), q0=np.zeros(6))
    np.testing.assert_allclose(solver.starts[0], right_arm.zero_configuration)


def test_per_target_starts_of_the_wrong_shape_are_rejected(right_arm: Chain) -> None:
    """``q0`` for a batch is one start ``(n,)`` or one per target ``(count, n)``, nothing else."""
    targets = sample_targets(right_arm, 3, seed=1)
    solver = create_solver("dls", right_arm)
    n = right_arm.n
    for shape in [(2, n), (4, n), (3, n - 1), (3, n + 1), (1, 3, n)]:
        with pytest.raises(InvalidOption, match="q0 must have shape"):
            solver.solve_batch(targets, q0=np.zeros(shape))


def test_budget_spent_between_attempts_is_a_timeout(right_arm: Chain) -> None:
    """Restarts stop at the deadline; an unreached best answer then reports TIMEOUT."""

    class _Slow(_Scripted):
        def _solve_once(self, problem: Problem, q: np.ndarray) -> tuple[Status, int]:
            time.sleep(0.02)
            return super()._solve_once(problem, q)

    solver = _Slow(right_arm)
    solver.script = [(right_arm.mid_configuration, Status.STALLED)] * 3
    result = solver.solve(np.array([5.0, 0.0, 0.0]), options=SolveOptions(attempts=3, timeout=0.01))
    assert (result.status, result.attempts) == (Status.TIMEOUT, 1)


def test_default_batch_reports_progress_per_target(right_arm: Chain) -> None:
    solver = _Scripted(right_arm)
    solver.script = [(right_arm.mid_configuration, Status.STALLED)] * 4
    seen: list[int] = []
    solver.solve_batch(np.tile([5.0, 0.0, 0.0], (4, 1)), progress=seen.append)
    assert seen == [1, 2, 3, 4]


def test_restarts_in_a_joint_box_are_uniform_in_the_box(right_arm: Chain) -> None:
    """A problem with its own joint box (tracking's bounded waypoints) restarts inside it."""
    lower = right_arm.lower + 0.25 * (right_arm.upper - right_arm.lower)
    upper = right_arm.upper - 0.5 * (right_arm.upper - right_arm.lower)
    target = Target(np.array([5.0, 0.0, 0.0]))
    problem = Problem(right_arm, target, SolveOptions(), 1, np.inf, lower=lower, upper=upper)
    assert problem.bounded
    starts = np.array([_random_start(problem, np.random.default_rng(s)) for s in range(50)])
    expected = [lower + (upper - lower) * np.random.default_rng(s).random(6) for s in range(50)]
    np.testing.assert_allclose(starts, expected, rtol=0, atol=1e-15)
    assert np.all(starts >= lower) and np.all(starts <= upper)


@pytest.mark.parametrize(
    "collision",
    [
        SimpleNamespace(joint_names=["right_joint_1"]),  # names, but no check()
        SimpleNamespace(check=lambda q: None, joint_names=None),  # check(), but no names
        SimpleNamespace(check=None, joint_names=["right_joint_1"]),  # check not callable
    ],
)
def test_collision_must_be_a_checker(right_arm: Chain, collision: object) -> None:
    with pytest.raises(
        UsageError, match=r"collision must be a hydrolek_ik\.collision\.CollisionChecker"
    ):
        create_solver("dls", right_arm, collision=collision)


@pytest.mark.parametrize(
    ("name", "params", "limit"), [("dls", {"stall_steps": 10**6}, 500), ("transpose", {}, 2000)]
)
def test_far_target_runs_to_the_documented_iteration_limit(
    right_arm: Chain, name: str, params: dict[str, int], limit: int
) -> None:
    # 10 m away: never reached. Without a stall (dls: none within 10**6 still steps;
    # transpose keeps creeping) the attempt ends at the solver's own iteration limit,
    # as benchmarks/README.md lists them (pinv, dls 500; transpose 2000).
    result = create_solver(name, right_arm, **params).solve(Target(np.array([10.0, 0.0, 0.0])))
    assert (result.status, result.iterations) == (Status.ITERATION_LIMIT, limit)
