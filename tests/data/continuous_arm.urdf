<?xml version="1.0"?>
<!-- A four-joint test arm with two continuous joints (URDF "continuous": Pinocchio
     JointModelRUBZ / RUBX, two configuration coordinates cos(theta), sin(theta), one velocity):
     base yaw about z (continuous), shoulder and elbow pitch about y (revolute, limited), wrist
     roll about x (continuous), and a fixed tool frame 0.08 m past the wrist.
     Links: 0.3 m aluminium-like tubes of 1-3 kg; inertias of solid cylinders about their
     centres of mass [kg m^2]; damping [N m s/rad] and Coulomb friction [N m] on every joint. -->
<robot name="continuous_arm">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/>
    </inertial>
  </link>

  <joint name="base_yaw" type="continuous">
    <parent link="base_link"/>
    <child link="turret"/>
    <origin xyz="0 0 0.10" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="40" velocity="2.5"/>
    <dynamics damping="0.5" friction="0.3"/>
  </joint>

  <link name="turret">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.0060" ixy="0" ixz="0" iyy="0.0060" iyz="0" izz="0.0050"/>
    </inertial>
  </link>

  <joint name="shoulder" type="revolute">
    <parent link="turret"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0.10" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="40" velocity="2.5"/>
    <dynamics damping="0.5" friction="0.3"/>
  </joint>

  <link name="upper_arm">
    <inertial>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.0200" ixy="0" ixz="0" iyy="0.0200" iyz="0" izz="0.0020"/>
    </inertial>
  </link>

  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0 0 0.30" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="20" velocity="2.5"/>
    <dynamics damping="0.3" friction="0.2"/>
  </joint>

  <link name="forearm">
    <inertial>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0120" ixy="0" ixz="0" iyy="0.0120" iyz="0" izz="0.0012"/>
    </inertial>
  </link>

  <joint name="wrist_roll" type="continuous">
    <parent link="forearm"/>
    <child link="hand"/>
    <origin xyz="0 0 0.30" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="5" velocity="3.0"/>
    <dynamics damping="0.05" friction="0.05"/>
  </joint>

  <link name="hand">
    <inertial>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.0010" ixy="0" ixz="0" iyy="0.0010" iyz="0" izz="0.0008"/>
    </inertial>
  </link>

  <joint name="tool_joint" type="fixed">
    <parent link="hand"/>
    <child link="tool"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/>
  </joint>

  <link name="tool"/>
</robot>
