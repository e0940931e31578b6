"""Parameter files and shipped presets: matching by kinematics, mismatch handling."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

from hydrolek_ik.description import bundled_urdf
from hydrolek_ik.exceptions import InvalidConfiguration, InvalidTarget, ParameterFileError
from hydrolek_ik.model import Chain, RobotModel
from hydrolek_ik.parameters import (
    BUNDLED_PRESETS_DIR,
    ParameterMismatchWarning,
    load_parameter_file,
)
from hydrolek_ik.solvers import SolveOptions, create_solver
from hydrolek_ik.targets import read_targets, sample_targets


@pytest.fixture(scope="module")
def longer_arm(tmp_path_factory: pytest.TempPathFactory) -> Chain:
    """The right arm with its upper arm (DH a2 = 523.4 mm) lengthened to 1.5 m."""
    text = bundled_urdf().read_text()
    assert text.count('xyz="0.5234 0.0 0.0"') == 2
    path = tmp_path_factory.mktemp("long") / "long.urdf"
    path.write_text(text.replace('xyz="0.5234 0.0 0.0"', 'xyz="1.5 0.0 0.0"'))
    return RobotModel.load(path).chain()


@pytest.mark.parametrize("solver", ["state-space", "ik-pid"])
def test_tuned_preset_serves_both_arms(right_arm: Chain, left_arm: Chain, solver: str) -> None:
    assert right_arm.geometry_hash == left_arm.geometry_hash
    assert create_solver(solver, right_arm).preset == "tuned"
    assert create_solver(solver, left_arm).preset == "tuned"


def test_left_arm_with_tuned_state_space(left_arm: Chain) -> None:
    targets = sample_targets(left_arm, 200, seed=3)
    batch = create_solver("state-space", left_arm).solve_batch(targets)
    assert batch.successes >= 196  # the right arm's held-out rate is 999/1000


@pytest.mark.parametrize("solver", ["state-space", "ik-pid"])
def test_edited_arm_does_not_get_the_tuned_preset(longer_arm: Chain, solver: str) -> None:
    assert longer_arm.joint_names == [f"right_joint_{i}" for i in range(1, 7)]
    assert "tuned" not in create_solver(solver, longer_arm).available_presets()


def test_explicit_file_on_other_kinematics_warns(longer_arm: Chain) -> None:
    path = BUNDLED_PRESETS_DIR / "ik-pid_brokk_hydrolek_right.json"
    with pytest.warns(ParameterMismatchWarning, match="re-tune"):
        solver = create_solver("ik-pid", longer_arm, preset=str(path))
    assert solver.params.kd == pytest.approx(json.loads(path.read_text())["params"]["kd"])


def test_file_for_other_joints_and_kinematics_is_refused(panda: Chain) -> None:
    path = BUNDLED_PRESETS_DIR / "ik-pid_brokk_hydrolek_right.json"
    with pytest.raises(ParameterFileError, match="right_joint_1"):
        load_parameter_file(path, solver="ik-pid", chain=panda)
    with pytest.raises(ParameterFileError, match="not 'dls'"):
        load_parameter_file(path, solver="dls")


def test_matching_file_loads_without_warning(right_arm: Chain) -> None:
    path = BUNDLED_PRESETS_DIR / "state-space_brokk_hydrolek_right.json"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        pfile = load_parameter_file(path, solver="state-space", chain=right_arm)
    assert pfile.warnings == []
    assert pfile.tuning["holdout"]["count"] == 1000
    assert pfile.tuning["holdout"]["successes"] >= 993  # the paper's optimised count


@pytest.mark.parametrize("bad", [np.full(6, np.nan), np.zeros(3), [0.0] * 7, "abc"])
def test_chain_methods_validate_configurations(right_arm: Chain, bad: object) -> None:
    for method in (right_arm.fk, right_arm.fk_position, right_arm.fk_pose, right_arm.jacobian):
        with pytest.raises(InvalidConfiguration):
            method(bad)  # type: ignore[arg-type]
    np.testing.assert_allclose(right_arm.fk([0.0] * 6), right_arm.fk(np.zeros(6)))
    with pytest.raises(InvalidConfiguration):
        right_arm.fk_batch(np.full((2, 6), np.inf))


@pytest.mark.parametrize("seed", [-1, 1.5, True])
def test_sample_targets_rejects_bad_seeds(right_arm: Chain, seed: object) -> None:
    with pytest.raises(InvalidTarget, match="seed"):
        sample_targets(right_arm, 3, seed=seed)  # type: ignore[arg-type]


def test_numpy_scalars_are_valid_options() -> None:
    opts = SolveOptions(position_tolerance=np.float32(1e-3), timeout=np.float64(0.5))
    assert opts.position_tolerance == pytest.approx(1e-3)


def test_bad_quaternion_row_is_located(tmp_path: Path) -> None:
    path = tmp_path / "goals.csv"
    path.write_text("x,y,z,qx,qy,qz,qw\n0.9,0.1,-0.3,0,0,0,1\n0.9,0.1,-0.3,0,0,0,2\n")
    with pytest.raises(InvalidTarget, match=r"target 1 .*unit norm"):
        read_targets(path)
