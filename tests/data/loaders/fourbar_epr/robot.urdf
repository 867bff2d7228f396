<?xml version="1.0"?>
<!-- A planar four-bar (tests/fourbar.py) in the example-parallel-robots layout:
     robot.urdf + robot.yaml, the closure frames as light dummy links on fixed joints. -->
<robot name="fourbar">
  <link name="ground"/>
  
  <link name="l_crank">
    <inertial><origin xyz="0.2 0 0"/><mass value="1.0"/>
      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="0.013333333333333336" iyz="0" izz="0.013333333333333336"/></inertial>
  </link>
  
  <link name="l_coupler">
    <inertial><origin xyz="0.6 0 0"/><mass value="2.0"/>
      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="0.24" iyz="0" izz="0.24"/></inertial>
  </link>
  
  <link name="l_rocker">
    <inertial><origin xyz="0.4 0 0"/><mass value="1.5"/>
      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="0.08000000000000002" iyz="0" izz="0.08000000000000002"/></inertial>
  </link>
  <joint name="crank" type="revolute"><parent link="ground"/><child link="l_crank"/>
    <origin xyz="0 0 0"/><axis xyz="0 1 0"/><limit lower="-10" upper="10" effort="1" velocity="1"/>
  </joint>
  <joint name="knee" type="revolute"><parent link="l_crank"/><child link="l_coupler"/>
    <origin xyz="0.4 0 0"/><axis xyz="0 1 0"/><limit lower="-10" upper="10" effort="1" velocity="1"/>
  </joint>
  <joint name="rocker" type="revolute"><parent link="ground"/><child link="l_rocker"/>
    <origin xyz="1.0 0 0"/><axis xyz="0 1 0"/><limit lower="-10" upper="10" effort="1" velocity="1"/>
  </joint>
  <link name="closedloop1_A"><inertial><origin xyz="0 0 0"/><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
  <joint name="closedloop1_A_frame" type="fixed"><parent link="l_coupler"/><child link="closedloop1_A"/>
    <origin xyz="1.2 0 0"/></joint>
  <link name="closedloop1_B"><inertial><origin xyz="0 0 0"/><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
  <joint name="closedloop1_B_frame" type="fixed"><parent link="l_rocker"/><child link="closedloop1_B"/>
    <origin xyz="0.8 0 0"/></joint>
</robot>
