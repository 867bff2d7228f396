<?xml version="1.0" ?>
<!--
  The 3-PSP parallel manipulator of psp3-noc (SI units: m, kg, kg m^2, rad, N, m/s).
  psp3_spherical_cut.urdf, psp3_platform_cut.urdf and psp3_floating_cut.urdf are GENERATED
  by xacro from psp3.urdf.xacro with its default arguments: edit only the xacro, then
  regenerate them with
      python -c "from psp3_pin.model._urdf import regenerate; regenerate('urdf')"
  See urdf/README.md for the frames, the joint names, the cuts and where each number comes from.
-->
<robot name="psp3">
  <!-- Generated from psp3.urdf.xacro: the floating cut. Do not edit; see urdf/README.md. -->
  <!-- Colours of the viewer -->
  <material name="psp3_base">
    <color rgba="0.35 0.35 0.38 1.0"/>
  </material>
  <material name="psp3_rail">
    <color rgba="0.75 0.75 0.78 1.0"/>
  </material>
  <material name="psp3_slider">
    <color rgba="0.15 0.35 0.8 1.0"/>
  </material>
  <material name="psp3_joint">
    <color rgba="0.85 0.15 0.15 1.0"/>
  </material>
  <material name="psp3_collar">
    <color rgba="0.95 0.6 0.1 1.0"/>
  </material>
  <material name="psp3_platform">
    <color rgba="0.2 0.7 0.3 1.0"/>
  </material>
  <!-- The base {B}: base plate (top face at z = 0) and the three rails -->
  <link name="base">
    <visual name="base_plate">
      <origin rpy="0 0 0" xyz="0 0 -0.01"/>
      <geometry>
        <cylinder length="0.02" radius="0.25"/>
      </geometry>
      <material name="psp3_base"/>
    </visual>
    <collision name="base_plate">
      <origin rpy="0 0 0" xyz="0 0 -0.01"/>
      <geometry>
        <cylinder length="0.02" radius="0.25"/>
      </geometry>
    </collision>
    <visual name="rail1">
      <origin rpy="0 0 0" xyz="0.18 0.0 0.5"/>
      <geometry>
        <cylinder length="1.0" radius="0.008"/>
      </geometry>
      <material name="psp3_rail"/>
    </visual>
    <collision name="rail1">
      <origin rpy="0 0 0" xyz="0.18 0.0 0.5"/>
      <geometry>
        <cylinder length="1.0" radius="0.008"/>
      </geometry>
    </collision>
    <visual name="rail2">
      <origin rpy="0 0 0" xyz="-0.08999999999999996 0.15588457268119896 0.5"/>
      <geometry>
        <cylinder length="1.0" radius="0.008"/>
      </geometry>
      <material name="psp3_rail"/>
    </visual>
    <collision name="rail2">
      <origin rpy="0 0 0" xyz="-0.08999999999999996 0.15588457268119896 0.5"/>
      <geometry>
        <cylinder length="1.0" radius="0.008"/>
      </geometry>
    </collision>
    <visual name="rail3">
      <origin rpy="0 0 0" xyz="-0.09000000000000008 -0.1558845726811989 0.5"/>
      <geometry>
        <cylinder length="1.0" radius="0.008"/>
      </geometry>
      <material name="psp3_rail"/>
    </visual>
    <collision name="rail3">
      <origin rpy="0 0 0" xyz="-0.09000000000000008 -0.1558845726811989 0.5"/>
      <geometry>
        <cylinder length="1.0" radius="0.008"/>
      </geometry>
    </collision>
  </link>
  <joint name="a1" type="prismatic">
    <parent link="base"/>
    <child link="slider1"/>
    <origin rpy="0 0 0" xyz="0.18 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit effort="500.0" lower="0.2" upper="0.8" velocity="2.0"/>
  </joint>
  <link name="slider1">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0" iyz="0.0" izz="0.0"/>
    </inertial>
    <visual name="slider1">
      <origin rpy="0 0 0" xyz="0 0 -0.057"/>
      <geometry>
        <box size="0.05 0.05 0.07"/>
      </geometry>
      <material name="psp3_slider"/>
    </visual>
    <collision name="slider1">
      <origin rpy="0 0 0" xyz="0 0 -0.057"/>
      <geometry>
        <box size="0.05 0.05 0.07"/>
      </geometry>
    </collision>
  </link>
  <joint name="a2" type="prismatic">
    <parent link="base"/>
    <child link="slider2"/>
    <origin rpy="0 0 0" xyz="-0.08999999999999996 0.15588457268119896 0.0"/>
    <axis xyz="0 0 1"/>
    <limit effort="500.0" lower="0.2" upper="0.8" velocity="2.0"/>
  </joint>
  <link name="slider2">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0" iyz="0.0" izz="0.0"/>
    </inertial>
    <visual name="slider2">
      <origin rpy="0 0 0" xyz="0 0 -0.057"/>
      <geometry>
        <box size="0.05 0.05 0.07"/>
      </geometry>
      <material name="psp3_slider"/>
    </visual>
    <collision name="slider2">
      <origin rpy="0 0 0" xyz="0 0 -0.057"/>
      <geometry>
        <box size="0.05 0.05 0.07"/>
      </geometry>
    </collision>
  </link>
  <joint name="a3" type="prismatic">
    <parent link="base"/>
    <child link="slider3"/>
    <origin rpy="0 0 0" xyz="-0.09000000000000008 -0.1558845726811989 0.0"/>
    <axis xyz="0 0 1"/>
    <limit effort="500.0" lower="0.2" upper="0.8" velocity="2.0"/>
  </joint>
  <link name="slider3">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0" iyz="0.0" izz="0.0"/>
    </inertial>
    <visual name="slider3">
      <origin rpy="0 0 0" xyz="0 0 -0.057"/>
      <geometry>
        <box size="0.05 0.05 0.07"/>
      </geometry>
      <material name="psp3_slider"/>
    </visual>
    <collision name="slider3">
      <origin rpy="0 0 0" xyz="0 0 -0.057"/>
      <geometry>
        <box size="0.05 0.05 0.07"/>
      </geometry>
    </collision>
  </link>
  <joint name="platform_free" type="floating">
    <parent link="base"/>
    <child link="platform"/>
    <origin rpy="0 0 0" xyz="0 0 0"/>
  </joint>
  <link name="platform">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.005655" ixy="0.0" ixz="0.0" iyy="0.005655" iyz="0.0" izz="0.01131"/>
    </inertial>
    <visual name="hub">
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <cylinder length="0.02" radius="0.045"/>
      </geometry>
      <material name="psp3_platform"/>
    </visual>
    <collision name="hub">
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <cylinder length="0.02" radius="0.045"/>
      </geometry>
    </collision>
    <visual name="arm1">
      <origin rpy="0.0 1.5707963267948966 0.0" xyz="0.175 0.0 0.0"/>
      <geometry>
        <cylinder length="0.35" radius="0.008"/>
      </geometry>
      <material name="psp3_platform"/>
    </visual>
    <collision name="arm1">
      <origin rpy="0.0 1.5707963267948966 0.0" xyz="0.175 0.0 0.0"/>
      <geometry>
        <cylinder length="0.35" radius="0.008"/>
      </geometry>
    </collision>
    <visual name="arm2">
      <origin rpy="0.0 1.5707963267948966 2.0943951023931953" xyz="-0.08749999999999995 0.15155444566227677 0.0"/>
      <geometry>
        <cylinder length="0.35" radius="0.008"/>
      </geometry>
      <material name="psp3_platform"/>
    </visual>
    <collision name="arm2">
      <origin rpy="0.0 1.5707963267948966 2.0943951023931953" xyz="-0.08749999999999995 0.15155444566227677 0.0"/>
      <geometry>
        <cylinder length="0.35" radius="0.008"/>
      </geometry>
    </collision>
    <visual name="arm3">
      <origin rpy="0.0 1.5707963267948966 4.1887902047863905" xyz="-0.08750000000000008 -0.15155444566227672 0.0"/>
      <geometry>
        <cylinder length="0.35" radius="0.008"/>
      </geometry>
      <material name="psp3_platform"/>
    </visual>
    <collision name="arm3">
      <origin rpy="0.0 1.5707963267948966 4.1887902047863905" xyz="-0.08750000000000008 -0.15155444566227672 0.0"/>
      <geometry>
        <cylinder length="0.35" radius="0.008"/>
      </geometry>
    </collision>
  </link>
  <joint name="b1" type="prismatic">
    <parent link="platform"/>
    <child link="collar1"/>
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit effort="500.0" lower="0.05" upper="0.35" velocity="2.0"/>
  </joint>
  <link name="collar1">
    <visual name="ball1">
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <sphere radius="0.022"/>
      </geometry>
      <material name="psp3_joint"/>
    </visual>
    <collision name="ball1">
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <sphere radius="0.022"/>
      </geometry>
    </collision>
    <visual name="collar1">
      <origin rpy="0.0 1.5707963267948966 0.0" xyz="0 0 0"/>
      <geometry>
        <cylinder length="0.08" radius="0.014"/>
      </geometry>
      <material name="psp3_collar"/>
    </visual>
    <collision name="collar1">
      <origin rpy="0.0 1.5707963267948966 0.0" xyz="0 0 0"/>
      <geometry>
        <cylinder length="0.08" radius="0.014"/>
      </geometry>
    </collision>
  </link>
  <joint name="b2" type="prismatic">
    <parent link="platform"/>
    <child link="collar2"/>
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <axis xyz="-0.4999999999999998 0.8660254037844387 0.0"/>
    <limit effort="500.0" lower="0.05" upper="0.35" velocity="2.0"/>
  </joint>
  <link name="collar2">
    <visual name="ball2">
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <sphere radius="0.022"/>
      </geometry>
      <material name="psp3_joint"/>
    </visual>
    <collision name="ball2">
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <sphere radius="0.022"/>
      </geometry>
    </collision>
    <visual name="collar2">
      <origin rpy="0.0 1.5707963267948966 2.0943951023931953" xyz="0 0 0"/>
      <geometry>
        <cylinder length="0.08" radius="0.014"/>
      </geometry>
      <material name="psp3_collar"/>
    </visual>
    <collision name="collar2">
      <origin rpy="0.0 1.5707963267948966 2.0943951023931953" xyz="0 0 0"/>
      <geometry>
        <cylinder length="0.08" radius="0.014"/>
      </geometry>
    </collision>
  </link>
  <joint name="b3" type="prismatic">
    <parent link="platform"/>
    <child link="collar3"/>
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <axis xyz="-0.5000000000000004 -0.8660254037844384 0.0"/>
    <limit effort="500.0" lower="0.05" upper="0.35" velocity="2.0"/>
  </joint>
  <link name="collar3">
    <visual name="ball3">
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <sphere radius="0.022"/>
      </geometry>
      <material name="psp3_joint"/>
    </visual>
    <collision name="ball3">
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <sphere radius="0.022"/>
      </geometry>
    </collision>
    <visual name="collar3">
      <origin rpy="0.0 1.5707963267948966 4.1887902047863905" xyz="0 0 0"/>
      <geometry>
        <cylinder length="0.08" radius="0.014"/>
      </geometry>
      <material name="psp3_collar"/>
    </visual>
    <collision name="collar3">
      <origin rpy="0.0 1.5707963267948966 4.1887902047863905" xyz="0 0 0"/>
      <geometry>
        <cylinder length="0.08" radius="0.014"/>
      </geometry>
    </collision>
  </link>
  <joint name="loop_1_point_1_joint" type="fixed">
    <parent link="collar1"/>
    <child link="loop_1_point_1"/>
    <origin rpy="0 0 0" xyz="0 0 0"/>
  </joint>
  <link name="loop_1_point_1"/>
  <joint name="loop_1_point_2_joint" type="fixed">
    <parent link="slider1"/>
    <child link="loop_1_point_2"/>
    <origin rpy="0 0 0" xyz="0 0 0"/>
  </joint>
  <link name="loop_1_point_2"/>
  <joint name="loop_2_point_1_joint" type="fixed">
    <parent link="collar2"/>
    <child link="loop_2_point_1"/>
    <origin rpy="0 0 0" xyz="0 0 0"/>
  </joint>
  <link name="loop_2_point_1"/>
  <joint name="loop_2_point_2_joint" type="fixed">
    <parent link="slider2"/>
    <child link="loop_2_point_2"/>
    <origin rpy="0 0 0" xyz="0 0 0"/>
  </joint>
  <link name="loop_2_point_2"/>
  <joint name="loop_3_point_1_joint" type="fixed">
    <parent link="collar3"/>
    <child link="loop_3_point_1"/>
    <origin rpy="0 0 0" xyz="0 0 0"/>
  </joint>
  <link name="loop_3_point_1"/>
  <joint name="loop_3_point_2_joint" type="fixed">
    <parent link="slider3"/>
    <child link="loop_3_point_2"/>
    <origin rpy="0 0 0" xyz="0 0 0"/>
  </joint>
  <link name="loop_3_point_2"/>
</robot>
