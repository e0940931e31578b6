# Joint speed and acceleration limits of the bundled Brokk-HydroLek robot, in MoveIt's
# joint_limits.yaml format (rad/s, rad/s^2; the grippers in m/s, m/s^2). Read by
# `hydrolek-ik track` (hydrolek_ik.tracking.limits) for this robot; other robots use their
# URDF's <limit velocity> unless `--joint-limits FILE` gives a file like this one.
#
# Assumptions (no data sheet gives them): the velocities equal the URDF's <limit velocity>
# (hydrolek_arm.xacro): 0.8 rad/s (46 deg/s) for the three proximal joints, driven by
# hydraulic cylinders through linkages, 1.2 rad/s (69 deg/s) for forearm roll and wrist
# pitch and 1.5 rad/s (86 deg/s) for wrist roll (rotary actuators), which is the range of
# heavy-duty hydraulic manipulators of this size (about 30-90 deg/s joint speed). The
# accelerations let a joint reach its full speed in about 0.4 s (proximal) and 0.3 s
# (wrist), the response of a servo valve and the arm's own inertia.
joint_limits:
  right_joint_1: {has_velocity_limits: true, max_velocity: 0.8, has_acceleration_limits: true, max_acceleration: 2.0}
  right_joint_2: {has_velocity_limits: true, max_velocity: 0.8, has_acceleration_limits: true, max_acceleration: 2.0}
  right_joint_3: {has_velocity_limits: true, max_velocity: 0.8, has_acceleration_limits: true, max_acceleration: 2.0}
  right_joint_4: {has_velocity_limits: true, max_velocity: 1.2, has_acceleration_limits: true, max_acceleration: 4.0}
  right_joint_5: {has_velocity_limits: true, max_velocity: 1.2, has_acceleration_limits: true, max_acceleration: 4.0}
  right_joint_6: {has_velocity_limits: true, max_velocity: 1.5, has_acceleration_limits: true, max_acceleration: 5.0}
  right_gripper_joint: {has_velocity_limits: true, max_velocity: 0.05, has_acceleration_limits: true, max_acceleration: 0.2}
  left_joint_1: {has_velocity_limits: true, max_velocity: 0.8, has_acceleration_limits: true, max_acceleration: 2.0}
  left_joint_2: {has_velocity_limits: true, max_velocity: 0.8, has_acceleration_limits: true, max_acceleration: 2.0}
  left_joint_3: {has_velocity_limits: true, max_velocity: 0.8, has_acceleration_limits: true, max_acceleration: 2.0}
  left_joint_4: {has_velocity_limits: true, max_velocity: 1.2, has_acceleration_limits: true, max_acceleration: 4.0}
  left_joint_5: {has_velocity_limits: true, max_velocity: 1.2, has_acceleration_limits: true, max_acceleration: 4.0}
  left_joint_6: {has_velocity_limits: true, max_velocity: 1.5, has_acceleration_limits: true, max_acceleration: 5.0}
  left_gripper_joint: {has_velocity_limits: true, max_velocity: 0.05, has_acceleration_limits: true, max_acceleration: 0.2}
