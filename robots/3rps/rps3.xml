<mujoco model="rps3">
  <!-- A 3-RPS parallel manipulator (Tsai's), written by psp3-noc: the tree of
       robot.urdf with s1 a ball joint, and two connects for the spherical joints of
       legs 2 and 3 (robots/3rps/README.md). -->
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option gravity="0 0 -9.81" timestep="0.0001" integrator="RK4" jacobian="dense">
    <flag contact="disable"/>
  </option>
  <default>
    <geom contype="0" conaffinity="0"/>
    <equality solref="0.002 1" solimp="0.9999 0.9999 0.001 0.5 2"/>
  </default>
  <worldbody>
    <body name="base">
      <inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>
      <geom name="base_plate" type="cylinder" size="0.25 0.005" pos="0 0 -0.005" rgba="0.35 0.35 0.38 1"/>
      <body name="leg1_lower" pos="0.2 0.0 0.0" quat="0.9903342737785115 0.0 -0.13870121188940066 0.0">
        <joint name="r1" type="hinge" axis="0 1 0" range="-0.7 0.7"/>
        <inertial pos="0.0 0.0 0.125" mass="0.8" diaginertia="0.004291666666666667 0.004291666666666667 0.00025000000000000006"/>
        <geom type="cylinder" size="0.025 0.125" pos="0 0 0.125" rgba="0.15 0.35 0.8 1"/>
        <body name="leg1_upper" pos="0 0 0.3640054944640259">
          <joint name="p1" type="slide" axis="0 0 1" range="-0.1 0.1"/>
          <inertial pos="0.0 0.0 -0.125" mass="0.3" diaginertia="0.00157 0.00157 1.5e-05"/>
          <geom type="cylinder" size="0.01 0.125" pos="0 0 -0.125" rgba="0.8 0.8 0.82 1"/>
          <body name="platform" quat="0.9903342737785115 0.0 0.13870121188940066 0.0">
            <joint name="s1" type="ball"/>
            <inertial pos="-0.1 0.0 0.0" mass="1.5" diaginertia="0.005412500000000001 0.005412500000000001 0.0108"/>
            <geom type="cylinder" size="0.12 0.005" pos="-0.1 0.0 0.0" rgba="0.2 0.7 0.3 1"/>
            <site name="platform_centre" pos="-0.1 0.0 0.0" size="0.005"/>
            <site name="loop_2_platform" pos="-0.15 0.08660254037844388 0.0" size="0.005"/>
            <site name="loop_3_platform" pos="-0.15000000000000005 -0.08660254037844384 0.0" size="0.005"/>
          </body>
        </body>
      </body>
      <body name="leg2_lower" pos="-0.09999999999999996 0.17320508075688776 0.0" quat="0.4951671368892558 0.12011877303190918 -0.06935060594470034 0.8576546393306042">
        <joint name="r2" type="hinge" axis="0 1 0" range="-0.7 0.7"/>
        <inertial pos="0.0 0.0 0.125" mass="0.8" diaginertia="0.004291666666666667 0.004291666666666667 0.00025000000000000006"/>
        <geom type="cylinder" size="0.025 0.125" pos="0 0 0.125" rgba="0.15 0.35 0.8 1"/>
        <body name="leg2_upper" pos="0 0 0.3640054944640259">
          <joint name="p2" type="slide" axis="0 0 1" range="-0.1 0.1"/>
          <inertial pos="0.0 0.0 -0.125" mass="0.3" diaginertia="0.00157 0.00157 1.5e-05"/>
          <geom type="cylinder" size="0.01 0.125" pos="0 0 -0.125" rgba="0.8 0.8 0.82 1"/>
          <site name="loop_2_leg" pos="0 0 0" size="0.005"/>
        </body>
      </body>
      <body name="leg3_lower" pos="-0.10000000000000009 -0.17320508075688767 0.0" quat="0.49516713688925545 -0.12011877303190922 -0.06935060594470031 -0.8576546393306043">
        <joint name="r3" type="hinge" axis="0 1 0" range="-0.7 0.7"/>
        <inertial pos="0.0 0.0 0.125" mass="0.8" diaginertia="0.004291666666666667 0.004291666666666667 0.00025000000000000006"/>
        <geom type="cylinder" size="0.025 0.125" pos="0 0 0.125" rgba="0.15 0.35 0.8 1"/>
        <body name="leg3_upper" pos="0 0 0.3640054944640259">
          <joint name="p3" type="slide" axis="0 0 1" range="-0.1 0.1"/>
          <inertial pos="0.0 0.0 -0.125" mass="0.3" diaginertia="0.00157 0.00157 1.5e-05"/>
          <geom type="cylinder" size="0.01 0.125" pos="0 0 -0.125" rgba="0.8 0.8 0.82 1"/>
          <site name="loop_3_leg" pos="0 0 0" size="0.005"/>
        </body>
      </body>
    </body>
  </worldbody>
  <equality>
    <connect name="loop_2" site1="loop_2_platform" site2="loop_2_leg"/>
    <connect name="loop_3" site1="loop_3_platform" site2="loop_3_leg"/>
  </equality>
  <actuator>
    <motor name="p1" joint="p1" gear="1" ctrlrange="-200.0 200.0"/>
    <motor name="p2" joint="p2" gear="1" ctrlrange="-200.0 200.0"/>
    <motor name="p3" joint="p3" gear="1" ctrlrange="-200.0 200.0"/>
  </actuator>
</mujoco>
