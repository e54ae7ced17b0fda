<?xml version="1.0"?>
<!-- Planar 3-link arm: unit link lengths, revolute joints about z, 1 kg uniform rods (test model for imp). -->
<robot name="planar3">
  <link name="base"/>
  <link name="link1">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.083333333333333333" iyz="0" izz="0.083333333333333333"/>
    </inertial>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.083333333333333333" iyz="0" izz="0.083333333333333333"/>
    </inertial>
  </link>
  <link name="link3">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.083333333333333333" iyz="0" izz="0.083333333333333333"/>
    </inertial>
  </link>
  <link name="tip"/>
  <joint name="j1" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="base"/>
    <child link="link1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="50" velocity="2"/>
    <dynamics damping="0.1" friction="0.0"/>
  </joint>
  <joint name="j2" type="revolute">
    <origin xyz="1 0 0" rpy="0 0 0"/>
    <parent link="link1"/>
    <child link="link2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="50" velocity="2"/>
    <dynamics damping="0.1" friction="0.0"/>
  </joint>
  <joint name="j3" type="revolute">
    <origin xyz="1 0 0" rpy="0 0 0"/>
    <parent link="link2"/>
    <child link="link3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="50" velocity="2"/>
    <dynamics damping="0.1" friction="0.0"/>
  </joint>
  <joint name="tip_fixed" type="fixed">
    <origin xyz="1 0 0" rpy="0 0 0"/>
    <parent link="link3"/>
    <child link="tip"/>
  </joint>
</robot>
