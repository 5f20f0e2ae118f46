<?xml version="1.0"?>
<robot name="quadruped">
  <link name="torso">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.6"/>
      <inertia ixx="0.00166667" ixy="0" ixz="0" iyy="0.00566667" iyz="0" izz="0.00666667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.2 0.1 0.05"/>
      </geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.2 0.1 0.05"/>
      </geometry>
    </collision>
  </link>
  <link name="nose">
  </link>
  <joint name="nose_joint" type="fixed">
    <parent link="torso"/>
    <child link="nose"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
  </joint>
  <link name="front_left_hip">
    <inertial>
      <origin xyz="0 0.02 0" rpy="0 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="1.296e-05" ixy="0" ixz="0" iyy="1.71467e-05" iyz="0" izz="1.71467e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0.02 0" rpy="0 1.570796327 0"/>
      <geometry>
        <cylinder radius="0.018" length="0.04"/>
      </geometry>
    </visual>
    <collision>
      <origin xyz="0 0.02 0" rpy="0 1.570796327 0"/>
      <geometry>
        <cylinder radius="0.018" length="0.04"/>
      </geometry>
    </collision>
  </link>
  <link name="front_left_thigh">
    <inertial>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <mass value="0.12"/>
      <inertia ixx="8.532e-05" ixy="0" ixz="0" iyy="8.532e-05" iyz="0" izz="8.64e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.012" length="0.09"/>
      </geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.012" length="0.09"/>
      </geometry>
    </collision>
  </link>
  <link name="front_left_shank">
    <inertial>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="3.455e-05" ixy="0" ixz="0" iyy="3.455e-05" iyz="0" izz="1.6e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.008" length="0.09"/>
      </geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.008" length="0.09"/>
      </geometry>
    </collision>
  </link>
  <link name="front_left_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="1.152e-06" ixy="0" ixz="0" iyy="1.152e-06" iyz="0" izz="1.152e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.012"/>
      </geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.012"/>
      </geometry>
    </collision>
  </link>
  <joint name="front_left_hip_abd" type="revolute">
    <parent link="torso"/>
    <child link="front_left_hip"/>
    <origin xyz="0.09 0.05 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="3.0" velocity="25.0"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="front_left_hip_flex" type="revolute">
    <parent link="front_left_hip"/>
    <child link="front_left_thigh"/>
    <origin xyz="0 0.02 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="3.0" velocity="25.0"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="front_left_knee" type="revolute">
    <parent link="front_left_thigh"/>
    <child link="front_left_shank"/>
    <origin xyz="0 0 -0.09" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="0.0" effort="3.0" velocity="25.0"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="front_left_foot_joint" type="fixed">
    <parent link="front_left_shank"/>
    <child link="front_left_foot"/>
    <origin xyz="0 0 -0.09" rpy="0 0 0"/>
  </joint>
  <link name="front_right_hip">
    <inertial>
      <origin xyz="0 -0.02 0" rpy="0 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="1.296e-05" ixy="0" ixz="0" iyy="1.71467e-05" iyz="0" izz="1.71467e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.02 0" rpy="0 1.570796327 0"/>
      <geometry>
        <cylinder radius="0.018" length="0.04"/>
      </geometry>
    </visual>
    <collision>
      <origin xyz="0 -0.02 0" rpy="0 1.570796327 0"/>
      <geometry>
        <cylinder radius="0.018" length="0.04"/>
      </geometry>
    </collision>
  </link>
  <link name="front_right_thigh">
    <inertial>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <mass value="0.12"/>
      <inertia ixx="8.532e-05" ixy="0" ixz="0" iyy="8.532e-05" iyz="0" izz="8.64e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.012" length="0.09"/>
      </geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.012" length="0.09"/>
      </geometry>
    </collision>
  </link>
  <link name="front_right_shank">
    <inertial>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="3.455e-05" ixy="0" ixz="0" iyy="3.455e-05" iyz="0" izz="1.6e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.008" length="0.09"/>
      </geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.008" length="0.09"/>
      </geometry>
    </collision>
  </link>
  <link name="front_right_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="1.152e-06" ixy="0" ixz="0" iyy="1.152e-06" iyz="0" izz="1.152e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.012"/>
      </geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.012"/>
      </geometry>
    </collision>
  </link>
  <joint name="front_right_hip_abd" type="revolute">
    <parent link="torso"/>
    <child link="front_right_hip"/>
    <origin xyz="0.09 -0.05 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="3.0" velocity="25.0"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="front_right_hip_flex" type="revolute">
    <parent link="front_right_hip"/>
    <child link="front_right_thigh"/>
    <origin xyz="0 -0.02 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="3.0" velocity="25.0"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="front_right_knee" type="revolute">
    <parent link="front_right_thigh"/>
    <child link="front_right_shank"/>
    <origin xyz="0 0 -0.09" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="0.0" effort="3.0" velocity="25.0"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="front_right_foot_joint" type="fixed">
    <parent link="front_right_shank"/>
    <child link="front_right_foot"/>
    <origin xyz="0 0 -0.09" rpy="0 0 0"/>
  </joint>
  <link name="hind_left_hip">
    <inertial>
      <origin xyz="0 0.02 0" rpy="0 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="1.296e-05" ixy="0" ixz="0" iyy="1.71467e-05" iyz="0" izz="1.71467e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0.02 0" rpy="0 1.570796327 0"/>
      <geometry>
        <cylinder radius="0.018" length="0.04"/>
      </geometry>
    </visual>
    <collision>
      <origin xyz="0 0.02 0" rpy="0 1.570796327 0"/>
      <geometry>
        <cylinder radius="0.018" length="0.04"/>
      </geometry>
    </collision>
  </link>
  <link name="hind_left_thigh">
    <inertial>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <mass value="0.12"/>
      <inertia ixx="8.532e-05" ixy="0" ixz="0" iyy="8.532e-05" iyz="0" izz="8.64e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.012" length="0.09"/>
      </geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.012" length="0.09"/>
      </geometry>
    </collision>
  </link>
  <link name="hind_left_shank">
    <inertial>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="3.455e-05" ixy="0" ixz="0" iyy="3.455e-05" iyz="0" izz="1.6e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.008" length="0.09"/>
      </geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.008" length="0.09"/>
      </geometry>
    </collision>
  </link>
  <link name="hind_left_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="1.152e-06" ixy="0" ixz="0" iyy="1.152e-06" iyz="0" izz="1.152e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.012"/>
      </geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.012"/>
      </geometry>
    </collision>
  </link>
  <joint name="hind_left_hip_abd" type="revolute">
    <parent link="torso"/>
    <child link="hind_left_hip"/>
    <origin xyz="-0.09 0.05 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="3.0" velocity="25.0"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="hind_left_hip_flex" type="revolute">
    <parent link="hind_left_hip"/>
    <child link="hind_left_thigh"/>
    <origin xyz="0 0.02 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="3.0" velocity="25.0"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="hind_left_knee" type="revolute">
    <parent link="hind_left_thigh"/>
    <child link="hind_left_shank"/>
    <origin xyz="0 0 -0.09" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="0.0" effort="3.0" velocity="25.0"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="hind_left_foot_joint" type="fixed">
    <parent link="hind_left_shank"/>
    <child link="hind_left_foot"/>
    <origin xyz="0 0 -0.09" rpy="0 0 0"/>
  </joint>
  <link name="hind_right_hip">
    <inertial>
      <origin xyz="0 -0.02 0" rpy="0 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="1.296e-05" ixy="0" ixz="0" iyy="1.71467e-05" iyz="0" izz="1.71467e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.02 0" rpy="0 1.570796327 0"/>
      <geometry>
        <cylinder radius="0.018" length="0.04"/>
      </geometry>
    </visual>
    <collision>
      <origin xyz="0 -0.02 0" rpy="0 1.570796327 0"/>
      <geometry>
        <cylinder radius="0.018" length="0.04"/>
      </geometry>
    </collision>
  </link>
  <link name="hind_right_thigh">
    <inertial>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <mass value="0.12"/>
      <inertia ixx="8.532e-05" ixy="0" ixz="0" iyy="8.532e-05" iyz="0" izz="8.64e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.012" length="0.09"/>
      </geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.012" length="0.09"/>
      </geometry>
    </collision>
  </link>
  <link name="hind_right_shank">
    <inertial>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="3.455e-05" ixy="0" ixz="0" iyy="3.455e-05" iyz="0" izz="1.6e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.008" length="0.09"/>
      </geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.008" length="0.09"/>
      </geometry>
    </collision>
  </link>
  <link name="hind_right_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="1.152e-06" ixy="0" ixz="0" iyy="1.152e-06" iyz="0" izz="1.152e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.012"/>
      </geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.012"/>
      </geometry>
    </collision>
  </link>
  <joint name="hind_right_hip_abd" type="revolute">
    <parent link="torso"/>
    <child link="hind_right_hip"/>
    <origin xyz="-0.09 -0.05 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="3.0" velocity="25.0"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="hind_right_hip_flex" type="revolute">
    <parent link="hind_right_hip"/>
    <child link="hind_right_thigh"/>
    <origin xyz="0 -0.02 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="3.0" velocity="25.0"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="hind_right_knee" type="revolute">
    <parent link="hind_right_thigh"/>
    <child link="hind_right_shank"/>
    <origin xyz="0 0 -0.09" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="0.0" effort="3.0" velocity="25.0"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="hind_right_foot_joint" type="fixed">
    <parent link="hind_right_shank"/>
    <child link="hind_right_foot"/>
    <origin xyz="0 0 -0.09" rpy="0 0 0"/>
  </joint>
</robot>
