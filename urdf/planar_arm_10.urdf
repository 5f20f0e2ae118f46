<?xml version="1.0" encoding="utf-8"?>
<robot name="planar_arm_10">
  <link name="base">
    <visual>
      <geometry>
        <cylinder radius="0.02" length="0.01" />
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0" />
      <material name="base">
        <color rgba="0.3 0.3 0.3 1.0" />
      </material>
    </visual>
  </link>
  <link name="link_1">
    <inertial>
      <origin xyz="0.05 0.0 0.0" rpy="0.0 0.0 0.0" />
      <mass value="0.1" />
      <inertia ixx="5e-06" ixy="0.0" ixz="0.0" iyy="8.58333333333e-05" iyz="0.0" izz="8.58333333333e-05" />
    </inertial>
    <visual>
      <geometry>
        <cylinder radius="0.01" length="0.1" />
      </geometry>
      <origin xyz="0.05 0.0 0.0" rpy="-0.0 1.5707963267948966 0.0" />
      <material name="link">
        <color rgba="0.2 0.4 0.8 1.0" />
      </material>
    </visual>
    <collision>
      <geometry>
        <box size="0.1 0.02 0.02" />
      </geometry>
      <origin xyz="0.05 0.0 0.0" rpy="0.0 0.0 0.0" />
    </collision>
  </link>
  <link name="link_2">
    <inertial>
      <origin xyz="0.05 0.0 0.0" rpy="0.0 0.0 0.0" />
      <mass value="0.1" />
      <inertia ixx="5e-06" ixy="0.0" ixz="0.0" iyy="8.58333333333e-05" iyz="0.0" izz="8.58333333333e-05" />
    </inertial>
    <visual>
      <geometry>
        <cylinder radius="0.01" length="0.1" />
      </geometry>
      <origin xyz="0.05 0.0 0.0" rpy="-0.0 1.5707963267948966 0.0" />
      <material name="link">
        <color rgba="0.2 0.4 0.8 1.0" />
      </material>
    </visual>
    <collision>
      <geometry>
        <box size="0.1 0.02 0.02" />
      </geometry>
      <origin xyz="0.05 0.0 0.0" rpy="0.0 0.0 0.0" />
    </collision>
  </link>
  <link name="link_3">
    <inertial>
      <origin xyz="0.05 0.0 0.0" rpy="0.0 0.0 0.0" />
      <mass value="0.1" />
      <inertia ixx="5e-06" ixy="0.0" ixz="0.0" iyy="8.58333333333e-05" iyz="0.0" izz="8.58333333333e-05" />
    </inertial>
    <visual>
      <geometry>
        <cylinder radius="0.01" length="0.1" />
      </geometry>
      <origin xyz="0.05 0.0 0.0" rpy="-0.0 1.5707963267948966 0.0" />
      <material name="link">
        <color rgba="0.2 0.4 0.8 1.0" />
      </material>
    </visual>
    <collision>
      <geometry>
        <box size="0.1 0.02 0.02" />
      </geometry>
      <origin xyz="0.05 0.0 0.0" rpy="0.0 0.0 0.0" />
    </collision>
  </link>
  <link name="link_4">
    <inertial>
      <origin xyz="0.05 0.0 0.0" rpy="0.0 0.0 0.0" />
      <mass value="0.1" />
      <inertia ixx="5e-06" ixy="0.0" ixz="0.0" iyy="8.58333333333e-05" iyz="0.0" izz="8.58333333333e-05" />
    </inertial>
    <visual>
      <geometry>
        <cylinder radius="0.01" length="0.1" />
      </geometry>
      <origin xyz="0.05 0.0 0.0" rpy="-0.0 1.5707963267948966 0.0" />
      <material name="link">
        <color rgba="0.2 0.4 0.8 1.0" />
      </material>
    </visual>
    <collision>
      <geometry>
        <box size="0.1 0.02 0.02" />
      </geometry>
      <origin xyz="0.05 0.0 0.0" rpy="0.0 0.0 0.0" />
    </collision>
  </link>
  <link name="link_5">
    <inertial>
      <origin xyz="0.05 0.0 0.0" rpy="0.0 0.0 0.0" />
      <mass value="0.1" />
      <inertia ixx="5e-06" ixy="0.0" ixz="0.0" iyy="8.58333333333e-05" iyz="0.0" izz="8.58333333333e-05" />
    </inertial>
    <visual>
      <geometry>
        <cylinder radius="0.01" length="0.1" />
      </geometry>
      <origin xyz="0.05 0.0 0.0" rpy="-0.0 1.5707963267948966 0.0" />
      <material name="link">
        <color rgba="0.2 0.4 0.8 1.0" />
      </material>
    </visual>
    <collision>
      <geometry>
        <box size="0.1 0.02 0.02" />
      </geometry>
      <origin xyz="0.05 0.0 0.0" rpy="0.0 0.0 0.0" />
    </collision>
  </link>
  <link name="link_6">
    <inertial>
      <origin xyz="0.05 0.0 0.0" rpy="0.0 0.0 0.0" />
      <mass value="0.1" />
      <inertia ixx="5e-06" ixy="0.0" ixz="0.0" iyy="8.58333333333e-05" iyz="0.0" izz="8.58333333333e-05" />
    </inertial>
    <visual>
      <geometry>
        <cylinder radius="0.01" length="0.1" />
      </geometry>
      <origin xyz="0.05 0.0 0.0" rpy="-0.0 1.5707963267948966 0.0" />
      <material name="link">
        <color rgba="0.2 0.4 0.8 1.0" />
      </material>
    </visual>
    <collision>
      <geometry>
        <box size="0.1 0.02 0.02" />
      </geometry>
      <origin xyz="0.05 0.0 0.0" rpy="0.0 0.0 0.0" />
    </collision>
  </link>
  <link name="link_7">
    <inertial>
      <origin xyz="0.05 0.0 0.0" rpy="0.0 0.0 0.0" />
      <mass value="0.1" />
      <inertia ixx="5e-06" ixy="0.0" ixz="0.0" iyy="8.58333333333e-05" iyz="0.0" izz="8.58333333333e-05" />
    </inertial>
    <visual>
      <geometry>
        <cylinder radius="0.01" length="0.1" />
      </geometry>
      <origin xyz="0.05 0.0 0.0" rpy="-0.0 1.5707963267948966 0.0" />
      <material name="link">
        <color rgba="0.2 0.4 0.8 1.0" />
      </material>
    </visual>
    <collision>
      <geometry>
        <box size="0.1 0.02 0.02" />
      </geometry>
      <origin xyz="0.05 0.0 0.0" rpy="0.0 0.0 0.0" />
    </collision>
  </link>
  <link name="link_8">
    <inertial>
      <origin xyz="0.05 0.0 0.0" rpy="0.0 0.0 0.0" />
      <mass value="0.1" />
      <inertia ixx="5e-06" ixy="0.0" ixz="0.0" iyy="8.58333333333e-05" iyz="0.0" izz="8.58333333333e-05" />
    </inertial>
    <visual>
      <geometry>
        <cylinder radius="0.01" length="0.1" />
      </geometry>
      <origin xyz="0.05 0.0 0.0" rpy="-0.0 1.5707963267948966 0.0" />
      <material name="link">
        <color rgba="0.2 0.4 0.8 1.0" />
      </material>
    </visual>
    <collision>
      <geometry>
        <box size="0.1 0.02 0.02" />
      </geometry>
      <origin xyz="0.05 0.0 0.0" rpy="0.0 0.0 0.0" />
    </collision>
  </link>
  <link name="link_9">
    <inertial>
      <origin xyz="0.05 0.0 0.0" rpy="0.0 0.0 0.0" />
      <mass value="0.1" />
      <inertia ixx="5e-06" ixy="0.0" ixz="0.0" iyy="8.58333333333e-05" iyz="0.0" izz="8.58333333333e-05" />
    </inertial>
    <visual>
      <geometry>
        <cylinder radius="0.01" length="0.1" />
      </geometry>
      <origin xyz="0.05 0.0 0.0" rpy="-0.0 1.5707963267948966 0.0" />
      <material name="link">
        <color rgba="0.2 0.4 0.8 1.0" />
      </material>
    </visual>
    <collision>
      <geometry>
        <box size="0.1 0.02 0.02" />
      </geometry>
      <origin xyz="0.05 0.0 0.0" rpy="0.0 0.0 0.0" />
    </collision>
  </link>
  <link name="link_10">
    <inertial>
      <origin xyz="0.05 0.0 0.0" rpy="0.0 0.0 0.0" />
      <mass value="0.1" />
      <inertia ixx="5e-06" ixy="0.0" ixz="0.0" iyy="8.58333333333e-05" iyz="0.0" izz="8.58333333333e-05" />
    </inertial>
    <visual>
      <geometry>
        <cylinder radius="0.01" length="0.1" />
      </geometry>
      <origin xyz="0.05 0.0 0.0" rpy="-0.0 1.5707963267948966 0.0" />
      <material name="link">
        <color rgba="0.2 0.4 0.8 1.0" />
      </material>
    </visual>
    <collision>
      <geometry>
        <box size="0.1 0.02 0.02" />
      </geometry>
      <origin xyz="0.05 0.0 0.0" rpy="0.0 0.0 0.0" />
    </collision>
  </link>
  <link name="ee">
    <visual>
      <geometry>
        <sphere radius="0.015" />
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0" />
      <material name="ee">
        <color rgba="0.9 0.3 0.1 1.0" />
      </material>
    </visual>
  </link>
  <joint name="joint_1" type="revolute">
    <parent link="base" />
    <child link="link_1" />
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0" />
    <axis xyz="0.0 0.0 1.0" />
    <limit effort="10.0" velocity="10.0" lower="-3.141592653589793" upper="3.141592653589793" />
  </joint>
  <joint name="joint_2" type="revolute">
    <parent link="link_1" />
    <child link="link_2" />
    <origin xyz="0.1 0.0 0.0" rpy="0.0 0.0 0.0" />
    <axis xyz="0.0 0.0 1.0" />
    <limit effort="10.0" velocity="10.0" lower="-3.141592653589793" upper="3.141592653589793" />
  </joint>
  <joint name="joint_3" type="revolute">
    <parent link="link_2" />
    <child link="link_3" />
    <origin xyz="0.1 0.0 0.0" rpy="0.0 0.0 0.0" />
    <axis xyz="0.0 0.0 1.0" />
    <limit effort="10.0" velocity="10.0" lower="-3.141592653589793" upper="3.141592653589793" />
  </joint>
  <joint name="joint_4" type="revolute">
    <parent link="link_3" />
    <child link="link_4" />
    <origin xyz="0.1 0.0 0.0" rpy="0.0 0.0 0.0" />
    <axis xyz="0.0 0.0 1.0" />
    <limit effort="10.0" velocity="10.0" lower="-3.141592653589793" upper="3.141592653589793" />
  </joint>
  <joint name="joint_5" type="revolute">
    <parent link="link_4" />
    <child link="link_5" />
    <origin xyz="0.1 0.0 0.0" rpy="0.0 0.0 0.0" />
    <axis xyz="0.0 0.0 1.0" />
    <limit effort="10.0" velocity="10.0" lower="-3.141592653589793" upper="3.141592653589793" />
  </joint>
  <joint name="joint_6" type="revolute">
    <parent link="link_5" />
    <child link="link_6" />
    <origin xyz="0.1 0.0 0.0" rpy="0.0 0.0 0.0" />
    <axis xyz="0.0 0.0 1.0" />
    <limit effort="10.0" velocity="10.0" lower="-3.141592653589793" upper="3.141592653589793" />
  </joint>
  <joint name="joint_7" type="revolute">
    <parent link="link_6" />
    <child link="link_7" />
    <origin xyz="0.1 0.0 0.0" rpy="0.0 0.0 0.0" />
    <axis xyz="0.0 0.0 1.0" />
    <limit effort="10.0" velocity="10.0" lower="-3.141592653589793" upper="3.141592653589793" />
  </joint>
  <joint name="joint_8" type="revolute">
    <parent link="link_7" />
    <child link="link_8" />
    <origin xyz="0.1 0.0 0.0" rpy="0.0 0.0 0.0" />
    <axis xyz="0.0 0.0 1.0" />
    <limit effort="10.0" velocity="10.0" lower="-3.141592653589793" upper="3.141592653589793" />
  </joint>
  <joint name="joint_9" type="revolute">
    <parent link="link_8" />
    <child link="link_9" />
    <origin xyz="0.1 0.0 0.0" rpy="0.0 0.0 0.0" />
    <axis xyz="0.0 0.0 1.0" />
    <limit effort="10.0" velocity="10.0" lower="-3.141592653589793" upper="3.141592653589793" />
  </joint>
  <joint name="joint_10" type="revolute">
    <parent link="link_9" />
    <child link="link_10" />
    <origin xyz="0.1 0.0 0.0" rpy="0.0 0.0 0.0" />
    <axis xyz="0.0 0.0 1.0" />
    <limit effort="10.0" velocity="10.0" lower="-3.141592653589793" upper="3.141592653589793" />
  </joint>
  <joint name="ee_joint" type="fixed">
    <parent link="link_10" />
    <child link="ee" />
    <origin xyz="0.1 0.0 0.0" rpy="0.0 0.0 0.0" />
  </joint>
</robot>
