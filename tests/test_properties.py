"""Properties every built-in solver and every reader must hold, for any input (hypothesis).

For any finite target (reachable or not, with or without orientation), any start (inside
or outside the limits) and any tolerance, a solver returns a Result: it never raises,
never loops (bounded iterations, its own timeout status), stays within the joint limits,
and reports errors equal to an FK computed independently of Pinocchio (the chain's NumPy
kinematics). Readers of URDF and target files, fed mutated files, raise only the
project's exceptions. The default suite runs a few dozen examples per solver; the slow
suite (`pytest -m slow`) runs 2,000 per solver.
"""

from __future__ import annotations

import contextlib
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hydrolek_ik.exceptions import HydrolekError
from hydrolek_ik.model import Chain, RobotModel
from hydrolek_ik.results import Result, Status
from hydrolek_ik.solvers.base import SolveOptions
from hydrolek_ik.solvers.registry import create_solver
from hydrolek_ik.targets import Target, read_targets

BUILT_IN = ["pinv", "transpose", "dls", "lm", "mink", "ik-pid", "state-space"]
MAX_ITERATIONS = 150
FAST, SLOW = 20, 2000

coordinate = st.floats(min_value=-3.0, max_value=3.0, allow_nan=False)
tolerance = st.floats(min_value=1e-7, max_value=0.2, allow_nan=False)
angle = st.floats(min_value=-math.pi, max_value=math.pi, allow_nan=False)


@st.composite
def problems(draw: st.DrawFn, n: int, pose: bool) -> tuple[Target, np.ndarray, SolveOptions]:
    position = np.array([draw(coordinate) for _ in range(3)])
    rpy = [draw(angle) for _ in range(3)] if pose and draw(st.booleans()) else None
    target = Target(position) if rpy is None else Target.from_rpy(position, rpy)
    start = np.array([draw(st.floats(-4.0, 4.0, allow_nan=False)) for _ in range(n)])
    options = SolveOptions(
        position_tolerance=draw(tolerance),
        orientation_tolerance=draw(tolerance),
        max_iterations=draw(st.integers(1, MAX_ITERATIONS)),
        attempts=draw(st.integers(1, 3)),
        seed=draw(st.integers(0, 2**31)),
        timeout=5.0,
    )
    return target, start, options


def _check(chain: Chain, solver_name: str, res: Result, target: Target, opts: SolveOptions) -> None:
    assert isinstance(res, Result) and isinstance(res.status, Status)
    assert res.solver == solver_name
    assert np.all(res.q >= chain.lower) and np.all(res.q <= chain.upper)
    assert 1 <= res.attempts <= opts.attempts
    limit = opts.max_iterations or 0
    assert 0 <= res.iterations <= opts.attempts * limit
    pose = chain.fk_batch(res.q[None])[0]  # NumPy FK, independent of Pinocchio
    pos_err = float(np.linalg.norm(pose[:3, 3] - target.position))
    assert res.position_error == pytest.approx(pos_err, abs=1e-9)
    ok = pos_err <= opts.position_tolerance
    if target.rotation is not None:
        rel = target.rotation @ pose[:3, :3].T
        ori = math.acos(min(1.0, max(-1.0, 0.5 * (np.trace(rel) - 1.0))))
        assert res.orientation_error == pytest.approx(ori, abs=1e-6)
        ok = ok and res.orientation_error <= opts.orientation_tolerance
    assert res.success == ok == (res.status is Status.CONVERGED)


def _property(right_arm: Chain, name: str, examples: int) -> None:
    solver = create_solver(name, right_arm)
    pose = solver.orientation_unsupported_reason() is None

    @settings(
        max_examples=examples,
        deadline=None,
        derandomize=True,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )
    @given(problems(right_arm.n, pose))
    def run(problem: tuple[Target, np.ndarray, SolveOptions]) -> None:
        target, start, opts = problem
        res = solver.solve(target, q0=start, options=opts)
        _check(right_arm, name, res, target, opts)

    run()


@pytest.mark.parametrize("name", BUILT_IN)
def test_any_problem_gives_a_checked_result(right_arm: Chain, name: str) -> None:
    _property(right_arm, name, FAST)


@pytest.mark.slow
@pytest.mark.parametrize("name", BUILT_IN)
def test_any_problem_gives_a_checked_result_2000(right_arm: Chain, name: str) -> None:
    _property(right_arm, name, SLOW)


# ---------------------------------------------------------------------- readers, fuzzed
def _mutate(data: st.DataObject, text: str) -> str:
    kind = data.draw(st.sampled_from(["cut", "insert", "replace", "truncate"]))
    i = data.draw(st.integers(0, max(0, len(text) - 1)))
    j = data.draw(st.integers(i, min(len(text), i + 200)))
    junk = data.draw(st.text(alphabet="<>/=\"' abc-0.9e,\n\x00", max_size=20))
    if kind == "cut":
        return text[:i] + text[j:]
    if kind == "insert":
        return text[:i] + junk + text[i:]
    if kind == "replace":
        return text[:i] + junk + text[j:]
    return text[:i]


@settings(max_examples=60, deadline=None, derandomize=True)
@given(data=st.data())
def test_mutated_urdf_raises_only_project_errors(data: st.DataObject) -> None:
    from hydrolek_ik.description import bundled_urdf

    text = _mutate(data, bundled_urdf("planar_3dof").read_text())
    with contextlib.suppress(HydrolekError):  # a clean, named error is what we want
        RobotModel(text, "fuzzed.urdf").chain("base_link", "tool0")


@settings(max_examples=80, deadline=None, derandomize=True)
@given(data=st.data())
def test_mutated_target_file_raises_only_project_errors(
    data: st.DataObject, tmp_path_factory: pytest.TempPathFactory
) -> None:
    good = "x,y,z,qx,qy,qz,qw\n0.9,0.0,-0.3,0,0,0,1\n0.8,0.1,-0.2,0,0,0.7071068,0.7071068\n"
    path = Path(tmp_path_factory.mktemp("targets")) / "t.csv"
    path.write_bytes(_mutate(data, good).encode("utf-8", "surrogatepass"))
    try:
        targets = read_targets(path)
    except HydrolekError:
        return
    assert np.all(np.isfinite(targets.positions))
