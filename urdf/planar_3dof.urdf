<?xml version="1.0" encoding="utf-8"?>
<!-- GENERATED FILE - do not edit by hand.
     Expanded from planar_3dof.urdf.xacro (xacro arguments: defaults)
     by hydrolek_ik.description.compile_xacro. Regenerate with:
       hydrolek-ik urdf urdf/planar_3dof.urdf.xacro -o urdf/planar_3dof.urdf
-->
<robot name="planar_3dof">
  <material name="planar_blue">
    <color rgba="0.2 0.4 0.8 1"/>
  </material>
  <material name="planar_grey">
    <color rgba="0.4 0.4 0.4 1"/>
  </material>
  <link name="base_link">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 -0.05"/>
      <mass value="10.0"/>
      <inertia ixx="0.08333333333333333" ixy="0" ixz="0" iyy="0.08333333333333333" iyz="0" izz="0.15"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 -0.05"/>
      <geometry>
        <box size="0.3 0.3 0.1"/>
      </geometry>
      <material name="planar_grey"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 -0.05"/>
      <geometry>
        <box size="0.3 0.3 0.1"/>
      </geometry>
    </collision>
  </link>
  <joint name="joint_1" type="revolute">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="100" lower="-1.0471975511965976" upper="1.0471975511965976" velocity="1.0"/>
  </joint>
  <link name="link_1">
    <inertial>
      <origin rpy="0 0 0" xyz="1.0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.0025000000000000005" ixy="0" ixz="0" iyy="0.6679166666666667" iyz="0" izz="0.6679166666666667"/>
    </inertial>
    <visual>
      <origin rpy="0 1.5707963267948966 0" xyz="1.0 0 0"/>
      <geometry>
        <cylinder length="2.0" radius="0.05"/>
      </geometry>
      <material name="planar_blue"/>
    </visual>
    <collision>
      <origin rpy="0 1.5707963267948966 0" xyz="1.0 0 0"/>
      <geometry>
        <cylinder length="2.0" radius="0.05"/>
      </geometry>
    </collision>
  </link>
  <joint name="joint_2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin rpy="0 0 0" xyz="2.0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="100" lower="-1.0471975511965976" upper="1.0471975511965976" velocity="1.0"/>
  </joint>
  <link name="link_2">
    <inertial>
      <origin rpy="0 0 0" xyz="1.0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.0025000000000000005" ixy="0" ixz="0" iyy="0.6679166666666667" iyz="0" izz="0.6679166666666667"/>
    </inertial>
    <visual>
      <origin rpy="0 1.5707963267948966 0" xyz="1.0 0 0"/>
      <geometry>
        <cylinder length="2.0" radius="0.05"/>
      </geometry>
      <material name="planar_blue"/>
    </visual>
    <collision>
      <origin rpy="0 1.5707963267948966 0" xyz="1.0 0 0"/>
      <geometry>
        <cylinder length="2.0" radius="0.05"/>
      </geometry>
    </collision>
  </link>
  <joint name="joint_3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin rpy="0 0 0" xyz="2.0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="100" lower="-1.0471975511965976" upper="1.0471975511965976" velocity="1.0"/>
  </joint>
  <link name="link_3">
    <inertial>
      <origin rpy="0 0 0" xyz="1.0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.0025000000000000005" ixy="0" ixz="0" iyy="0.6679166666666667" iyz="0" izz="0.6679166666666667"/>
    </inertial>
    <visual>
      <origin rpy="0 1.5707963267948966 0" xyz="1.0 0 0"/>
      <geometry>
        <cylinder length="2.0" radius="0.05"/>
      </geometry>
      <material name="planar_blue"/>
    </visual>
    <collision>
      <origin rpy="0 1.5707963267948966 0" xyz="1.0 0 0"/>
      <geometry>
        <cylinder length="2.0" radius="0.05"/>
      </geometry>
    </collision>
  </link>
  <!-- End effector at the tip of link 3 (no geometry). -->
  <joint name="tool0_joint" type="fixed">
    <parent link="link_3"/>
    <child link="tool0"/>
    <origin rpy="0 0 0" xyz="2.0 0 0"/>
  </joint>
  <link name="tool0"/>
  <!-- MuJoCo: keep the fixed tool0 frame as a body, keep the visual geoms. -->
  <mujoco>
    <compiler discardvisual="false" fusestatic="false"/>
  </mujoco>
</robot>
