<?xml version="1.0"?>
<!-- A small 7-DOF arm written by hand for the URDF reader's tests (not by touchfit's
     exporter). It has what real arm files have and the WAM's file does not: a fixed mount
     joint before joint 1, parallel axes (joints 2 and 3), skew axes, origins with rpy,
     a negative axis (joint 7), a continuous joint with limits, inertial frames turned
     against their links, and a massive tool link on a fixed joint. -->
<robot name="arm7_test">
  <link name="world"/>
  <joint name="mount" type="fixed">
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <parent link="world"/>
    <child link="pedestal"/>
  </joint>
  <link name="pedestal">
    <inertial>
      <origin xyz="0 0 0.02"/>
      <mass value="5.0"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
  </link>
  <joint name="j1" type="revolute">
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <parent link="pedestal"/>
    <child link="l1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="80" velocity="2"/>
    <dynamics damping="0.5" friction="0"/>
  </joint>
  <link name="l1">
    <inertial>
      <origin xyz="0.01 -0.02 0.1" rpy="0.1 0.2 0.3"/>
      <mass value="3.0"/>
      <inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.03" iyz="0.0005" izz="0.01"/>
    </inertial>
  </link>
  <joint name="j2" type="revolute">
    <origin xyz="0 0 0.2"/>
    <parent link="l1"/>
    <child link="l2"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.8" upper="1.8" effort="60" velocity="2"/>
  </joint>
  <link name="l2">
    <inertial>
      <origin xyz="0.0 0.03 0.15" rpy="-0.4 0 0.2"/>
      <mass value="2.5"/>
      <inertia ixx="0.025" ixy="0" ixz="0.001" iyy="0.02" iyz="0" izz="0.005"/>
    </inertial>
  </link>
  <joint name="j3" type="revolute">
    <origin xyz="0 0 0.3"/>
    <parent link="l2"/>
    <child link="l3"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="40" velocity="2"/>
  </joint>
  <link name="l3">
    <inertial>
      <origin xyz="0.02 0 0.12" rpy="0 0.3 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.01" ixy="0.0002" ixz="0" iyy="0.012" iyz="-0.0003" izz="0.003"/>
    </inertial>
  </link>
  <joint name="j4" type="revolute">
    <origin xyz="0.04 0 0.25"/>
    <parent link="l3"/>
    <child link="l4"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0" upper="3.0" effort="20" velocity="3"/>
  </joint>
  <link name="l4">
    <inertial>
      <origin xyz="0 0.01 0.08"/>
      <mass value="1.0"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="j5" type="revolute">
    <origin xyz="0 0 0.2" rpy="0 0 0.4"/>
    <parent link="l4"/>
    <child link="l5"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.0" upper="2.0" effort="10" velocity="3"/>
  </joint>
  <link name="l5">
    <inertial>
      <origin xyz="0.05 0 0.01" rpy="0.5 -0.2 0.1"/>
      <mass value="0.6"/>
      <inertia ixx="0.0008" ixy="0.0001" ixz="0" iyy="0.001" iyz="0" izz="0.0009"/>
    </inertial>
  </link>
  <joint name="j6" type="revolute">
    <origin xyz="0.1 0 0" rpy="0.2 0 0"/>
    <parent link="l5"/>
    <child link="l6"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0" upper="2.0" effort="5" velocity="4"/>
  </joint>
  <link name="l6">
    <inertial>
      <origin xyz="0 0 0.03"/>
      <mass value="0.4"/>
      <inertia ixx="0.0003" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0002"/>
    </inertial>
  </link>
  <joint name="j7" type="continuous">
    <origin xyz="0 0 0.07"/>
    <parent link="l6"/>
    <child link="l7"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-3.1" upper="3.1" effort="3" velocity="5"/>
  </joint>
  <link name="l7">
    <inertial>
      <origin xyz="0.001 0.002 0.01"/>
      <mass value="0.1"/>
      <inertia ixx="0.00005" ixy="0" ixz="0" iyy="0.00005" iyz="0" izz="0.00008"/>
    </inertial>
  </link>
  <joint name="tool_mount" type="fixed">
    <origin xyz="0 0 0.05" rpy="0 0 0.5"/>
    <parent link="l7"/>
    <child link="tool"/>
  </joint>
  <link name="tool">
    <inertial>
      <origin xyz="0.01 0 0.02" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
</robot>
