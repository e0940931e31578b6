<?xml version="1.0"?>
<!--
  HydroLek-7W hydraulic manipulator: a six-joint arm plus a parallel gripper (the 7th function).

  Kinematics come from Table I of the paper, read as STANDARD (distal) Denavit-Hartenberg:

      T_i = Rz(theta_i + offset_i) * Tz(d_i) * Tx(a_i) * Rx(alpha_i)

  with offsets 0, 0, 0, 0, -90 deg, -90 deg for joints 1..6. The joint limits apply to the
  joint variable theta_i (the URDF joint position), not to theta_i + offset_i.

  Units: the table below is typed in the paper's units (mm, deg) for easy checking against the
  paper; every value written to the URDF is converted to SI (m, rad).

  URDF encoding (chosen so that no origin rpy sits at gimbal lock, pitch is always 0):
    * {prefix}base    = DH frame 0 (attached to the parent link by the fixed {prefix}mount_joint).
    * {prefix}link_i  = DH frame i-1 rotated by Rz(q_i); every revolute axis is 0 0 1.
    * {prefix}joint_1 origin is the identity in {prefix}base.
    * {prefix}joint_(i+1) origin in {prefix}link_i = Rz(off_i) Tz(d_i) Tx(a_i) Rx(alpha_i),
      i.e. xyz = (a_i cos off_i, a_i sin off_i, d_i), rpy = (alpha_i, 0, off_i).
    * {prefix}flange  = DH frame 6 (fixed, row 6 of the table applied to {prefix}link_6).
    * {prefix}tool0   = the flange frame itself (identity, no geometry).
    * {prefix}tcp     = gripper tool centre point, sibling of tool0, along flange +z.
    * {prefix}gripper_joint = stroke of ONE finger (m); the second finger mimics it with
      multiplier -1, so the jaw opening is 2 * q_gripper (0 to 0.06 m).
-->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">

  <!-- Table I. Columns: d (mm), a (mm), alpha (deg), offset (deg), range lower (deg),
       range upper (deg). Row k-1 of the list is joint k. -->
  <xacro:property name="hydrolek_dh_table" value="${[
      [   0.0,   70.0,   90.0,   0.0,  -27.07,  40.60],
      [   0.0,  523.4,    0.0,   0.0,  -10.32,  65.64],
      [   0.0,  165.0,  -90.0,   0.0,  -42.01,  21.43],
      [-212.0,   44.45,  90.0,   0.0,  -63.94, 114.97],
      [   0.0,  184.0,  -90.0, -90.0,  -81.52,  -4.16],
      [ 284.8,    0.0,    0.0, -90.0, -260.00, 260.00]]}"/>

  <!-- Unit conversions to SI. -->
  <xacro:property name="hydrolek_mm" value="0.001"/>
  <xacro:property name="hydrolek_deg" value="${pi / 180.0}"/>

  <!-- Gripper dimensions (m) and mass (kg). -->
  <xacro:property name="hydrolek_gripper_length" value="0.12"/>
  <xacro:property name="hydrolek_gripper_stroke" value="0.03"/>

  <!-- Fixed-joint origin equal to DH row `row` (1-based): Rz(off) Tz(d) Tx(a) Rx(alpha). -->
  <xacro:macro name="hydrolek_dh_origin" params="row">
    <xacro:property name="r" value="${hydrolek_dh_table[row - 1]}"/>
    <xacro:property name="a" value="${r[1] * hydrolek_mm}"/>
    <xacro:property name="off" value="${r[3] * hydrolek_deg}"/>
    <origin xyz="${round(a * cos(off), 12) + 0.0} ${round(a * sin(off), 12) + 0.0} ${round(r[0] * hydrolek_mm, 12) + 0.0}"
            rpy="${r[2] * hydrolek_deg} 0 ${off}"/>
  </xacro:macro>

  <!-- A solid cylinder from the link origin to the point (sx, sy, sz) (m): visual, collision
       and the matching inertial (mass in kg, radius in m). -->
  <xacro:macro name="hydrolek_segment" params="sx sy sz radius mass rgba">
    <xacro:property name="length" value="${sqrt(sx * sx + sy * sy + sz * sz)}"/>
    <xacro:property name="pitch" value="${atan2(sqrt(sx * sx + sy * sy), sz)}"/>
    <xacro:property name="yaw" value="${atan2(sy, sx)}"/>
    <xacro:property name="i_rad" value="${mass * (3.0 * radius * radius + length * length) / 12.0}"/>
    <inertial>
      <origin xyz="${sx / 2.0} ${sy / 2.0} ${sz / 2.0}" rpy="0 ${pitch} ${yaw}"/>
      <mass value="${mass}"/>
      <inertia ixx="${i_rad}" ixy="0" ixz="0" iyy="${i_rad}" iyz="0"
               izz="${mass * radius * radius / 2.0}"/>
    </inertial>
    <visual>
      <origin xyz="${sx / 2.0} ${sy / 2.0} ${sz / 2.0}" rpy="0 ${pitch} ${yaw}"/>
      <geometry>
        <cylinder radius="${radius}" length="${length}"/>
      </geometry>
      <material name="hydrolek_yellow">
        <color rgba="${rgba}"/>
      </material>
    </visual>
    <collision>
      <origin xyz="${sx / 2.0} ${sy / 2.0} ${sz / 2.0}" rpy="0 ${pitch} ${yaw}"/>
      <geometry>
        <cylinder radius="${radius}" length="${length}"/>
      </geometry>
    </collision>
  </xacro:macro>

  <!-- One DH stage: revolute {prefix}joint_<i> (axis z, Table I range) and {prefix}link_<i>,
       whose body is a cylinder towards the origin of the next DH frame. Effort in N m,
       velocity in rad/s, mass in kg, radius in m. -->
  <xacro:macro name="hydrolek_stage" params="prefix i parent radius mass effort velocity">
    <xacro:property name="r" value="${hydrolek_dh_table[i - 1]}"/>
    <xacro:property name="a" value="${r[1] * hydrolek_mm}"/>
    <xacro:property name="off" value="${r[3] * hydrolek_deg}"/>
    <joint name="${prefix}joint_${i}" type="revolute">
      <parent link="${parent}"/>
      <child link="${prefix}link_${i}"/>
      <xacro:if value="${i == 1}">
        <origin xyz="0 0 0" rpy="0 0 0"/>
      </xacro:if>
      <xacro:unless value="${i == 1}">
        <xacro:hydrolek_dh_origin row="${i - 1}"/>
      </xacro:unless>
      <axis xyz="0 0 1"/>
      <limit lower="${r[4] * hydrolek_deg}" upper="${r[5] * hydrolek_deg}"
             effort="${effort}" velocity="${velocity}"/>
      <dynamics damping="20.0" friction="0.0"/>
    </joint>
    <link name="${prefix}link_${i}">
      <xacro:hydrolek_segment sx="${round(a * cos(off), 12) + 0.0}" sy="${round(a * sin(off), 12) + 0.0}"
                              sz="${r[0] * hydrolek_mm}" radius="${radius}" mass="${mass}"
                              rgba="0.95 0.65 0.05 1"/>
    </link>
  </xacro:macro>

  <!--
    The arm. Parameters:
      prefix  name prefix of every link and joint, e.g. "left_"
      parent  link the arm base is mounted on
      xyz     position of {prefix}base (DH frame 0) in parent (m), "x y z"
      rpy     orientation of {prefix}base in parent (rad), "roll pitch yaw"
  -->
  <xacro:macro name="hydrolek_arm" params="prefix parent xyz:='0 0 0' rpy:='0 0 0'">

    <joint name="${prefix}mount_joint" type="fixed">
      <parent link="${parent}"/>
      <child link="${prefix}base"/>
      <origin xyz="${xyz}" rpy="${rpy}"/>
    </joint>

    <!-- DH frame 0: z is the azimuth (joint 1) axis. A mounting plate just below it. -->
    <link name="${prefix}base">
      <inertial>
        <origin xyz="0 0 -0.03" rpy="0 0 0"/>
        <mass value="4.0"/>
        <inertia ixx="${4.0 * (3.0 * 0.09 * 0.09 + 0.06 * 0.06) / 12.0}" ixy="0" ixz="0"
                 iyy="${4.0 * (3.0 * 0.09 * 0.09 + 0.06 * 0.06) / 12.0}" iyz="0"
                 izz="${4.0 * 0.09 * 0.09 / 2.0}"/>
      </inertial>
      <visual>
        <origin xyz="0 0 -0.03" rpy="0 0 0"/>
        <geometry>
          <cylinder radius="0.09" length="0.06"/>
        </geometry>
        <material name="hydrolek_grey">
          <color rgba="0.3 0.3 0.3 1"/>
        </material>
      </visual>
      <collision>
        <origin xyz="0 0 -0.03" rpy="0 0 0"/>
        <geometry>
          <cylinder radius="0.09" length="0.06"/>
        </geometry>
      </collision>
    </link>

    <!-- Joints 1..6 (azimuth yaw, shoulder pitch, elbow pitch, forearm roll, wrist pitch,
         wrist roll) with hydraulic-actuator effort (N m) and velocity (rad/s). -->
    <xacro:hydrolek_stage prefix="${prefix}" i="1" parent="${prefix}base"
                          radius="0.06" mass="3.0" effort="900" velocity="0.8"/>
    <xacro:hydrolek_stage prefix="${prefix}" i="2" parent="${prefix}link_1"
                          radius="0.05" mass="4.0" effort="1200" velocity="0.8"/>
    <xacro:hydrolek_stage prefix="${prefix}" i="3" parent="${prefix}link_2"
                          radius="0.045" mass="2.5" effort="800" velocity="0.8"/>
    <xacro:hydrolek_stage prefix="${prefix}" i="4" parent="${prefix}link_3"
                          radius="0.04" mass="2.0" effort="300" velocity="1.2"/>
    <xacro:hydrolek_stage prefix="${prefix}" i="5" parent="${prefix}link_4"
                          radius="0.035" mass="1.5" effort="300" velocity="1.2"/>
    <xacro:hydrolek_stage prefix="${prefix}" i="6" parent="${prefix}link_5"
                          radius="0.03" mass="1.2" effort="150" velocity="1.5"/>

    <!-- DH frame 6 (row 6 applied to link_6). -->
    <joint name="${prefix}flange_joint" type="fixed">
      <parent link="${prefix}link_6"/>
      <child link="${prefix}flange"/>
      <xacro:hydrolek_dh_origin row="6"/>
    </joint>
    <link name="${prefix}flange"/>

    <!-- ROS-Industrial tool0: identical to the flange, no geometry. -->
    <joint name="${prefix}tool0_joint" type="fixed">
      <parent link="${prefix}flange"/>
      <child link="${prefix}tool0"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
    </joint>
    <link name="${prefix}tool0"/>

    <!-- Gripper (7th function): a palm on the flange and two fingers sliding along flange y. -->
    <joint name="${prefix}gripper_mount_joint" type="fixed">
      <parent link="${prefix}flange"/>
      <child link="${prefix}gripper_body"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
    </joint>
    <link name="${prefix}gripper_body">
      <inertial>
        <origin xyz="0 0 0.03" rpy="0 0 0"/>
        <mass value="1.0"/>
        <inertia ixx="${1.0 * (0.12 * 0.12 + 0.06 * 0.06) / 12.0}" ixy="0" ixz="0"
                 iyy="${1.0 * (0.08 * 0.08 + 0.06 * 0.06) / 12.0}" iyz="0"
                 izz="${1.0 * (0.08 * 0.08 + 0.12 * 0.12) / 12.0}"/>
      </inertial>
      <visual>
        <origin xyz="0 0 0.03" rpy="0 0 0"/>
        <geometry>
          <box size="0.08 0.12 0.06"/>
        </geometry>
        <material name="hydrolek_grey">
          <color rgba="0.3 0.3 0.3 1"/>
        </material>
      </visual>
      <collision>
        <origin xyz="0 0 0.03" rpy="0 0 0"/>
        <geometry>
          <box size="0.08 0.12 0.06"/>
        </geometry>
      </collision>
    </link>

    <!-- Finger stroke (m): 0 = closed, 0.03 = fully open. Force in N,
         speed in m/s. -->
    <joint name="${prefix}gripper_joint" type="prismatic">
      <parent link="${prefix}gripper_body"/>
      <child link="${prefix}finger_1"/>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <axis xyz="0 1 0"/>
      <limit lower="0.0" upper="${hydrolek_gripper_stroke}" effort="400" velocity="0.05"/>
    </joint>
    <joint name="${prefix}gripper_mimic_joint" type="prismatic">
      <parent link="${prefix}gripper_body"/>
      <child link="${prefix}finger_2"/>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <axis xyz="0 1 0"/>
      <limit lower="${-hydrolek_gripper_stroke}" upper="0.0" effort="400" velocity="0.05"/>
      <mimic joint="${prefix}gripper_joint" multiplier="-1" offset="0"/>
    </joint>
    <xacro:macro name="hydrolek_finger" params="name side">
      <link name="${name}">
        <inertial>
          <origin xyz="0 ${side * 0.005} 0.03" rpy="0 0 0"/>
          <mass value="0.1"/>
          <inertia ixx="${0.1 * (0.01 * 0.01 + 0.06 * 0.06) / 12.0}" ixy="0" ixz="0"
                   iyy="${0.1 * (0.02 * 0.02 + 0.06 * 0.06) / 12.0}" iyz="0"
                   izz="${0.1 * (0.02 * 0.02 + 0.01 * 0.01) / 12.0}"/>
        </inertial>
        <visual>
          <origin xyz="0 ${side * 0.005} 0.03" rpy="0 0 0"/>
          <geometry>
            <box size="0.02 0.01 0.06"/>
          </geometry>
          <material name="hydrolek_grey">
            <color rgba="0.3 0.3 0.3 1"/>
          </material>
        </visual>
        <collision>
          <origin xyz="0 ${side * 0.005} 0.03" rpy="0 0 0"/>
          <geometry>
            <box size="0.02 0.01 0.06"/>
          </geometry>
        </collision>
      </link>
    </xacro:macro>
    <xacro:hydrolek_finger name="${prefix}finger_1" side="1"/>
    <xacro:hydrolek_finger name="${prefix}finger_2" side="-1"/>

    <!-- Tool centre point between the finger tips, sibling of tool0. -->
    <joint name="${prefix}tcp_joint" type="fixed">
      <parent link="${prefix}flange"/>
      <child link="${prefix}tcp"/>
      <origin xyz="0 0 ${hydrolek_gripper_length}" rpy="0 0 0"/>
    </joint>
    <link name="${prefix}tcp"/>

  </xacro:macro>

</robot>
