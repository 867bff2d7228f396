<?xml version="1.0"?>
<!-- A 3-RPS parallel manipulator (Tsai's), written by psp3-noc: robots/3rps/README.md
     gives the numbers, frames and joint names. The tree opens the spherical joints of
     legs 2 and 3; robot.yaml closes them (two 3d closures) and retypes the dummy
     revolute s1 of leg 1 into a spherical joint. -->
<robot name="rps3">
  <link name="base"/>
  <link name="leg1_lower">
    <inertial><origin xyz="0.0 0.0 0.125" rpy="0 0 0"/><mass value="0.8"/>
      <inertia ixx="0.004291666666666667" ixy="0" ixz="0" iyy="0.004291666666666667" iyz="0" izz="0.00025000000000000006"/></inertial>
    <visual><origin xyz="0 0 0.125"/><geometry><cylinder radius="0.025" length="0.25"/></geometry></visual>
  </link>
  <link name="leg1_upper">
    <inertial><origin xyz="0.0 0.0 -0.125" rpy="0 0 0"/><mass value="0.3"/>
      <inertia ixx="0.00157" ixy="0" ixz="0" iyy="0.00157" iyz="0" izz="1.5e-05"/></inertial>
    <visual><origin xyz="0 0 -0.125"/><geometry><cylinder radius="0.01" length="0.25"/></geometry></visual>
  </link>
  <joint name="r1" type="revolute"><parent link="base"/><child link="leg1_lower"/>
    <origin xyz="0.2 0.0 0.0" rpy="0.0 -0.2782996590051114 0.0"/><axis xyz="0 1 0"/>
    <limit lower="-0.7" upper="0.7" effort="0" velocity="10"/></joint>
  <joint name="p1" type="prismatic"><parent link="leg1_lower"/><child link="leg1_upper"/>
    <origin xyz="0 0 0.3640054944640259"/><axis xyz="0 0 1"/>
    <limit lower="-0.1" upper="0.1" effort="200.0" velocity="1"/></joint>
  <link name="leg2_lower">
    <inertial><origin xyz="0.0 0.0 0.125" rpy="0 0 0"/><mass value="0.8"/>
      <inertia ixx="0.004291666666666667" ixy="0" ixz="0" iyy="0.004291666666666667" iyz="0" izz="0.00025000000000000006"/></inertial>
    <visual><origin xyz="0 0 0.125"/><geometry><cylinder radius="0.025" length="0.25"/></geometry></visual>
  </link>
  <link name="leg2_upper">
    <inertial><origin xyz="0.0 0.0 -0.125" rpy="0 0 0"/><mass value="0.3"/>
      <inertia ixx="0.00157" ixy="0" ixz="0" iyy="0.00157" iyz="0" izz="1.5e-05"/></inertial>
    <visual><origin xyz="0 0 -0.125"/><geometry><cylinder radius="0.01" length="0.25"/></geometry></visual>
  </link>
  <joint name="r2" type="revolute"><parent link="base"/><child link="leg2_lower"/>
    <origin xyz="-0.09999999999999996 0.17320508075688776 0.0" rpy="0.0 -0.2782996590051114 2.0943951023931953"/><axis xyz="0 1 0"/>
    <limit lower="-0.7" upper="0.7" effort="0" velocity="10"/></joint>
  <joint name="p2" type="prismatic"><parent link="leg2_lower"/><child link="leg2_upper"/>
    <origin xyz="0 0 0.3640054944640259"/><axis xyz="0 0 1"/>
    <limit lower="-0.1" upper="0.1" effort="200.0" velocity="1"/></joint>
  <link name="leg3_lower">
    <inertial><origin xyz="0.0 0.0 0.125" rpy="0 0 0"/><mass value="0.8"/>
      <inertia ixx="0.004291666666666667" ixy="0" ixz="0" iyy="0.004291666666666667" iyz="0" izz="0.00025000000000000006"/></inertial>
    <visual><origin xyz="0 0 0.125"/><geometry><cylinder radius="0.025" length="0.25"/></geometry></visual>
  </link>
  <link name="leg3_upper">
    <inertial><origin xyz="0.0 0.0 -0.125" rpy="0 0 0"/><mass value="0.3"/>
      <inertia ixx="0.00157" ixy="0" ixz="0" iyy="0.00157" iyz="0" izz="1.5e-05"/></inertial>
    <visual><origin xyz="0 0 -0.125"/><geometry><cylinder radius="0.01" length="0.25"/></geometry></visual>
  </link>
  <joint name="r3" type="revolute"><parent link="base"/><child link="leg3_lower"/>
    <origin xyz="-0.10000000000000009 -0.17320508075688767 0.0" rpy="0.0 -0.2782996590051114 -2.094395102393196"/><axis xyz="0 1 0"/>
    <limit lower="-0.7" upper="0.7" effort="0" velocity="10"/></joint>
  <joint name="p3" type="prismatic"><parent link="leg3_lower"/><child link="leg3_upper"/>
    <origin xyz="0 0 0.3640054944640259"/><axis xyz="0 0 1"/>
    <limit lower="-0.1" upper="0.1" effort="200.0" velocity="1"/></joint>
  <link name="platform">
    <inertial><origin xyz="-0.1 0.0 0.0" rpy="0 0 0"/><mass value="1.5"/>
      <inertia ixx="0.005412500000000001" ixy="0" ixz="0" iyy="0.005412500000000001" iyz="0" izz="0.0108"/></inertial>
    <visual><origin xyz="-0.1 0.0 0.0"/><geometry><cylinder radius="0.12" length="0.01"/></geometry></visual>
  </link>
  <!-- s1: a dummy revolute at B_1, retyped SPHERICAL by robot.yaml; its frame has
       the axes of {B} at home. -->
  <joint name="s1" type="revolute"><parent link="leg1_upper"/><child link="platform"/>
    <origin xyz="0 0 0" rpy="0.0 0.2782996590051114 0.0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="0" velocity="10"/></joint>
  <link name="platform_centre"/>
  <joint name="platform_centre_frame" type="fixed"><parent link="platform"/><child link="platform_centre"/>
    <origin xyz="-0.1 0.0 0.0"/></joint>
  <link name="closedloop2_A"/>
  <joint name="closedloop2_A_frame" type="fixed"><parent link="platform"/><child link="closedloop2_A"/>
    <origin xyz="-0.15 0.08660254037844388 0.0"/></joint>
  <link name="closedloop2_B"/>
  <joint name="closedloop2_B_frame" type="fixed"><parent link="leg2_upper"/><child link="closedloop2_B"/>
    <origin xyz="0 0 0"/></joint>
  <link name="closedloop3_A"/>
  <joint name="closedloop3_A_frame" type="fixed"><parent link="platform"/><child link="closedloop3_A"/>
    <origin xyz="-0.15000000000000005 -0.08660254037844384 0.0"/></joint>
  <link name="closedloop3_B"/>
  <joint name="closedloop3_B_frame" type="fixed"><parent link="leg3_upper"/><child link="closedloop3_B"/>
    <origin xyz="0 0 0"/></joint>
</robot>
