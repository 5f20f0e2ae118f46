<?xml version="1.0" encoding="utf-8"?>
<robot name="planar_arm_2">
  <link name="base">
    <visual>
      <geometry>
        <cylinder radius="0.1" length="0.05" />
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0" />
      <material name="base">
        <color rgba="0.3 0.3 0.3 1.0" />
      </material>
    </visual>
  </link>
  <link name="link_1">
    <inertial>
      <origin xyz="0.25 0.0 0.0" rpy="0.0 0.0 0.0" />
      <mass value="0.5" />
      <inertia ixx="0.000625" ixy="0.0" ixz="0.0" iyy="0.0107291666667" iyz="0.0" izz="0.0107291666667" />
    </inertial>
    <visual>
      <geometry>
        <cylinder radius="0.05" length="0.5" />
      </geometry>
      <origin xyz="0.25 0.0 0.0" rpy="-0.0 1.5707963267948966 0.0" />
      <material name="link">
        <color rgba="0.2 0.4 0.8 1.0" />
      </material>
    </visual>
    <collision>
      <geometry>
        <box size="0.5 0.1 0.1" />
      </geometry>
      <origin xyz="0.25 0.0 0.0" rpy="0.0 0.0 0.0" />
    </collision>
  </link>
  <link name="link_2">
    <inertial>
      <origin xyz="0.25 0.0 0.0" rpy="0.0 0.0 0.0" />
      <mass value="0.5" />
      <inertia ixx="0.000625" ixy="0.0" ixz="0.0" iyy="0.0107291666667" iyz="0.0" izz="0.0107291666667" />
    </inertial>
    <visual>
      <geometry>
        <cylinder radius="0.05" length="0.5" />
      </geometry>
      <origin xyz="0.25 0.0 0.0" rpy="-0.0 1.5707963267948966 0.0" />
      <material name="link">
        <color rgba="0.2 0.4 0.8 1.0" />
      </material>
    </visual>
    <collision>
      <geometry>
        <box size="0.5 0.1 0.1" />
      </geometry>
      <origin xyz="0.25 0.0 0.0" rpy="0.0 0.0 0.0" />
    </collision>
  </link>
  <link name="ee">
    <visual>
      <geometry>
        <sphere radius="0.075" />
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
    <origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0" />
    <axis xyz="0.0 0.0 1.0" />
    <limit effort="10.0" velocity="10.0" lower="-3.141592653589793" upper="3.141592653589793" />
  </joint>
  <joint name="ee_joint" type="fixed">
    <parent link="link_2" />
    <child link="ee" />
    <origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0" />
  </joint>
</robot>
