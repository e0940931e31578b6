"""Model core: chain selection, FK and Jacobians (checked against finite differences)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hydrolek_ik.exceptions import (
    ChainError,
    FrameNotFound,
    InvalidConfiguration,
    ModelFileNotFound,
    UnsupportedJoint,
)
from hydrolek_ik.model import Chain, RobotModel, load_chain


def numeric_jacobian(chain: Chain, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Central differences of FK: linear rows from positions, angular rows from log3."""
    jac = np.zeros((6, chain.n))
    for i in range(chain.n):
        dq = np.zeros(chain.n)
        dq[i] = h
        plus, minus = chain.fk(q + dq), chain.fk(q - dq)
        jac[:3, i] = (plus[:3, 3] - minus[:3, 3]) / (2 * h)
        jac[3:, i] = pin.log3(plus[:3, :3] @ minus[:3, :3].T) / (2 * h)
    return jac


@pytest.mark.parametrize("name", ["right_arm", "left_arm", "planar", "panda", "ur5", "oblique"])
def test_jacobian_matches_finite_differences(name: str, request: pytest.FixtureRequest) -> None:
    chain: Chain = request.getfixturevalue(name)
    rng = np.random.default_rng(7)
    for q in chain.random_configurations(20, rng):
        expected = numeric_jacobian(chain, q)
        np.testing.assert_allclose(chain.jacobian(q), expected, atol=1e-6)
        np.testing.assert_allclose(chain.jacobian_batch(q[None])[0], expected, atol=1e-6)


@pytest.mark.parametrize("name", ["right_arm", "left_arm", "planar", "panda", "ur5", "oblique"])
def test_batched_fk_equals_pinocchio(name: str, request: pytest.FixtureRequest) -> None:
    chain: Chain = request.getfixturevalue(name)
    qs = chain.random_configurations(200, np.random.default_rng(3))
    batch = chain.fk_batch(qs)
    for q, pose in zip(qs, batch, strict=True):
        np.testing.assert_allclose(pose, chain.fk(q), atol=1e-12)
        pos, rot = chain.fk_pose(q)
        np.testing.assert_allclose(pose[:3, 3], pos, atol=1e-12)
        np.testing.assert_allclose(pose[:3, :3], rot, atol=1e-12)
        np.testing.assert_allclose(chain.fk_position(q), pos, atol=1e-12)


def test_default_chain_is_right_arm(right_arm: Chain) -> None:
    chain = load_chain()
    assert chain.base_frame == "right_base" and chain.tip_frame == "right_tool0"
    assert chain.joint_names == [f"right_joint_{i}" for i in range(1, 7)]
    np.testing.assert_allclose(chain.lower, right_arm.lower)
    # Table I ranges, degrees -> radians.
    table = [(-27.07, 40.60), (-10.32, 65.64), (-42.01, 21.43), (-63.94, 114.97),
             (-81.52, -4.16), (-260.0, 260.0)]  # fmt: skip
    np.testing.assert_allclose(np.degrees(chain.lower), [lo for lo, _ in table], atol=1e-9)
    np.testing.assert_allclose(np.degrees(chain.upper), [hi for _, hi in table], atol=1e-9)


def test_chain_from_chassis_root_includes_mount(hydrolek: RobotModel, right_arm: Chain) -> None:
    from_root = hydrolek.chain("base_link", "right_tool0")
    assert from_root.joint_names == right_arm.joint_names
    q = right_arm.mid_configuration
    full = hydrolek.pin_model
    data = full.createData()
    qf = pin.neutral(full)
    for name, value in zip(right_arm.joint_names, q, strict=True):
        qf[full.idx_qs[full.getJointId(name)]] = value
    pin.framesForwardKinematics(full, data, qf)
    base_T = data.oMf[full.getFrameId("right_base")].homogeneous
    tip_T = data.oMf[full.getFrameId("right_tool0")].homogeneous
    np.testing.assert_allclose(from_root.fk(q), tip_T, atol=1e-12)
    np.testing.assert_allclose(right_arm.fk(q), np.linalg.inv(base_T) @ tip_T, atol=1e-12)


def test_intermediate_base_gives_sub_chain(hydrolek: RobotModel, right_arm: Chain) -> None:
    sub = hydrolek.chain("right_link_3", "right_tool0")
    assert sub.joint_names == ["right_joint_4", "right_joint_5", "right_joint_6"]


def test_unknown_frame_lists_available(hydrolek: RobotModel) -> None:
    with pytest.raises(FrameNotFound) as info:
        hydrolek.chain("right_base", "right_tol0")
    message = str(info.value)
    assert "right_tol0" in message and "right_tool0" in message and "left_base" in message


def test_base_not_upstream_is_rejected(hydrolek: RobotModel) -> None:
    with pytest.raises(ChainError, match="not upstream"):
        hydrolek.chain("left_link_2", "right_tool0")
    with pytest.raises(ChainError, match="no joint moves"):
        hydrolek.chain("right_flange", "right_tool0")


def test_missing_file_raises() -> None:
    with pytest.raises(ModelFileNotFound, match=r"not/there\.urdf"):
        RobotModel.load("not/there.urdf")


def test_xacro_file_loads_with_mappings(hydrolek: RobotModel) -> None:
    from hydrolek_ik.description import bundled_xacro

    robot = RobotModel.load(bundled_xacro(), {"right_mount_xyz": "0.5 -0.4 1.0"})
    moved = robot.chain("base_link", "right_tool0")
    default = hydrolek.chain("base_link", "right_tool0")
    q = default.mid_configuration
    shift = moved.fk(q)[:3, 3] - default.fk(q)[:3, 3]
    np.testing.assert_allclose(shift, [0.5 - 0.55, -0.4 + 0.25, 1.0 - 0.80], atol=1e-12)
    # Relative to its own base the arm is unchanged.
    np.testing.assert_allclose(robot.chain().fk(q), hydrolek.chain().fk(q), atol=1e-12)


def test_other_fixed_frame_can_be_base(hydrolek: RobotModel, right_arm: Chain) -> None:
    chain = hydrolek.chain("left_base", "right_tool0")  # fixed on the chassis: allowed
    assert chain.joint_names == right_arm.joint_names
    q = right_arm.mid_configuration
    offset = chain.fk(q)[:3, 3] - right_arm.fk(q)[:3, 3]
    np.testing.assert_allclose(offset, [0.0, -0.5, 0.0], atol=1e-12)  # mounts 0.5 m apart


@given(st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=0, max_size=9))
@settings(max_examples=50, deadline=None)
def test_bad_configurations_raise(right_arm: Chain, values: list[float]) -> None:
    arr = np.array(values, dtype=float)
    if arr.shape == (6,) and np.all(np.isfinite(arr)):
        assert right_arm.check_configuration(arr).shape == (6,)
    else:
        with pytest.raises(InvalidConfiguration):
            right_arm.check_configuration(arr)


def test_limits_and_helpers(right_arm: Chain) -> None:
    mid = right_arm.mid_configuration
    assert right_arm.within_limits(mid)
    zero = right_arm.zero_configuration
    assert zero[4] == pytest.approx(np.radians(-4.16))  # joint 5 range excludes 0
    assert not right_arm.within_limits(np.zeros(6))
    np.testing.assert_allclose(right_arm.clip(np.zeros(6)), zero)


def _two_joint_urdf(first: str, second_extra: str = "") -> str:
    """A two-joint arm; ``first`` is the first joint's type and contents."""
    return f"""<robot name="two">
  <link name="base"/><link name="l1"/><link name="tip"/>
  <joint name="j1" {first}</joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="tip"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>{second_extra}</joint>
</robot>"""


_J1 = '<parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>'
_J1_LIMITS = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'


@pytest.mark.parametrize(
    ("urdf", "message"),
    [
        # A continuous joint has 2 configuration values (cos, sin) in Pinocchio.
        (_two_joint_urdf(f'type="continuous">{_J1}'), r"'j1' \(JointModelRUBZ\) is not a 1-DOF"),
        # A mimic joint follows another one: not a degree of freedom of its own.
        (
            _two_joint_urdf(f'type="revolute">{_J1}{_J1_LIMITS}', '<mimic joint="j1"/>'),
            r"'j2' \(JointModelMimic\) is not a 1-DOF",
        ),
    ],
)
def test_chain_through_a_joint_that_is_not_one_dof_is_unsupported(urdf: str, message: str) -> None:
    with pytest.raises(UnsupportedJoint, match=message):
        RobotModel(urdf).chain("base", "tip")


def test_chain_beyond_a_continuous_joint_and_with_a_zero_range_joint() -> None:
    """A chain that leaves the continuous joint out loads; so does a joint whose limits are
    equal (a locked joint: lower > upper is the URDF error)."""
    robot = RobotModel(_two_joint_urdf(f'type="continuous">{_J1}'))
    assert robot.chain("l1", "tip").joint_names == ["j2"]
    locked = '<limit lower="0.5" upper="0.5" effort="1" velocity="1"/>'
    chain = RobotModel(_two_joint_urdf(f'type="revolute">{_J1}{locked}')).chain("base", "tip")
    assert chain.lower[0] == chain.upper[0] == 0.5


def test_float_arrays_of_the_wrong_shape_are_invalid(right_arm: Chain) -> None:
    n = right_arm.n
    for shape in [(n - 1,), (n + 1,), (), (1, n)]:
        with pytest.raises(InvalidConfiguration):
            right_arm.fk(np.zeros(shape))


def test_within_limits_uses_the_slack_on_both_sides(right_arm: Chain) -> None:
    """An absolute slack [rad], beyond either limit (the arm's limits have both signs)."""
    for bound, outward in ((right_arm.lower, -1.0), (right_arm.upper, 1.0)):
        assert right_arm.within_limits(bound + outward * 0.5e-9)
        assert not right_arm.within_limits(bound + outward * 2e-9)
        assert right_arm.within_limits(bound + outward * 2e-3, slack=3e-3)
        assert right_arm.within_limits(bound, slack=0.0)


def test_random_configurations_fill_the_limits(right_arm: Chain) -> None:
    qs = right_arm.random_configurations(500, np.random.default_rng(0))
    assert qs.shape == (500, right_arm.n)
    assert np.all(qs >= right_arm.lower) and np.all(qs <= right_arm.upper)
    span = right_arm.upper - right_arm.lower
    assert np.all(qs.min(axis=0) < right_arm.lower + 0.05 * span)
    assert np.all(qs.max(axis=0) > right_arm.upper - 0.05 * span)


def test_limits_and_mid_configuration_are_read_only(right_arm: Chain) -> None:
    for arr in (right_arm.lower, right_arm.upper, right_arm.mid_configuration):
        with pytest.raises(ValueError, match="read-only"):
            arr[0] = 0.0


def test_chain_from_the_root_link_includes_the_first_joint(planar: Chain, panda: Chain) -> None:
    """Pinocchio's joint 1 is the robot's first joint (0 is the universe): a chain from the
    root link starts with it."""
    assert planar.joint_names == ["joint_1", "joint_2", "joint_3"]
    assert panda.joint_names == [f"panda_joint{i}" for i in range(1, 8)]


def test_one_joint_jacobian_keeps_its_column(single: Chain) -> None:
    """Pinocchio hands a one-joint model's 6 x 1 Jacobian back as a vector; the chain keeps
    it ``(6, n)``, equal to the batched Jacobian (cross products of the joint frames)."""
    q = np.array([0.7])
    jac = single.jacobian(q)
    assert jac.shape == (6, 1)
    np.testing.assert_allclose(jac, single.jacobian_batch(q[None])[0], rtol=0, atol=1e-12)
