<?xml version="1.0" encoding="utf-8"?>
<!--
  The 3-PSP parallel manipulator of psp3-noc (SI units: m, kg, kg m^2, rad, N, m/s).
  psp3_spherical_cut.urdf, psp3_platform_cut.urdf and psp3_floating_cut.urdf are GENERATED
  by xacro from psp3.urdf.xacro with its default arguments: edit only the xacro, then
  regenerate them with
      python -c "from psp3_pin.model._urdf import regenerate; regenerate('urdf')"
  See urdf/README.md for the frames, the joint names, the cuts and where each number comes from.
-->
<robot name="psp3" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <!--
    psp3.urdf.xacro: the one source of the robot's URDF; this comment and the arguments below are
    consumed by xacro and do not appear in the generated files.
    psp3_pin._urdf.urdf_string(params, cut) expands it for any Psp3Params.

    URDF has no loops, so the mechanism is written as a tree that is cut open:
      cut:=spherical  leg 1 complete; the spherical joints of legs 2 and 3 are cut
                      (9 joints, point closures loop_<i>_point_1/2, i = 2, 3)
      cut:=platform   three complete legs, the platform is cut into platform1..3
                      (15 joints, weld closures loop_<i>_frame_1/2, i = 2, 3)
      cut:=floating   all three spherical joints are cut; the platform is a free body on a
                      URDF `floating` joint platform_free (Pinocchio: a free-flyer, nq 7, nv 6)
                      (7 joints, nq = 13, nv = 12, point closures loop_<i>_point_1/2, i = 1..3)
    Any other value of cut makes xacro fail.

    Arguments (SI units: m, kg, kg m^2, rad, N, m/s; defaults = the paper's example):
      r1 r2 r3                      rail radii r_i [m]
      g1 g2 g3                      rail angles g_i about z of {B} [rad]
      alpha1 alpha2 alpha3          platform arm angles alpha_i in {T} [rad]
      slider_mass                   mass of each slider, centre of mass at S_i [kg]
      platform_mass                 mass of the platform, centre of mass at P [kg]
      ixx iyy izz ixy ixz iyz       platform inertia about P in {T} [kg m^2]
      a_lower a_upper               limits of the actuated joints a_i [m]
      angle_limit                   |theta_i|, |phi_i|, |lambda_i| <= angle_limit [rad]
      b_lower b_upper               limits of the passive joints b_i [m]
      effort velocity               effort [N or N m] and velocity [m/s or rad/s] limits (all joints)
      vis_*                         sizes of the visual/collision primitives [m] (example values)

    Frames: every joint origin is aligned with the base axes (no rotation); the arm directions
    e_i = (cos alpha_i, sin alpha_i, 0) enter only through the axes of the prismatic joints b_i.
  -->
  <xacro:arg name="cut" default="spherical"/>

  <xacro:arg name="r1" default="0.18"/>
  <xacro:arg name="r2" default="0.18"/>
  <xacro:arg name="r3" default="0.18"/>
  <xacro:arg name="g1" default="0.0"/>
  <xacro:arg name="g2" default="${2.0 * pi / 3.0}"/>
  <xacro:arg name="g3" default="${4.0 * pi / 3.0}"/>
  <xacro:arg name="alpha1" default="0.0"/>
  <xacro:arg name="alpha2" default="${2.0 * pi / 3.0}"/>
  <xacro:arg name="alpha3" default="${4.0 * pi / 3.0}"/>

  <xacro:arg name="slider_mass" default="0.5"/>
  <xacro:arg name="platform_mass" default="1.0"/>
  <xacro:arg name="ixx" default="0.005655"/>
  <xacro:arg name="iyy" default="0.005655"/>
  <xacro:arg name="izz" default="0.01131"/>
  <xacro:arg name="ixy" default="0.0"/>
  <xacro:arg name="ixz" default="0.0"/>
  <xacro:arg name="iyz" default="0.0"/>

  <xacro:arg name="a_lower" default="0.2"/>
  <xacro:arg name="a_upper" default="0.8"/>
  <xacro:arg name="angle_limit" default="0.7853981633974483"/>
  <xacro:arg name="b_lower" default="0.05"/>
  <xacro:arg name="b_upper" default="0.35"/>
  <xacro:arg name="effort" default="500.0"/>
  <xacro:arg name="velocity" default="2.0"/>

  <xacro:arg name="vis_rail_length" default="1.0"/>
  <xacro:arg name="vis_rail_radius" default="0.008"/>
  <xacro:arg name="vis_plate_margin" default="0.07"/>
  <xacro:arg name="vis_plate_thickness" default="0.02"/>
  <xacro:arg name="vis_slider_size" default="0.05"/>
  <xacro:arg name="vis_slider_height" default="0.07"/>
  <xacro:arg name="vis_sphere_radius" default="0.022"/>
  <xacro:arg name="vis_collar_radius" default="0.014"/>
  <xacro:arg name="vis_collar_length" default="0.08"/>
  <xacro:arg name="vis_arm_radius" default="0.008"/>
  <xacro:arg name="vis_arm_length" default="$(arg b_upper)"/>
  <xacro:arg name="vis_hub_radius" default="0.045"/>
  <xacro:arg name="vis_hub_thickness" default="0.02"/>

  <xacro:property name="cut" value="$(arg cut)"/>
  <xacro:unless value="${cut in ('spherical', 'platform', 'floating')}">
    ${xacro.fatal('psp3.urdf.xacro: invalid cut:=' + str(cut) + '; expected "spherical", "platform" or "floating"')}
  </xacro:unless>

  <!-- xacro:eval-comments -->
  <!-- Generated from psp3.urdf.xacro: the ${cut} cut. Do not edit; see urdf/README.md. -->

  <xacro:property name="slider_mass" value="$(arg slider_mass)"/>
  <xacro:property name="angle_limit" value="$(arg angle_limit)"/>
  <xacro:property name="effort" value="$(arg effort)"/>
  <xacro:property name="velocity" value="$(arg velocity)"/>
  <xacro:property name="rail_length" value="$(arg vis_rail_length)"/>
  <xacro:property name="slider_height" value="$(arg vis_slider_height)"/>
  <xacro:property name="sphere_radius" value="$(arg vis_sphere_radius)"/>
  <xacro:property name="arm_length" value="$(arg vis_arm_length)"/>
  <xacro:property name="arm_radius" value="$(arg vis_arm_radius)"/>
  <xacro:property name="plate_radius"
                  value="${max(float(xacro.arg('r1')), float(xacro.arg('r2')), float(xacro.arg('r3'))) + float(xacro.arg('vis_plate_margin'))}"/>
  <xacro:property name="plate_thickness" value="$(arg vis_plate_thickness)"/>

  <!-- Colours of the viewer -->
  <material name="psp3_base"><color rgba="0.35 0.35 0.38 1.0"/></material>
  <material name="psp3_rail"><color rgba="0.75 0.75 0.78 1.0"/></material>
  <material name="psp3_slider"><color rgba="0.15 0.35 0.8 1.0"/></material>
  <material name="psp3_joint"><color rgba="0.85 0.15 0.15 1.0"/></material>
  <material name="psp3_collar"><color rgba="0.95 0.6 0.1 1.0"/></material>
  <material name="psp3_platform"><color rgba="0.2 0.7 0.3 1.0"/></material>

  <!-- One primitive as both a visual (coloured) and a collision geometry -->
  <xacro:macro name="shape" params="name xyz rpy material *geometry">
    <visual name="${name}">
      <origin xyz="${xyz}" rpy="${rpy}"/>
      <xacro:insert_block name="geometry"/>
      <material name="${material}"/>
    </visual>
    <collision name="${name}">
      <origin xyz="${xyz}" rpy="${rpy}"/>
      <xacro:insert_block name="geometry"/>
    </collision>
  </xacro:macro>

  <xacro:macro name="limit" params="lower upper">
    <limit lower="${lower}" upper="${upper}" effort="${effort}" velocity="${velocity}"/>
  </xacro:macro>

  <!-- Rail i: a vertical rod from z = 0 to the rail length through V_i (a visual of the base) -->
  <xacro:macro name="rail" params="i r g">
    <xacro:shape name="rail${i}" xyz="${r * cos(g)} ${r * sin(g)} ${rail_length / 2.0}"
                 rpy="0 0 0" material="psp3_rail">
      <geometry><cylinder radius="$(arg vis_rail_radius)" length="${rail_length}"/></geometry>
    </xacro:shape>
  </xacro:macro>

  <!-- Actuated joint a_i (axis z, origin V_i) and slider i (its mass at S_i, zero inertia);
       the slider block is drawn just below the ball of the spherical joint -->
  <xacro:macro name="slider_leg" params="i r g">
    <joint name="a${i}" type="prismatic">
      <parent link="base"/>
      <child link="slider${i}"/>
      <origin xyz="${r * cos(g)} ${r * sin(g)} 0.0" rpy="0 0 0"/>
      <axis xyz="0 0 1"/>
      <xacro:limit lower="$(arg a_lower)" upper="$(arg a_upper)"/>
    </joint>
    <link name="slider${i}">
      <inertial>
        <origin xyz="0 0 0" rpy="0 0 0"/>
        <mass value="${slider_mass}"/>
        <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0" iyz="0.0" izz="0.0"/>
      </inertial>
      <xacro:shape name="slider${i}" xyz="0 0 ${-(slider_height / 2.0 + sphere_radius)}"
                   rpy="0 0 0" material="psp3_slider">
        <geometry>
          <box size="$(arg vis_slider_size) $(arg vis_slider_size) ${slider_height}"/>
        </geometry>
      </xacro:shape>
    </link>
  </xacro:macro>

  <!-- Collar i (massless) at S_i: the spherical joint's ball and the sleeve on arm i -->
  <xacro:macro name="collar" params="i alpha">
    <link name="collar${i}">
      <xacro:shape name="ball${i}" xyz="0 0 0" rpy="0 0 0" material="psp3_joint">
        <geometry><sphere radius="${sphere_radius}"/></geometry>
      </xacro:shape>
      <xacro:shape name="collar${i}" xyz="0 0 0" rpy="0.0 ${pi / 2.0} ${alpha}"
                   material="psp3_collar">
        <geometry>
          <cylinder radius="$(arg vis_collar_radius)" length="$(arg vis_collar_length)"/>
        </geometry>
      </xacro:shape>
    </link>
  </xacro:macro>

  <!-- Spherical joint i at S_i: theta_i (x), phi_i (y), lambda_i (z), massless links between -->
  <xacro:macro name="spherical_joint" params="i">
    <joint name="theta${i}" type="revolute">
      <parent link="slider${i}"/>
      <child link="sph${i}_x"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <axis xyz="1 0 0"/>
      <xacro:limit lower="${-angle_limit}" upper="${angle_limit}"/>
    </joint>
    <link name="sph${i}_x"/>
    <joint name="phi${i}" type="revolute">
      <parent link="sph${i}_x"/>
      <child link="sph${i}_y"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <axis xyz="0 1 0"/>
      <xacro:limit lower="${-angle_limit}" upper="${angle_limit}"/>
    </joint>
    <link name="sph${i}_y"/>
    <joint name="lambda${i}" type="revolute">
      <parent link="sph${i}_y"/>
      <child link="collar${i}"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <axis xyz="0 0 1"/>
      <xacro:limit lower="${-angle_limit}" upper="${angle_limit}"/>
    </joint>
  </xacro:macro>

  <!-- Passive joint b_i along arm i: axis sign * e_i, e_i = (cos alpha_i, sin alpha_i, 0) -->
  <xacro:macro name="arm_joint" params="i alpha sign parent child">
    <joint name="b${i}" type="prismatic">
      <parent link="${parent}"/>
      <child link="${child}"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <axis xyz="${sign * cos(alpha)} ${sign * sin(alpha)} 0.0"/>
      <xacro:limit lower="$(arg b_lower)" upper="$(arg b_upper)"/>
    </joint>
  </xacro:macro>

  <!-- A leg from the base to its collar: a_i, slider i, spherical joint i, collar i -->
  <xacro:macro name="leg" params="i r g alpha">
    <xacro:slider_leg i="${i}" r="${r}" g="${g}"/>
    <xacro:spherical_joint i="${i}"/>
    <xacro:collar i="${i}" alpha="${alpha}"/>
  </xacro:macro>

  <!-- Platform arm i: a rod from P along e_i -->
  <xacro:macro name="arm" params="i alpha">
    <xacro:shape name="arm${i}"
                 xyz="${arm_length / 2.0 * cos(alpha)} ${arm_length / 2.0 * sin(alpha)} 0.0"
                 rpy="0.0 ${pi / 2.0} ${alpha}" material="psp3_platform">
      <geometry><cylinder radius="${arm_radius}" length="${arm_length}"/></geometry>
    </xacro:shape>
  </xacro:macro>

  <!-- The platform {T} at P: mass and inertia about P, hub and three arms -->
  <xacro:macro name="platform_body" params="name">
    <link name="${name}">
      <inertial>
        <origin xyz="0 0 0" rpy="0 0 0"/>
        <mass value="$(arg platform_mass)"/>
        <inertia ixx="$(arg ixx)" ixy="$(arg ixy)" ixz="$(arg ixz)"
                 iyy="$(arg iyy)" iyz="$(arg iyz)" izz="$(arg izz)"/>
      </inertial>
      <xacro:shape name="hub" xyz="0 0 0" rpy="0 0 0" material="psp3_platform">
        <geometry>
          <cylinder radius="$(arg vis_hub_radius)" length="$(arg vis_hub_thickness)"/>
        </geometry>
      </xacro:shape>
      <xacro:arm i="1" alpha="$(arg alpha1)"/>
      <xacro:arm i="2" alpha="$(arg alpha2)"/>
      <xacro:arm i="3" alpha="$(arg alpha3)"/>
    </link>
  </xacro:macro>

  <!-- A closure frame: a massless link fixed to its parent with a zero origin -->
  <xacro:macro name="closure_frame" params="name parent">
    <joint name="${name}_joint" type="fixed">
      <parent link="${parent}"/>
      <child link="${name}"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
    </joint>
    <link name="${name}"/>
  </xacro:macro>

  <!-- The base {B}: base plate (top face at z = 0) and the three rails -->
  <link name="base">
    <xacro:shape name="base_plate" xyz="0 0 ${-plate_thickness / 2.0}" rpy="0 0 0"
                 material="psp3_base">
      <geometry><cylinder radius="${plate_radius}" length="${plate_thickness}"/></geometry>
    </xacro:shape>
    <xacro:rail i="1" r="$(arg r1)" g="$(arg g1)"/>
    <xacro:rail i="2" r="$(arg r2)" g="$(arg g2)"/>
    <xacro:rail i="3" r="$(arg r3)" g="$(arg g3)"/>
  </link>

  <xacro:if value="${cut == 'spherical'}">
    <!-- Spherical cut: leg 1 complete; legs 2 and 3 cut at their spherical joints -->
    <xacro:leg i="1" r="$(arg r1)" g="$(arg g1)" alpha="$(arg alpha1)"/>
    <xacro:arm_joint i="1" alpha="$(arg alpha1)" sign="-1.0" parent="collar1" child="platform"/>
    <xacro:platform_body name="platform"/>
    <xacro:arm_joint i="2" alpha="$(arg alpha2)" sign="1.0" parent="platform" child="collar2"/>
    <xacro:collar i="2" alpha="$(arg alpha2)"/>
    <xacro:arm_joint i="3" alpha="$(arg alpha3)" sign="1.0" parent="platform" child="collar3"/>
    <xacro:collar i="3" alpha="$(arg alpha3)"/>
    <xacro:slider_leg i="2" r="$(arg r2)" g="$(arg g2)"/>
    <xacro:slider_leg i="3" r="$(arg r3)" g="$(arg g3)"/>
    <xacro:closure_frame name="loop_2_point_1" parent="collar2"/>
    <xacro:closure_frame name="loop_2_point_2" parent="slider2"/>
    <xacro:closure_frame name="loop_3_point_1" parent="collar3"/>
    <xacro:closure_frame name="loop_3_point_2" parent="slider3"/>
  </xacro:if>

  <xacro:if value="${cut == 'platform'}">
    <!-- Platform cut: three complete legs; platform1 has the mass, platform2/3 are massless -->
    <xacro:leg i="1" r="$(arg r1)" g="$(arg g1)" alpha="$(arg alpha1)"/>
    <xacro:arm_joint i="1" alpha="$(arg alpha1)" sign="-1.0" parent="collar1" child="platform1"/>
    <xacro:platform_body name="platform1"/>
    <xacro:leg i="2" r="$(arg r2)" g="$(arg g2)" alpha="$(arg alpha2)"/>
    <xacro:arm_joint i="2" alpha="$(arg alpha2)" sign="-1.0" parent="collar2" child="platform2"/>
    <link name="platform2"/>
    <xacro:leg i="3" r="$(arg r3)" g="$(arg g3)" alpha="$(arg alpha3)"/>
    <xacro:arm_joint i="3" alpha="$(arg alpha3)" sign="-1.0" parent="collar3" child="platform3"/>
    <link name="platform3"/>
    <xacro:closure_frame name="loop_2_frame_1" parent="platform1"/>
    <xacro:closure_frame name="loop_2_frame_2" parent="platform2"/>
    <xacro:closure_frame name="loop_3_frame_1" parent="platform1"/>
    <xacro:closure_frame name="loop_3_frame_2" parent="platform3"/>
  </xacro:if>

  <xacro:if value="${cut == 'floating'}">
    <!-- Floating cut: the three spherical joints are cut; the platform is a free body -->
    <xacro:slider_leg i="1" r="$(arg r1)" g="$(arg g1)"/>
    <xacro:slider_leg i="2" r="$(arg r2)" g="$(arg g2)"/>
    <xacro:slider_leg i="3" r="$(arg r3)" g="$(arg g3)"/>
    <joint name="platform_free" type="floating">
      <parent link="base"/>
      <child link="platform"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
    </joint>
    <xacro:platform_body name="platform"/>
    <xacro:arm_joint i="1" alpha="$(arg alpha1)" sign="1.0" parent="platform" child="collar1"/>
    <xacro:collar i="1" alpha="$(arg alpha1)"/>
    <xacro:arm_joint i="2" alpha="$(arg alpha2)" sign="1.0" parent="platform" child="collar2"/>
    <xacro:collar i="2" alpha="$(arg alpha2)"/>
    <xacro:arm_joint i="3" alpha="$(arg alpha3)" sign="1.0" parent="platform" child="collar3"/>
    <xacro:collar i="3" alpha="$(arg alpha3)"/>
    <xacro:closure_frame name="loop_1_point_1" parent="collar1"/>
    <xacro:closure_frame name="loop_1_point_2" parent="slider1"/>
    <xacro:closure_frame name="loop_2_point_1" parent="collar2"/>
    <xacro:closure_frame name="loop_2_point_2" parent="slider2"/>
    <xacro:closure_frame name="loop_3_point_1" parent="collar3"/>
    <xacro:closure_frame name="loop_3_point_2" parent="slider3"/>
  </xacro:if>

</robot>
