"""The viewer's logic without a browser: gizmo targets, live IK, playback files, obstacles,
scene files, readouts, and the viser server itself (started, driven from Python, stopped)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from hydrolek_ik.exceptions import FrameNotFound, InvalidTarget, UsageError
from hydrolek_ik.model import Chain, RobotModel
from hydrolek_ik.viewer.live import LiveIK, RobotState, check_chains, default_chains
from hydrolek_ik.viewer.poses import (
    from_wxyz_position,
    pose_in_frame,
    target_in_base,
    to_wxyz_position,
)
from hydrolek_ik.viewer.readout import joints_markdown, limit_notes, solve_markdown


def _random_pose(rng: np.random.Generator) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = pin.rpy.rpyToMatrix(rng.uniform(-3, 3, 3))
    out[:3, 3] = rng.uniform(-2, 2, 3)
    return out


# ---------------------------------------------------------------------------- poses
def test_wxyz_round_trip_and_scalar_first() -> None:
    rng = np.random.default_rng(1)
    for _ in range(20):
        pose = _random_pose(rng)
        wxyz, position = to_wxyz_position(pose)
        assert wxyz[0] >= 0 and abs(np.linalg.norm(wxyz) - 1) < 1e-12
        np.testing.assert_allclose(from_wxyz_position(wxyz, position), pose, atol=1e-12)
    half = np.sqrt(0.5)  # 90 degrees about z, scalar first
    np.testing.assert_allclose(
        from_wxyz_position([half, 0, 0, half], [0, 0, 0])[:3, :3],
        [[0, -1, 0], [1, 0, 0], [0, 0, 1]],
        atol=1e-12,
    )
    with pytest.raises(InvalidTarget):
        from_wxyz_position([0, 0, 0, 0], [0, 0, 0])
    with pytest.raises(InvalidTarget):
        from_wxyz_position([1, 0, 0, 0], [0, np.nan, 0])


def test_target_in_base_frame() -> None:
    rng = np.random.default_rng(2)
    world_t_base, world_t_gizmo = _random_pose(rng), _random_pose(rng)
    expected = np.linalg.inv(world_t_base) @ world_t_gizmo
    np.testing.assert_allclose(pose_in_frame(world_t_base, world_t_gizmo), expected, atol=1e-12)
    pose = target_in_base(world_t_base, world_t_gizmo, orientation=True)
    np.testing.assert_allclose(pose.position, expected[:3, 3], atol=1e-12)
    np.testing.assert_allclose(pose.rotation, expected[:3, :3], atol=1e-12)
    position_only = target_in_base(world_t_base, world_t_gizmo, orientation=False)
    assert position_only.rotation is None


# ---------------------------------------------------------------------------- live IK
def test_default_chains(hydrolek: RobotModel, planar: Chain) -> None:
    arms = default_chains(hydrolek, "right_base", "right_tool0")
    assert [(c.base_frame, c.tip_frame) for c in arms] == [
        ("right_base", "right_tool0"),
        ("left_base", "left_tool0"),
    ]
    (only,) = default_chains(planar.robot, "base_link", "tool0")
    assert only.tip_frame == "tool0"


def test_check_chains_refuses_shared_joints_and_other_robots(
    hydrolek: RobotModel, right_arm: Chain, planar: Chain
) -> None:
    with pytest.raises(UsageError, match="two chains"):
        check_chains(hydrolek, [right_arm, hydrolek.chain("right_base", "right_tool0")])
    with pytest.raises(UsageError, match="in two chains"):
        check_chains(hydrolek, [right_arm, hydrolek.chain("right_base", "right_flange")])
    with pytest.raises(UsageError, match="another robot"):
        check_chains(hydrolek, [planar])
    with pytest.raises(UsageError, match="at least one"):
        check_chains(hydrolek, [])


def test_robot_state_names_and_frames(hydrolek: RobotModel) -> None:
    state = RobotState(hydrolek)
    assert "right_gripper_joint" in state.joint_names
    assert "right_gripper_mimic_joint" not in state.joint_names  # no q of its own
    state.set_values(["right_joint_2"], [0.3])
    assert state.values(["right_joint_2"])[0] == 0.3
    with pytest.raises(UsageError, match="not 1-DOF joints"):
        state.set_values(["no_such_joint"], [0.0])
    with pytest.raises(FrameNotFound):
        state.frame_pose("no_such_frame")


def test_live_solve_reaches_a_scene_frame_pose(hydrolek: RobotModel) -> None:
    live = LiveIK(hydrolek, default_chains(hydrolek, "right_base", "right_tool0"))
    arm = live.labels.index("left_tool0")
    chain = live.chains[arm]
    q_goal = chain.mid_configuration + np.array([0.2, -0.1, 0.1, 0.3, -0.2, 0.5])
    world_t_goal = live.state.frame_pose(chain.base_frame) @ chain.fk(q_goal)
    right_before = live.arm_q(0)
    report = live.solve(arm, world_t_goal)
    assert report.success and report.with_orientation and report.count == 1
    np.testing.assert_allclose(live.tip_pose(arm)[:3, 3], world_t_goal[:3, 3], atol=1e-3)
    np.testing.assert_array_equal(live.arm_q(0), right_before)  # the other arm stays
    assert live.last[arm] == report


def test_live_position_only_solvers_and_switches(hydrolek: RobotModel) -> None:
    live = LiveIK(hydrolek, [hydrolek.chain("right_base", "right_tool0")], solver="lm")
    live.set_solver("state-space")  # its tuned preset solves position targets only
    assert live.preset == "tuned" and not live.takes_orientation(0)
    report = live.solve(0, live.tip_pose(0))
    assert report.orientation_error is None and not report.with_orientation
    assert "paper" in live.presets() and live.preset in live.presets()
    live.set_solver("lm")
    live.orientation = False
    assert not live.takes_orientation(0)
    with pytest.raises(UsageError):
        live.set_solver("no-such-solver")
    assert live.solver_name == "lm"  # unchanged after a failed switch


# ---------------------------------------------------------------------------- readouts
def test_readout_text(hydrolek: RobotModel) -> None:
    live = LiveIK(hydrolek, [hydrolek.chain("right_base", "right_tool0")])
    assert "drag the gizmo" in solve_markdown(None, "right_tool0")
    text = solve_markdown(live.solve(0, live.tip_pose(0)), "right_tool0")
    for part in ("converged", "solve #1", "lm", "iterations", "ms", "mm", "rad"):
        assert part in text
    chain = live.chains[0]
    q = chain.mid_configuration.copy()
    q[2] = chain.upper[2]
    notes = limit_notes(chain.joint_names, q, chain.lower, chain.upper)
    assert notes == [f"right_joint_3 at upper limit {chain.upper[2]:.3f}"]
    assert "in [" in joints_markdown(chain.joint_names, q, chain.lower, chain.upper)
