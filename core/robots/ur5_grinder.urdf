<?xml version="1.0"?>
<!--
  hfpc-suite reference arm: a UR5-class 6-DOF industrial arm with a six-axis
  force/torque sensor and a grinding spindle at the flange.

  Kinematics: the published UR5 DH/URDF offsets (d1 = 0.089159, a2 = 0.425,
  a3 = 0.39225, d4 = 0.10915, d5 = 0.09465, d6 = 0.0823 m; shoulder and elbow
  y-offsets 0.13585 / -0.1197 m as in ur_description).  Link masses: the
  published UR5 values (3.7, 8.393, 2.275, 1.219, 1.219, 0.1879 kg) with the
  centres of mass of ur_description.  Inertias: solid-cylinder approximations
  computed from the masses (ur_description uses the same approximation); see
  docs/ROBOT.md.  Sensor 0.3 kg, spindle 1.5 kg (a 500-800 W grinding motor).
  Primitive geometry only.  Joint damping and friction are zero here: friction
  model (2) is applied identically by every plant adapter.
-->
<robot name="hfpc_ur5_grinder">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.00443333156" ixy="0" ixz="0" iyy="0.00443333156" iyz="0" izz="0.0072"/>
    </inertial>
    <visual><origin xyz="0 0 0.04" rpy="0 0 0"/><geometry><cylinder radius="0.075" length="0.08"/></geometry></visual>
    <collision><origin xyz="0 0 0.04" rpy="0 0 0"/><geometry><cylinder radius="0.075" length="0.08"/></geometry></collision>
  </link>

  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0.089159" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307" upper="6.283185307" effort="150.0" velocity="3.15"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="shoulder_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="3.7"/>
      <inertia ixx="0.010267495893" ixy="0" ixz="0" iyy="0.010267495893" iyz="0" izz="0.00666"/>
    </inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.15"/></geometry></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.15"/></geometry></collision>
  </link>

  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0.13585 0" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307" upper="6.283185307" effort="150.0" velocity="3.15"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="upper_arm_link">
    <inertial>
      <origin xyz="0 0 0.28" rpy="0 0 0"/>
      <mass value="8.393"/>
      <inertia ixx="0.22689067591" ixy="0" ixz="0" iyy="0.22689067591" iyz="0" izz="0.0151074"/>
    </inertial>
    <visual><origin xyz="0 0 0.2125" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.425"/></geometry></visual>
    <collision><origin xyz="0 0 0.2125" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.425"/></geometry></collision>
  </link>

  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="0 -0.1197 0.425" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14159265359" upper="3.14159265359" effort="150.0" velocity="3.15"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="forearm_link">
    <inertial>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <mass value="2.275"/>
      <inertia ixx="0.049443313556" ixy="0" ixz="0" iyy="0.049443313556" iyz="0" izz="0.004095"/>
    </inertial>
    <visual><origin xyz="0 0 0.196125" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.39225"/></geometry></visual>
    <collision><origin xyz="0 0 0.196125" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.39225"/></geometry></collision>
  </link>

  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="0 0 0.39225" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307" upper="6.283185307" effort="28.0" velocity="3.2"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="wrist_1_link">
    <inertial>
      <origin xyz="0 0.093 0" rpy="0 0 0"/>
      <mass value="1.219"/>
      <inertia ixx="0.0020800" ixy="0" ixz="0" iyy="0.0020800" iyz="0" izz="0.0012342"/>
    </inertial>
    <visual><origin xyz="0 0.093 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.045" length="0.12"/></geometry></visual>
    <collision><origin xyz="0 0.093 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.045" length="0.12"/></geometry></collision>
  </link>

  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 0.093 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307" upper="6.283185307" effort="28.0" velocity="3.2"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="wrist_2_link">
    <inertial>
      <origin xyz="0 0 0.09465" rpy="0 0 0"/>
      <mass value="1.219"/>
      <inertia ixx="0.0020800" ixy="0" ixz="0" iyy="0.0020800" iyz="0" izz="0.0012342"/>
    </inertial>
    <visual><origin xyz="0 0 0.09465" rpy="0 0 0"/><geometry><cylinder radius="0.045" length="0.12"/></geometry></visual>
    <collision><origin xyz="0 0 0.09465" rpy="0 0 0"/><geometry><cylinder radius="0.045" length="0.12"/></geometry></collision>
  </link>

  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0 0.09465" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307" upper="6.283185307" effort="28.0" velocity="3.2"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="wrist_3_link">
    <inertial>
      <origin xyz="0 0.0650 0" rpy="0 0 0"/>
      <mass value="0.1879"/>
      <inertia ixx="0.0000847" ixy="0" ixz="0" iyy="0.0001321" iyz="0" izz="0.0000847"/>
    </inertial>
    <visual><origin xyz="0 0.0650 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.0375" length="0.0345"/></geometry></visual>
    <collision><origin xyz="0 0.0650 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.0375" length="0.0345"/></geometry></collision>
  </link>

  <!-- Flange (tool0 of ur_description): x axis points out of the flange. -->
  <joint name="flange_joint" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="flange"/>
    <origin xyz="0 0.0823 0" rpy="0 0 1.5707963267948966"/>
  </joint>
  <link name="flange">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/>
    </inertial>
  </link>

  <!-- Six-axis force/torque sensor, 0.3 kg; its measuring frame is ft_sensor_frame. -->
  <joint name="ft_sensor_joint" type="fixed">
    <parent link="flange"/>
    <child link="ft_sensor_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="ft_sensor_link">
    <inertial>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.00024" ixy="0" ixz="0" iyy="0.0001425" iyz="0" izz="0.0001425"/>
    </inertial>
    <visual><origin xyz="0.015 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.04" length="0.03"/></geometry></visual>
    <collision><origin xyz="0.015 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.04" length="0.03"/></geometry></collision>
  </link>
  <joint name="ft_sensor_frame_joint" type="fixed">
    <parent link="ft_sensor_link"/>
    <child link="ft_sensor_frame"/>
    <origin xyz="0.03 0 0" rpy="0 1.5707963267948966 0"/>
  </joint>
  <link name="ft_sensor_frame">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/>
    </inertial>
  </link>

  <!-- Grinding spindle, 1.5 kg, axis along the flange x axis. -->
  <joint name="spindle_joint" type="fixed">
    <parent link="ft_sensor_link"/>
    <child link="grinder_link"/>
    <origin xyz="0.03 0 0" rpy="0 0 0"/>
  </joint>
  <link name="grinder_link">
    <inertial>
      <origin xyz="0.06 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.000919" ixy="0" ixz="0" iyy="0.002259" iyz="0" izz="0.002259"/>
    </inertial>
    <visual><origin xyz="0.06 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.035" length="0.12"/></geometry></visual>
    <collision><origin xyz="0.06 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.035" length="0.12"/></geometry></collision>
  </link>

  <!-- Grinding-tool frame: origin at the wheel's contact point, z along the tool axis (into the work). -->
  <joint name="tool_tip_joint" type="fixed">
    <parent link="grinder_link"/>
    <child link="tool_tip"/>
    <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
  </joint>
  <link name="tool_tip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/>
    </inertial>
    <visual><origin xyz="0 0 -0.01" rpy="0 0 0"/><geometry><sphere radius="0.01"/></geometry></visual>
    <collision><origin xyz="0 0 -0.01" rpy="0 0 0"/><geometry><sphere radius="0.01"/></geometry></collision>
  </link>
</robot>
