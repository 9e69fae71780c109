<?xml version="1.0"?>
<!-- screwdq test chain: a revolute, a prismatic, an unaligned continuous joint,
     a non-trivial fixed joint inside the chain and a base that is not the root. -->
<robot name="test_chain">
  <link name="world"/>
  <link name="base_link">
    <inertial><origin xyz="0 0 0.05"/><mass value="2.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="mount" type="fixed">
    <parent link="world"/><child link="base_link"/>
    <origin xyz="0.3 -0.2 0.5" rpy="0.1 -0.4 0.7"/>
  </joint>
  <link name="link1">
    <inertial><origin xyz="0 0 0.1"/><mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.005"/></inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" velocity="2.0" effort="30"/>
  </joint>
  <link name="link2">
    <inertial><origin xyz="0.1 0 0"/><mass value="0.8"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.008" iyz="0" izz="0.008"/></inertial>
  </link>
  <joint name="j2" type="prismatic">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0.05 0.02 0.2" rpy="0 0.3 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.1" upper="0.3" velocity="0.5" effort="100"/>
  </joint>
  <link name="link3">
    <inertial><origin xyz="0 0.05 0"/><mass value="0.5"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/></inertial>
  </link>
  <joint name="j3" type="continuous">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="0.2 0 0" rpy="0.2 0 -0.3"/><axis xyz="0 0.6 0.8"/>
    <limit velocity="3.0" effort="10"/>
  </joint>
  <link name="link4"/>
  <joint name="offset" type="fixed">
    <parent link="link3"/><child link="link4"/>
    <origin xyz="0.0 0.15 0.05" rpy="0.3 -0.2 0.5"/>
  </joint>
  <link name="link5">
    <inertial><origin xyz="0.05 0 0"/><mass value="0.3"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="j4" type="revolute">
    <parent link="link4"/><child link="link5"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-1.5" upper="1.5" velocity="2.0" effort="5"/>
  </joint>
  <link name="tool"/>
  <joint name="tool_joint" type="fixed">
    <parent link="link5"/><child link="tool"/>
    <origin xyz="0.12 0.03 -0.04" rpy="-0.5 0.1 0.2"/>
  </joint>
</robot>
