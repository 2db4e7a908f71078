<?xml version="1.0"?>
<!-- A made-up 6-DoF arm with a wrist F/T sensor and a tool, to run a second robot through hicgen. -->
<robot name="arm6">
  <link name="base_link">
    <inertial><origin xyz="0 0 0.05" rpy="0 0 0"/><mass value="2.0"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="j1" type="revolute"><parent link="base_link"/><child link="l1"/><origin xyz="0 0 0.15" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-2.8" upper="2.8" velocity="2.0" effort="150"/></joint>
  <link name="l1">
    <inertial><origin xyz="0 0.03 0.05" rpy="0 0 0"/><mass value="4.0"/><inertia ixx="0.03" iyy="0.03" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0.1 0.1" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-2.8" upper="2.8" velocity="2.0" effort="150"/></joint>
  <link name="l2">
    <inertial><origin xyz="0 0 0.22" rpy="0 0 0"/><mass value="6.0"/><inertia ixx="0.12" iyy="0.12" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0 0 0.45" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-2.8" upper="2.8" velocity="2.0" effort="100"/></joint>
  <link name="l3">
    <inertial><origin xyz="0 -0.02 0.2" rpy="0 0 0"/><mass value="3.0"/><inertia ixx="0.05" iyy="0.05" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="j4" type="revolute"><parent link="l3"/><child link="l4"/><origin xyz="0 -0.08 0.4" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-2.8" upper="2.8" velocity="2.0" effort="30"/></joint>
  <link name="l4">
    <inertial><origin xyz="0 0 0.05" rpy="0 0 0"/><mass value="1.2"/><inertia ixx="0.004" iyy="0.004" izz="0.003" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="j5" type="revolute"><parent link="l4"/><child link="l5"/><origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-2.8" upper="2.8" velocity="2.0" effort="30"/></joint>
  <link name="l5">
    <inertial><origin xyz="0 0 0.04" rpy="0 0 0"/><mass value="1.0"/><inertia ixx="0.003" iyy="0.003" izz="0.002" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="j6" type="revolute"><parent link="l5"/><child link="l6"/><origin xyz="0 0 0.08" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-2.8" upper="2.8" velocity="2.0" effort="30"/></joint>
  <link name="l6">
    <inertial><origin xyz="0 0 0.02" rpy="0 0 0"/><mass value="0.3"/><inertia ixx="0.0004" iyy="0.0004" izz="0.0005" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="flange_to_sensor" type="fixed"><parent link="l6"/><child link="sensor"/><origin xyz="0 0 0.03" rpy="0 0 0"/></joint>
  <link name="sensor">
    <inertial><origin xyz="0.0 0.01 0.06" rpy="0 0 0"/><mass value="0.5"/><inertia ixx="0.001" iyy="0.0012" izz="0.0008" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="sensor_to_tool" type="fixed"><parent link="sensor"/><child link="tool"/><origin xyz="0 0 0.12" rpy="0 3.14159265358979 0"/></joint>
  <link name="tool"/>
</robot>
