<?xml version="1.0" encoding="utf-8"?>
<!-- A 6-DOF spatial arm for the via-point task in 3-D (README "Your own robot").
     Joint axes z, y, y, z (continuous), y, x; a fixed tool frame `tool` 0.125 m beyond the
     flange, turned 45 degrees about z; a two-finger gripper (prismatic joints) branching off
     the flange. Stretched out (all joints 0) the arm points straight up: the tool is at
     z = 0.25 + 0.125 + 0.5 + 0.375 + 0.0625 + 0.0625 + 0.125 = 1.5 m. Lengths are exact in
     float32 (pytorch-kinematics parses origins in float32). -->
<robot name="spatial_arm_6">
  <link name="base_link">
    <visual>
      <geometry><cylinder radius="0.1" length="0.25"/></geometry>
      <origin xyz="0 0 0.125" rpy="0 0 0"/>
    </visual>
  </link>
  <link name="link_1">
    <visual>
      <geometry><cylinder radius="0.06" length="0.125"/></geometry>
      <origin xyz="0 0 0.0625" rpy="0 0 0"/>
    </visual>
  </link>
  <link name="link_2">
    <inertial>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.04" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.004"/>
    </inertial>
    <visual>
      <geometry><cylinder radius="0.05" length="0.5"/></geometry>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
    </visual>
  </link>
  <link name="link_3">
    <visual>
      <geometry><cylinder radius="0.04" length="0.375"/></geometry>
      <origin xyz="0 0 0.1875" rpy="0 0 0"/>
    </visual>
  </link>
  <link name="link_4"/>
  <link name="link_5"/>
  <link name="flange"/>
  <link name="tool">
    <visual>
      <geometry><sphere radius="0.02"/></geometry>
    </visual>
  </link>
  <link name="finger_left"/>
  <link name="finger_right"/>
  <joint name="joint_1" type="revolute">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0 0 0.25" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="50" velocity="2"/>
  </joint>
  <joint name="joint_2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0 0 0.125" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.8" upper="1.8" effort="50" velocity="2"/>
  </joint>
  <joint name="joint_3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0 0 0.5" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="30" velocity="2"/>
  </joint>
  <joint name="joint_4" type="continuous">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0 0 0.375" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="10" velocity="3"/>
  </joint>
  <joint name="joint_5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0 0 0.0625" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="10" velocity="3"/>
  </joint>
  <joint name="joint_6" type="revolute">
    <parent link="link_5"/>
    <child link="flange"/>
    <origin xyz="0 0 0.0625" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.9" upper="2.9" effort="10" velocity="3"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="flange"/>
    <child link="tool"/>
    <origin xyz="0 0 0.125" rpy="0 0 0.7853981633974483"/>
  </joint>
  <joint name="finger_left_joint" type="prismatic">
    <parent link="flange"/>
    <child link="finger_left"/>
    <origin xyz="0 0.015625 0.0625" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.2"/>
  </joint>
  <joint name="finger_right_joint" type="prismatic">
    <parent link="flange"/>
    <child link="finger_right"/>
    <origin xyz="0 -0.015625 0.0625" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.2"/>
  </joint>
</robot>
