<?xml version="1.0"?>
<!--
  Brokk-40 demolition-machine chassis carrying two HydroLek-7W arms (prefixes left_ and right_).

  Frames follow REP 103: base_link at the chassis centre on the ground plane, x forward,
  y left, z up. Units are SI (m, rad, kg).

  Compile without ROS (the include below is relative to this file, so any cwd works):
      hydrolek-ik urdf urdf/brokk_hydrolek.urdf.xacro -o urdf/brokk_hydrolek.urdf
  Mount poses can be overridden with xacro arguments, e.g. left_mount_xyz:="0.6 0.3 0.8".
-->
<robot name="brokk_hydrolek" xmlns:xacro="http://www.ros.org/wiki/xacro">

  <xacro:include filename="hydrolek_arm.xacro"/>

  <!-- Mount poses of the arm bases (DH frame 0) in base_link: xyz in m, rpy in rad.
       Defaults: both arms at the front of the chassis, 0.25 m either side of the centre line,
       on pedestals 0.80 m above the ground, DH z0 vertical (joint 1 = azimuth yaw about +z)
       and DH x0 pointing forward. -->
  <xacro:arg name="left_mount_xyz" default="0.55 0.25 0.80"/>
  <xacro:arg name="left_mount_rpy" default="0 0 0"/>
  <xacro:arg name="right_mount_xyz" default="0.55 -0.25 0.80"/>
  <xacro:arg name="right_mount_rpy" default="0 0 0"/>

  <!-- Brokk-40 chassis: about 1.40 m long, 0.78 m wide over the tracks, 0.90 m high. -->
  <xacro:property name="chassis_mass" value="380.0"/>
  <xacro:property name="chassis_length" value="1.40"/>
  <xacro:property name="chassis_width" value="0.78"/>
  <xacro:property name="chassis_height" value="0.90"/>
  <xacro:property name="track_width" value="0.18"/>
  <xacro:property name="track_height" value="0.30"/>

  <material name="brokk_red">
    <color rgba="0.80 0.10 0.10 1"/>
  </material>
  <material name="track_black">
    <color rgba="0.08 0.08 0.08 1"/>
  </material>

  <!-- Box-geometry helper: one visual and one collision box. -->
  <xacro:macro name="brokk_box" params="xyz size material">
    <visual>
      <origin xyz="${xyz}" rpy="0 0 0"/>
      <geometry>
        <box size="${size}"/>
      </geometry>
      <material name="${material}"/>
    </visual>
    <collision>
      <origin xyz="${xyz}" rpy="0 0 0"/>
      <geometry>
        <box size="${size}"/>
      </geometry>
    </collision>
  </xacro:macro>

  <link name="base_link">
    <!-- Inertia of a solid box of the overall chassis envelope. -->
    <inertial>
      <origin xyz="0 0 0.40" rpy="0 0 0"/>
      <mass value="${chassis_mass}"/>
      <inertia ixx="${chassis_mass * (chassis_width ** 2 + chassis_height ** 2) / 12.0}"
               ixy="0" ixz="0"
               iyy="${chassis_mass * (chassis_length ** 2 + chassis_height ** 2) / 12.0}"
               iyz="0"
               izz="${chassis_mass * (chassis_length ** 2 + chassis_width ** 2) / 12.0}"/>
    </inertial>
    <!-- Left and right tracks. -->
    <xacro:brokk_box xyz="0 ${(chassis_width - track_width) / 2.0} ${track_height / 2.0}"
                     size="${chassis_length} ${track_width} ${track_height}"
                     material="track_black"/>
    <xacro:brokk_box xyz="0 ${-(chassis_width - track_width) / 2.0} ${track_height / 2.0}"
                     size="${chassis_length} ${track_width} ${track_height}"
                     material="track_black"/>
    <!-- Body between and above the tracks. -->
    <xacro:brokk_box xyz="0 0 0.40" size="1.10 0.42 0.30" material="brokk_red"/>
    <!-- Turret / tower, up to the full machine height. -->
    <xacro:brokk_box xyz="-0.15 0 0.725" size="0.50 0.50 0.35" material="brokk_red"/>
    <!-- Arm pedestals at the front (their tops carry the arm mounting plates). -->
    <xacro:brokk_box xyz="0.55 0.25 0.645" size="0.16 0.16 0.19" material="brokk_red"/>
    <xacro:brokk_box xyz="0.55 -0.25 0.645" size="0.16 0.16 0.19" material="brokk_red"/>
  </link>

  <xacro:hydrolek_arm prefix="left_" parent="base_link"
                      xyz="$(arg left_mount_xyz)" rpy="$(arg left_mount_rpy)"/>
  <xacro:hydrolek_arm prefix="right_" parent="base_link"
                      xyz="$(arg right_mount_xyz)" rpy="$(arg right_mount_rpy)"/>

  <!-- MuJoCo: keep the fixed frames (flange, tool0, tcp) as bodies, keep the visual geoms. -->
  <mujoco>
    <compiler discardvisual="false" fusestatic="false"/>
  </mujoco>

</robot>
