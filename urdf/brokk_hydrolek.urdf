<?xml version="1.0" encoding="utf-8"?>
<!-- GENERATED FILE - do not edit by hand.
     Expanded from brokk_hydrolek.urdf.xacro (xacro arguments: defaults)
     by hydrolek_ik.description.compile_xacro. Regenerate with:
       hydrolek-ik urdf urdf/brokk_hydrolek.urdf.xacro -o urdf/brokk_hydrolek.urdf
-->
<robot name="brokk_hydrolek">
  <material name="brokk_red">
    <color rgba="0.80 0.10 0.10 1"/>
  </material>
  <material name="track_black">
    <color rgba="0.08 0.08 0.08 1"/>
  </material>
  <link name="base_link">
    <!-- Inertia of a solid box of the overall chassis envelope. -->
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0.40"/>
      <mass value="380.0"/>
      <inertia ixx="44.916000000000004" ixy="0" ixz="0" iyy="87.71666666666665" iyz="0" izz="81.33266666666665"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0.30000000000000004 0.15"/>
      <geometry>
        <box size="1.4 0.18 0.3"/>
      </geometry>
      <material name="track_black"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0.30000000000000004 0.15"/>
      <geometry>
        <box size="1.4 0.18 0.3"/>
      </geometry>
    </collision>
    <visual>
      <origin rpy="0 0 0" xyz="0 -0.30000000000000004 0.15"/>
      <geometry>
        <box size="1.4 0.18 0.3"/>
      </geometry>
      <material name="track_black"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 -0.30000000000000004 0.15"/>
      <geometry>
        <box size="1.4 0.18 0.3"/>
      </geometry>
    </collision>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0.40"/>
      <geometry>
        <box size="1.10 0.42 0.30"/>
      </geometry>
      <material name="brokk_red"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0.40"/>
      <geometry>
        <box size="1.10 0.42 0.30"/>
      </geometry>
    </collision>
    <visual>
      <origin rpy="0 0 0" xyz="-0.15 0 0.725"/>
      <geometry>
        <box size="0.50 0.50 0.35"/>
      </geometry>
      <material name="brokk_red"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="-0.15 0 0.725"/>
      <geometry>
        <box size="0.50 0.50 0.35"/>
      </geometry>
    </collision>
    <visual>
      <origin rpy="0 0 0" xyz="0.55 0.25 0.645"/>
      <geometry>
        <box size="0.16 0.16 0.19"/>
      </geometry>
      <material name="brokk_red"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0.55 0.25 0.645"/>
      <geometry>
        <box size="0.16 0.16 0.19"/>
      </geometry>
    </collision>
    <visual>
      <origin rpy="0 0 0" xyz="0.55 -0.25 0.645"/>
      <geometry>
        <box size="0.16 0.16 0.19"/>
      </geometry>
      <material name="brokk_red"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0.55 -0.25 0.645"/>
      <geometry>
        <box size="0.16 0.16 0.19"/>
      </geometry>
    </collision>
  </link>
  <joint name="left_mount_joint" type="fixed">
    <parent link="base_link"/>
    <child link="left_base"/>
    <origin rpy="0 0 0" xyz="0.55 0.25 0.80"/>
  </joint>
  <!-- DH frame 0: z is the azimuth (joint 1) axis. A mounting plate just below it. -->
  <link name="left_base">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 -0.03"/>
      <mass value="4.0"/>
      <inertia ixx="0.009300000000000001" ixy="0" ixz="0" iyy="0.009300000000000001" iyz="0" izz="0.0162"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 -0.03"/>
      <geometry>
        <cylinder length="0.06" radius="0.09"/>
      </geometry>
      <material name="hydrolek_grey">
        <color rgba="0.3 0.3 0.3 1"/>
      </material>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 -0.03"/>
      <geometry>
        <cylinder length="0.06" radius="0.09"/>
      </geometry>
    </collision>
  </link>
  <joint name="left_joint_1" type="revolute">
    <parent link="left_base"/>
    <child link="left_link_1"/>
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="900" lower="-0.47246062851486503" upper="0.7086036763096978" velocity="0.8"/>
    <dynamics damping="20.0" friction="0.0"/>
  </joint>
  <link name="left_link_1">
    <inertial>
      <origin rpy="0 1.5707963267948966 0.0" xyz="0.035 0.0 0.0"/>
      <mass value="3.0"/>
      <inertia ixx="0.003925" ixy="0" ixz="0" iyy="0.003925" iyz="0" izz="0.005399999999999999"/>
    </inertial>
    <visual>
      <origin rpy="0 1.5707963267948966 0.0" xyz="0.035 0.0 0.0"/>
      <geometry>
        <cylinder length="0.07" radius="0.06"/>
      </geometry>
      <material name="hydrolek_yellow">
        <color rgba="0.95 0.65 0.05 1"/>
      </material>
    </visual>
    <collision>
      <origin rpy="0 1.5707963267948966 0.0" xyz="0.035 0.0 0.0"/>
      <geometry>
        <cylinder length="0.07" radius="0.06"/>
      </geometry>
    </collision>
  </link>
  <joint name="left_joint_2" type="revolute">
    <parent link="left_link_1"/>
    <child link="left_link_2"/>
    <origin rpy="1.5707963267948966 0 0.0" xyz="0.07 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit effort="1200" lower="-0.18011797880581482" upper="1.145634121009078" velocity="0.8"/>
    <dynamics damping="20.0" friction="0.0"/>
  </joint>
  <link name="left_link_2">
    <inertial>
      <origin rpy="0 1.5707963267948966 0.0" xyz="0.2617 0.0 0.0"/>
      <mass value="4.0"/>
      <inertia ixx="0.09381585333333332" ixy="0" ixz="0" iyy="0.09381585333333332" iyz="0" izz="0.005000000000000001"/>
    </inertial>
    <visual>
      <origin rpy="0 1.5707963267948966 0.0" xyz="0.2617 0.0 0.0"/>
      <geometry>
        <cylinder length="0.5234" radius="0.05"/>
      </geometry>
      <material name="hydrolek_yellow">
        <color rgba="0.95 0.65 0.05 1"/>
      </material>
    </visual>
    <collision>
      <origin rpy="0 1.5707963267948966 0.0" xyz="0.2617 0.0 0.0"/>
      <geometry>
        <cylinder length="0.5234" radius="0.05"/>
      </geometry>
    </collision>
  </link>
  <joint name="left_joint_3" type="revolute">
    <parent link="left_link_2"/>
    <child link="left_link_3"/>
    <origin rpy="0.0 0 0.0" xyz="0.5234 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit effort="800" lower="-0.7332128187628179" upper="0.3740240587023848" velocity="0.8"/>
    <dynamics damping="20.0" friction="0.0"/>
  </joint>
  <link name="left_link_3">
    <inertial>
      <origin rpy="0 1.5707963267948966 0.0" xyz="0.0825 0.0 0.0"/>
      <mass value="2.5"/>
      <inertia ixx="0.0069375" ixy="0" ixz="0" iyy="0.0069375" iyz="0" izz="0.0025312499999999996"/>
    </inertial>
    <visual>
      <origin rpy="0 1.5707963267948966 0.0" xyz="0.0825 0.0 0.0"/>
      <geometry>
        <cylinder length="0.165" radius="0.045"/>
      </geometry>
      <material name="hydrolek_yellow">
        <color rgba="0.95 0.65 0.05 1"/>
      </material>
    </visual>
    <collision>
      <origin rpy="0 1.5707963267948966 0.0" xyz="0.0825 0.0 0.0"/>
      <geometry>
        <cylinder length="0.165" radius="0.045"/>
      </geometry>
    </collision>
  </link>
  <joint name="left_joint_4" type="revolute">
    <parent link="left_link_3"/>
    <child link="left_link_4"/>
    <origin rpy="-1.5707963267948966 0 0.0" xyz="0.165 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit effort="300" lower="-1.1159635237251744" upper="2.0066050410178806" velocity="1.2"/>
    <dynamics damping="20.0" friction="0.0"/>
  </joint>
  <link name="left_link_4">
    <inertial>
      <origin rpy="0 2.9349167227526176 0.0" xyz="0.022225 0.0 -0.106"/>
      <mass value="2.0"/>
      <inertia ixx="0.00861996708333333" ixy="0" ixz="0" iyy="0.00861996708333333" iyz="0" izz="0.0016"/>
    </inertial>
    <visual>
      <origin rpy="0 2.9349167227526176 0.0" xyz="0.022225 0.0 -0.106"/>
      <geometry>
        <cylinder length="0.21660979317657822" radius="0.04"/>
      </geometry>
      <material name="hydrolek_yellow">
        <color rgba="0.95 0.65 0.05 1"/>
      </material>
    </visual>
    <collision>
      <origin rpy="0 2.9349167227526176 0.0" xyz="0.022225 0.0 -0.106"/>
      <geometry>
        <cylinder length="0.21660979317657822" radius="0.04"/>
      </geometry>
    </collision>
  </link>
  <joint name="left_joint_5" type="revolute">
    <parent link="left_link_4"/>
    <child link="left_link_5"/>
    <origin rpy="1.5707963267948966 0 0.0" xyz="0.04445 0.0 -0.212"/>
    <axis xyz="0 0 1"/>
    <limit effort="300" lower="-1.4227924062257773" upper="-0.07260569688296412" velocity="1.2"/>
    <dynamics damping="20.0" friction="0.0"/>
  </joint>
  <link name="left_link_5">
    <inertial>
      <origin rpy="0 1.5707963267948966 -1.5707963267948966" xyz="0.0 -0.092 0.0"/>
      <mass value="1.5"/>
      <inertia ixx="0.004691374999999999" ixy="0" ixz="0" iyy="0.004691374999999999" iyz="0" izz="0.0009187500000000002"/>
    </inertial>
    <visual>
      <origin rpy="0 1.5707963267948966 -1.5707963267948966" xyz="0.0 -0.092 0.0"/>
      <geometry>
        <cylinder length="0.184" radius="0.035"/>
      </geometry>
      <material name="hydrolek_yellow">
        <color rgba="0.95 0.65 0.05 1"/>
      </material>
    </visual>
    <collision>
      <origin rpy="0 1.5707963267948966 -1.5707963267948966" xyz="0.0 -0.092 0.0"/>
      <geometry>
        <cylinder length="0.184" radius="0.035"/>
      </geometry>
    </collision>
  </link>
  <joint name="left_joint_6" type="revolute">
    <parent link="left_link_5"/>
    <child link="left_link_6"/>
    <origin rpy="-1.5707963267948966 0 -1.5707963267948966" xyz="0.0 -0.184 0.0"/>
    <axis xyz="0 0 1"/>
    <limit effort="150" lower="-4.537856055185257" upper="4.537856055185257" velocity="1.5"/>
    <dynamics damping="20.0" friction="0.0"/>
  </joint>
  <link name="left_link_6">
    <inertial>
      <origin rpy="0 0.0 0.0" xyz="0.0 0.0 0.1424"/>
      <mass value="1.2"/>
      <inertia ixx="0.008381103999999999" ixy="0" ixz="0" iyy="0.008381103999999999" iyz="0" izz="0.0005399999999999999"/>
    </inertial>
    <visual>
      <origin rpy="0 0.0 0.0" xyz="0.0 0.0 0.1424"/>
      <geometry>
        <cylinder length="0.2848" radius="0.03"/>
      </geometry>
      <material name="hydrolek_yellow">
        <color rgba="0.95 0.65 0.05 1"/>
      </material>
    </visual>
    <collision>
      <origin rpy="0 0.0 0.0" xyz="0.0 0.0 0.1424"/>
      <geometry>
        <cylinder length="0.2848" radius="0.03"/>
      </geometry>
    </collision>
  </link>
  <!-- DH frame 6 (row 6 applied to link_6). -->
  <joint name="left_flange_joint" type="fixed">
    <parent link="left_link_6"/>
    <child link="left_flange"/>
    <origin rpy="0.0 0 -1.5707963267948966" xyz="0.0 0.0 0.2848"/>
  </joint>
  <link name="left_flange"/>
  <!-- ROS-Industrial tool0: identical to the flange, no geometry. -->
  <joint name="left_tool0_joint" type="fixed">
    <parent link="left_flange"/>
    <child link="left_tool0"/>
    <origin rpy="0 0 0" xyz="0 0 0"/>
  </joint>
  <link name="left_tool0"/>
  <!-- Gripper (7th function): a palm on the flange and two fingers sliding along flange y. -->
  <joint name="left_gripper_mount_joint" type="fixed">
    <parent link="left_flange"/>
    <child link="left_gripper_body"/>
    <origin rpy="0 0 0" xyz="0 0 0"/>
  </joint>
  <link name="left_gripper_body">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0.03"/>
      <mass value="1.0"/>
      <inertia ixx="0.0014999999999999998" ixy="0" ixz="0" iyy="0.0008333333333333334" iyz="0" izz="0.0017333333333333333"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0.03"/>
      <geometry>
        <box size="0.08 0.12 0.06"/>
      </geometry>
      <material name="hydrolek_grey">
        <color rgba="0.3 0.3 0.3 1"/>
      </material>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0.03"/>
      <geometry>
        <box size="0.08 0.12 0.06"/>
      </geometry>
    </collision>
  </link>
  <!-- Finger stroke (m): 0 = closed, 0.03 = fully open. Force in N,
         speed in m/s. -->
  <joint name="left_gripper_joint" type="prismatic">
    <parent link="left_gripper_body"/>
    <child link="left_finger_1"/>
    <origin rpy="0 0 0" xyz="0 0 0.06"/>
    <axis xyz="0 1 0"/>
    <limit effort="400" lower="0.0" upper="0.03" velocity="0.05"/>
  </joint>
  <joint name="left_gripper_mimic_joint" type="prismatic">
    <parent link="left_gripper_body"/>
    <child link="left_finger_2"/>
    <origin rpy="0 0 0" xyz="0 0 0.06"/>
    <axis xyz="0 1 0"/>
    <limit effort="400" lower="-0.03" upper="0.0" velocity="0.05"/>
    <mimic joint="left_gripper_joint" multiplier="-1" offset="0"/>
  </joint>
  <link name="left_finger_1">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0.005 0.03"/>
      <mass value="0.1"/>
      <inertia ixx="3.0833333333333335e-05" ixy="0" ixz="0" iyy="3.3333333333333335e-05" iyz="0" izz="4.166666666666667e-06"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0.005 0.03"/>
      <geometry>
        <box size="0.02 0.01 0.06"/>
      </geometry>
      <material name="hydrolek_grey">
        <color rgba="0.3 0.3 0.3 1"/>
      </material>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0.005 0.03"/>
      <geometry>
        <box size="0.02 0.01 0.06"/>
      </geometry>
    </collision>
  </link>
  <link name="left_finger_2">
    <inertial>
      <origin rpy="0 0 0" xyz="0 -0.005 0.03"/>
      <mass value="0.1"/>
      <inertia ixx="3.0833333333333335e-05" ixy="0" ixz="0" iyy="3.3333333333333335e-05" iyz="0" izz="4.166666666666667e-06"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 -0.005 0.03"/>
      <geometry>
        <box size="0.02 0.01 0.06"/>
      </geometry>
      <material name="hydrolek_grey">
        <color rgba="0.3 0.3 0.3 1"/>
      </material>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 -0.005 0.03"/>
      <geometry>
        <box size="0.02 0.01 0.06"/>
      </geometry>
    </collision>
  </link>
  <!-- Tool centre point between the finger tips, sibling of tool0. -->
  <joint name="left_tcp_joint" type="fixed">
    <parent link="left_flange"/>
    <child link="left_tcp"/>
    <origin rpy="0 0 0" xyz="0 0 0.12"/>
  </joint>
  <link name="left_tcp"/>
  <joint name="right_mount_joint" type="fixed">
    <parent link="base_link"/>
    <child link="right_base"/>
    <origin rpy="0 0 0" xyz="0.55 -0.25 0.80"/>
  </joint>
  <!-- DH frame 0: z is the azimuth (joint 1) axis. A mounting plate just below it. -->
  <link name="right_base">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 -0.03"/>
      <mass value="4.0"/>
      <inertia ixx="0.009300000000000001" ixy="0" ixz="0" iyy="0.009300000000000001" iyz="0" izz="0.0162"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 -0.03"/>
      <geometry>
        <cylinder length="0.06" radius="0.09"/>
      </geometry>
      <material name="hydrolek_grey">
        <color rgba="0.3 0.3 0.3 1"/>
      </material>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 -0.03"/>
      <geometry>
        <cylinder length="0.06" radius="0.09"/>
      </geometry>
    </collision>
  </link>
  <joint name="right_joint_1" type="revolute">
    <parent link="right_base"/>
    <child link="right_link_1"/>
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="900" lower="-0.47246062851486503" upper="0.7086036763096978" velocity="0.8"/>
    <dynamics damping="20.0" friction="0.0"/>
  </joint>
  <link name="right_link_1">
    <inertial>
      <origin rpy="0 1.5707963267948966 0.0" xyz="0.035 0.0 0.0"/>
      <mass value="3.0"/>
      <inertia ixx="0.003925" ixy="0" ixz="0" iyy="0.003925" iyz="0" izz="0.005399999999999999"/>
    </inertial>
    <visual>
      <origin rpy="0 1.5707963267948966 0.0" xyz="0.035 0.0 0.0"/>
      <geometry>
        <cylinder length="0.07" radius="0.06"/>
      </geometry>
      <material name="hydrolek_yellow">
        <color rgba="0.95 0.65 0.05 1"/>
      </material>
    </visual>
    <collision>
      <origin rpy="0 1.5707963267948966 0.0" xyz="0.035 0.0 0.0"/>
      <geometry>
        <cylinder length="0.07" radius="0.06"/>
      </geometry>
    </collision>
  </link>
  <joint name="right_joint_2" type="revolute">
    <parent link="right_link_1"/>
    <child link="right_link_2"/>
    <origin rpy="1.5707963267948966 0 0.0" xyz="0.07 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit effort="1200" lower="-0.18011797880581482" upper="1.145634121009078" velocity="0.8"/>
    <dynamics damping="20.0" friction="0.0"/>
  </joint>
  <link name="right_link_2">
    <inertial>
      <origin rpy="0 1.5707963267948966 0.0" xyz="0.2617 0.0 0.0"/>
      <mass value="4.0"/>
      <inertia ixx="0.09381585333333332" ixy="0" ixz="0" iyy="0.09381585333333332" iyz="0" izz="0.005000000000000001"/>
    </inertial>
    <visual>
      <origin rpy="0 1.5707963267948966 0.0" xyz="0.2617 0.0 0.0"/>
      <geometry>
        <cylinder length="0.5234" radius="0.05"/>
      </geometry>
      <material name="hydrolek_yellow">
        <color rgba="0.95 0.65 0.05 1"/>
      </material>
    </visual>
    <collision>
      <origin rpy="0 1.5707963267948966 0.0" xyz="0.2617 0.0 0.0"/>
      <geometry>
        <cylinder length="0.5234" radius="0.05"/>
      </geometry>
    </collision>
  </link>
  <joint name="right_joint_3" type="revolute">
    <parent link="right_link_2"/>
    <child link="right_link_3"/>
    <origin rpy="0.0 0 0.0" xyz="0.5234 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit effort="800" lower="-0.7332128187628179" upper="0.3740240587023848" velocity="0.8"/>
    <dynamics damping="20.0" friction="0.0"/>
  </joint>
  <link name="right_link_3">
    <inertial>
      <origin rpy="0 1.5707963267948966 0.0" xyz="0.0825 0.0 0.0"/>
      <mass value="2.5"/>
      <inertia ixx="0.0069375" ixy="0" ixz="0" iyy="0.0069375" iyz="0" izz="0.0025312499999999996"/>
    </inertial>
    <visual>
      <origin rpy="0 1.5707963267948966 0.0" xyz="0.0825 0.0 0.0"/>
      <geometry>
        <cylinder length="0.165" radius="0.045"/>
      </geometry>
      <material name="hydrolek_yellow">
        <color rgba="0.95 0.65 0.05 1"/>
      </material>
    </visual>
    <collision>
      <origin rpy="0 1.5707963267948966 0.0" xyz="0.0825 0.0 0.0"/>
      <geometry>
        <cylinder length="0.165" radius="0.045"/>
      </geometry>
    </collision>
  </link>
  <joint name="right_joint_4" type="revolute">
    <parent link="right_link_3"/>
    <child link="right_link_4"/>
    <origin rpy="-1.5707963267948966 0 0.0" xyz="0.165 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit effort="300" lower="-1.1159635237251744" upper="2.0066050410178806" velocity="1.2"/>
    <dynamics damping="20.0" friction="0.0"/>
  </joint>
  <link name="right_link_4">
    <inertial>
      <origin rpy="0 2.9349167227526176 0.0" xyz="0.022225 0.0 -0.106"/>
      <mass value="2.0"/>
      <inertia ixx="0.00861996708333333" ixy="0" ixz="0" iyy="0.00861996708333333" iyz="0" izz="0.0016"/>
    </inertial>
    <visual>
      <origin rpy="0 2.9349167227526176 0.0" xyz="0.022225 0.0 -0.106"/>
      <geometry>
        <cylinder length="0.21660979317657822" radius="0.04"/>
      </geometry>
      <material name="hydrolek_yellow">
        <color rgba="0.95 0.65 0.05 1"/>
      </material>
    </visual>
    <collision>
      <origin rpy="0 2.9349167227526176 0.0" xyz="0.022225 0.0 -0.106"/>
      <geometry>
        <cylinder length="0.21660979317657822" radius="0.04"/>
      </geometry>
    </collision>
  </link>
  <joint name="right_joint_5" type="revolute">
    <parent link="right_link_4"/>
    <child link="right_link_5"/>
    <origin rpy="1.5707963267948966 0 0.0" xyz="0.04445 0.0 -0.212"/>
    <axis xyz="0 0 1"/>
    <limit effort="300" lower="-1.4227924062257773" upper="-0.07260569688296412" velocity="1.2"/>
    <dynamics damping="20.0" friction="0.0"/>
  </joint>
  <link name="right_link_5">
    <inertial>
      <origin rpy="0 1.5707963267948966 -1.5707963267948966" xyz="0.0 -0.092 0.0"/>
      <mass value="1.5"/>
      <inertia ixx="0.004691374999999999" ixy="0" ixz="0" iyy="0.004691374999999999" iyz="0" izz="0.0009187500000000002"/>
    </inertial>
    <visual>
      <origin rpy="0 1.5707963267948966 -1.5707963267948966" xyz="0.0 -0.092 0.0"/>
      <geometry>
        <cylinder length="0.184" radius="0.035"/>
      </geometry>
      <material name="hydrolek_yellow">
        <color rgba="0.95 0.65 0.05 1"/>
      </material>
    </visual>
    <collision>
      <origin rpy="0 1.5707963267948966 -1.5707963267948966" xyz="0.0 -0.092 0.0"/>
      <geometry>
        <cylinder length="0.184" radius="0.035"/>
      </geometry>
    </collision>
  </link>
  <joint name="right_joint_6" type="revolute">
    <parent link="right_link_5"/>
    <child link="right_link_6"/>
    <origin rpy="-1.5707963267948966 0 -1.5707963267948966" xyz="0.0 -0.184 0.0"/>
    <axis xyz="0 0 1"/>
    <limit effort="150" lower="-4.537856055185257" upper="4.537856055185257" velocity="1.5"/>
    <dynamics damping="20.0" friction="0.0"/>
  </joint>
  <link name="right_link_6">
    <inertial>
      <origin rpy="0 0.0 0.0" xyz="0.0 0.0 0.1424"/>
      <mass value="1.2"/>
      <inertia ixx="0.008381103999999999" ixy="0" ixz="0" iyy="0.008381103999999999" iyz="0" izz="0.0005399999999999999"/>
    </inertial>
    <visual>
      <origin rpy="0 0.0 0.0" xyz="0.0 0.0 0.1424"/>
      <geometry>
        <cylinder length="0.2848" radius="0.03"/>
      </geometry>
      <material name="hydrolek_yellow">
        <color rgba="0.95 0.65 0.05 1"/>
      </material>
    </visual>
    <collision>
      <origin rpy="0 0.0 0.0" xyz="0.0 0.0 0.1424"/>
      <geometry>
        <cylinder length="0.2848" radius="0.03"/>
      </geometry>
    </collision>
  </link>
  <!-- DH frame 6 (row 6 applied to link_6). -->
  <joint name="right_flange_joint" type="fixed">
    <parent link="right_link_6"/>
    <child link="right_flange"/>
    <origin rpy="0.0 0 -1.5707963267948966" xyz="0.0 0.0 0.2848"/>
  </joint>
  <link name="right_flange"/>
  <!-- ROS-Industrial tool0: identical to the flange, no geometry. -->
  <joint name="right_tool0_joint" type="fixed">
    <parent link="right_flange"/>
    <child link="right_tool0"/>
    <origin rpy="0 0 0" xyz="0 0 0"/>
  </joint>
  <link name="right_tool0"/>
  <!-- Gripper (7th function): a palm on the flange and two fingers sliding along flange y. -->
  <joint name="right_gripper_mount_joint" type="fixed">
    <parent link="right_flange"/>
    <child link="right_gripper_body"/>
    <origin rpy="0 0 0" xyz="0 0 0"/>
  </joint>
  <link name="right_gripper_body">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0.03"/>
      <mass value="1.0"/>
      <inertia ixx="0.0014999999999999998" ixy="0" ixz="0" iyy="0.0008333333333333334" iyz="0" izz="0.0017333333333333333"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0.03"/>
      <geometry>
        <box size="0.08 0.12 0.06"/>
      </geometry>
      <material name="hydrolek_grey">
        <color rgba="0.3 0.3 0.3 1"/>
      </material>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0.03"/>
      <geometry>
        <box size="0.08 0.12 0.06"/>
      </geometry>
    </collision>
  </link>
  <!-- Finger stroke (m): 0 = closed, 0.03 = fully open. Force in N,
         speed in m/s. -->
  <joint name="right_gripper_joint" type="prismatic">
    <parent link="right_gripper_body"/>
    <child link="right_finger_1"/>
    <origin rpy="0 0 0" xyz="0 0 0.06"/>
    <axis xyz="0 1 0"/>
    <limit effort="400" lower="0.0" upper="0.03" velocity="0.05"/>
  </joint>
  <joint name="right_gripper_mimic_joint" type="prismatic">
    <parent link="right_gripper_body"/>
    <child link="right_finger_2"/>
    <origin rpy="0 0 0" xyz="0 0 0.06"/>
    <axis xyz="0 1 0"/>
    <limit effort="400" lower="-0.03" upper="0.0" velocity="0.05"/>
    <mimic joint="right_gripper_joint" multiplier="-1" offset="0"/>
  </joint>
  <link name="right_finger_1">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0.005 0.03"/>
      <mass value="0.1"/>
      <inertia ixx="3.0833333333333335e-05" ixy="0" ixz="0" iyy="3.3333333333333335e-05" iyz="0" izz="4.166666666666667e-06"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0.005 0.03"/>
      <geometry>
        <box size="0.02 0.01 0.06"/>
      </geometry>
      <material name="hydrolek_grey">
        <color rgba="0.3 0.3 0.3 1"/>
      </material>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0.005 0.03"/>
      <geometry>
        <box size="0.02 0.01 0.06"/>
      </geometry>
    </collision>
  </link>
  <link name="right_finger_2">
    <inertial>
      <origin rpy="0 0 0" xyz="0 -0.005 0.03"/>
      <mass value="0.1"/>
      <inertia ixx="3.0833333333333335e-05" ixy="0" ixz="0" iyy="3.3333333333333335e-05" iyz="0" izz="4.166666666666667e-06"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 -0.005 0.03"/>
      <geometry>
        <box size="0.02 0.01 0.06"/>
      </geometry>
      <material name="hydrolek_grey">
        <color rgba="0.3 0.3 0.3 1"/>
      </material>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 -0.005 0.03"/>
      <geometry>
        <box size="0.02 0.01 0.06"/>
      </geometry>
    </collision>
  </link>
  <!-- Tool centre point between the finger tips, sibling of tool0. -->
  <joint name="right_tcp_joint" type="fixed">
    <parent link="right_flange"/>
    <child link="right_tcp"/>
    <origin rpy="0 0 0" xyz="0 0 0.12"/>
  </joint>
  <link name="right_tcp"/>
  <!-- MuJoCo: keep the fixed frames (flange, tool0, tcp) as bodies, keep the visual geoms. -->
  <mujoco>
    <compiler discardvisual="false" fusestatic="false"/>
  </mujoco>
</robot>
