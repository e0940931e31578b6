<?xml version="1.0"?>
<!--
  Three-link planar arm of Table III: three revolute joints about z, links of 2 m along x,
  joint range -60 to +60 deg, all zero = links aligned with x, so the tool is at (6, 0, 0) m.
  The arm moves in the x-y plane of base_link (REP 103). Units: m, rad, kg.

  Compile: hydrolek-ik urdf urdf/planar_3dof.urdf.xacro -o urdf/planar_3dof.urdf
-->
<robot name="planar_3dof" xmlns:xacro="http://www.ros.org/wiki/xacro">

  <!-- Table III: a (m) of each link and the symmetric joint range (deg). -->
  <xacro:property name="link_length" value="2.0"/>
  <xacro:property name="joint_range_deg" value="60.0"/>
  <xacro:property name="link_radius" value="0.05"/>
  <xacro:property name="link_mass" value="2.0"/>

  <material name="planar_blue">
    <color rgba="0.2 0.4 0.8 1"/>
  </material>
  <material name="planar_grey">
    <color rgba="0.4 0.4 0.4 1"/>
  </material>

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <mass value="10.0"/>
      <inertia ixx="${10.0 * (0.3 ** 2 + 0.1 ** 2) / 12.0}" ixy="0" ixz="0"
               iyy="${10.0 * (0.3 ** 2 + 0.1 ** 2) / 12.0}" iyz="0"
               izz="${10.0 * (0.3 ** 2 + 0.3 ** 2) / 12.0}"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry>
        <box size="0.3 0.3 0.1"/>
      </geometry>
      <material name="planar_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry>
        <box size="0.3 0.3 0.1"/>
      </geometry>
    </collision>
  </link>

  <!-- One revolute joint about z (origin at the end of the previous link) and its link, a
       cylinder of link_length along x with the matching inertia. -->
  <xacro:macro name="planar_stage" params="i parent x">
    <joint name="joint_${i}" type="revolute">
      <parent link="${parent}"/>
      <child link="link_${i}"/>
      <origin xyz="${x} 0 0" rpy="0 0 0"/>
      <axis xyz="0 0 1"/>
      <limit lower="${-radians(joint_range_deg)}" upper="${radians(joint_range_deg)}"
             effort="100" velocity="1.0"/>
    </joint>
    <link name="link_${i}">
      <inertial>
        <origin xyz="${link_length / 2.0} 0 0" rpy="0 0 0"/>
        <mass value="${link_mass}"/>
        <inertia ixx="${link_mass * link_radius ** 2 / 2.0}" ixy="0" ixz="0"
                 iyy="${link_mass * (3.0 * link_radius ** 2 + link_length ** 2) / 12.0}"
                 iyz="0"
                 izz="${link_mass * (3.0 * link_radius ** 2 + link_length ** 2) / 12.0}"/>
      </inertial>
      <visual>
        <origin xyz="${link_length / 2.0} 0 0" rpy="0 ${pi / 2.0} 0"/>
        <geometry>
          <cylinder radius="${link_radius}" length="${link_length}"/>
        </geometry>
        <material name="planar_blue"/>
      </visual>
      <collision>
        <origin xyz="${link_length / 2.0} 0 0" rpy="0 ${pi / 2.0} 0"/>
        <geometry>
          <cylinder radius="${link_radius}" length="${link_length}"/>
        </geometry>
      </collision>
    </link>
  </xacro:macro>

  <xacro:planar_stage i="1" parent="base_link" x="0"/>
  <xacro:planar_stage i="2" parent="link_1" x="${link_length}"/>
  <xacro:planar_stage i="3" parent="link_2" x="${link_length}"/>

  <!-- End effector at the tip of link 3 (no geometry). -->
  <joint name="tool0_joint" type="fixed">
    <parent link="link_3"/>
    <child link="tool0"/>
    <origin xyz="${link_length} 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tool0"/>

  <!-- MuJoCo: keep the fixed tool0 frame as a body, keep the visual geoms. -->
  <mujoco>
    <compiler discardvisual="false" fusestatic="false"/>
  </mujoco>

</robot>
