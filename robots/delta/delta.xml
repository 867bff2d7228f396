<mujoco model="delta">
  <!-- The Delta of delta.urdf (robots/delta/README.md) as one MuJoCo tree under the root
       body "base"; the closures of delta.yaml as connects between sites. -->
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option gravity="0 0 -9.81" timestep="0.0001" integrator="RK4" jacobian="dense">
    <flag contact="disable"/>
  </option>
  <default>
    <geom contype="0" conaffinity="0"/>
    <equality solref="0.002 1.0" solimp="0.9999 0.9999 0.001 0.5 2.0"/>
  </default>
  <worldbody>
    <body name="base">
      <inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>
      <geom name="base_plate" type="cylinder" size="0.12000000000000001 0.005" pos="0 0 0.01" rgba="0.35 0.35 0.38 1"/>
      <body name="arm1" pos="0.1 0.0 0.0" quat="0.9659258262890683 0.0 0.2588190451025207 0.0">
        <joint name="theta1" type="hinge" axis="0 1 0"/>
        <inertial pos="0.05 0.0 0.0" mass="0.08" diaginertia="2.88e-06 6.810666667e-05 6.810666667e-05"/>
        <geom type="capsule" size="0.006" fromto="0 0 0 0.1 0 0" rgba="0.15 0.35 0.8 1"/>
        <body name="upper1" pos="0.1 0 0" quat="0.6060995829498272 0.0 0.7953887700665917 0.0">
          <joint name="elbow1" type="hinge" axis="0 1 0"/>
          <inertial pos="0.0 0.0 0.0" mass="0.01" diaginertia="2.123333333e-06 8e-08 2.123333333e-06"/>
          <geom type="capsule" size="0.004" fromto="0 -0.025 0 0 0.025 0" rgba="0.8 0.8 0.8 1"/>
          <body name="rod1a" pos="0 0.025 0">
            <joint name="rod1a" type="hinge" axis="0 0 1"/>
            <inertial pos="0.11 0.0 0.0" mass="0.015" diaginertia="1.35e-07 6.05675e-05 6.05675e-05"/>
            <geom type="capsule" size="0.003" fromto="0 0 0 0.22 0 0" rgba="0.2 0.2 0.2 1"/>
            <body name="lower1" pos="0.22 0 0">
              <joint name="lower1" type="hinge" axis="0 0 1"/>
              <inertial pos="0.0 -0.025 0.0" mass="0.01" diaginertia="2.123333333e-06 8e-08 2.123333333e-06"/>
              <geom type="capsule" size="0.004" fromto="0 0 0 0 -0.05 0" rgba="0.8 0.8 0.8 1"/>
              <site name="lower1_corner" pos="0.0 -0.05 0.0" size="0.003"/>
              <body name="platform" pos="0 -0.025 0" quat="-0.3795854785203679 0.0 0.9251566702437287 0.0">
                <joint name="wrist1" type="hinge" axis="0 1 0"/>
                <inertial pos="-0.03 -0.0 -0.0" mass="0.1" diaginertia="4.083333333e-05 4.083333333e-05 8e-05"/>
                <geom type="cylinder" size="0.04 0.005" pos="-0.03 -0.0 -0.0" rgba="0.2 0.7 0.3 1"/>
                <site name="tcp" pos="-0.03 -0.0 -0.0" size="0.003"/>
                <site name="platform_hinge2a" pos="-0.06665063509461096 0.013480762113533164 0.0" size="0.003"/>
                <site name="platform_hinge2b" pos="-0.02334936490538902 0.03848076211353316 0.0" size="0.003"/>
                <site name="platform_hinge3a" pos="-0.023349364905389053 -0.03848076211353316 0.0" size="0.003"/>
                <site name="platform_hinge3b" pos="-0.06665063509461097 -0.013480762113533138 0.0" size="0.003"/>
              </body>
            </body>
          </body>
          <body name="rod1b" pos="0 -0.025 0">
            <joint name="rod1b" type="hinge" axis="0 0 1"/>
            <inertial pos="0.11 0.0 0.0" mass="0.015" diaginertia="1.35e-07 6.05675e-05 6.05675e-05"/>
            <geom type="capsule" size="0.003" fromto="0 0 0 0.22 0 0" rgba="0.2 0.2 0.2 1"/>
            <site name="rod1b_end" pos="0.22 0.0 0.0" size="0.003"/>
          </body>
        </body>
      </body>
      <body name="arm2" pos="-0.04999999999999998 0.08660254037844388 0.0" quat="0.48296291314453416 -0.2241438680420133 0.12940952255126037 0.8365163037378079">
        <joint name="theta2" type="hinge" axis="0 1 0"/>
        <inertial pos="0.05 0.0 0.0" mass="0.08" diaginertia="2.88e-06 6.810666667e-05 6.810666667e-05"/>
        <geom type="capsule" size="0.006" fromto="0 0 0 0.1 0 0" rgba="0.15 0.35 0.8 1"/>
        <body name="upper2" pos="0.1 0 0" quat="0.6060995829498272 -4.6015430574758974e-18 0.7953887700665917 -1.0666522076627678e-17">
          <joint name="elbow2" type="hinge" axis="0 1 0"/>
          <inertial pos="0.0 0.0 0.0" mass="0.01" diaginertia="2.123333333e-06 8e-08 2.123333333e-06"/>
          <geom type="capsule" size="0.004" fromto="0 -0.025 0 0 0.025 0" rgba="0.8 0.8 0.8 1"/>
          <body name="rod2a" pos="0 0.025 0">
            <joint name="rod2a" type="hinge" axis="0 0 1"/>
            <inertial pos="0.11 0.0 0.0" mass="0.015" diaginertia="1.35e-07 6.05675e-05 6.05675e-05"/>
            <geom type="capsule" size="0.003" fromto="0 0 0 0.22 0 0" rgba="0.2 0.2 0.2 1"/>
            <body name="lower2" pos="0.22 0 0">
              <joint name="lower2" type="hinge" axis="0 0 1"/>
              <inertial pos="0.0 -0.025 0.0" mass="0.01" diaginertia="2.123333333e-06 8e-08 2.123333333e-06"/>
              <geom type="capsule" size="0.004" fromto="0 0 0 0 -0.05 0" rgba="0.8 0.8 0.8 1"/>
              <site name="lower2_corner" pos="0.0 -0.05 0.0" size="0.003"/>
              <site name="lower2_hingea" pos="0.0 0.0 0.0" size="0.003"/>
              <site name="lower2_hingeb" pos="0.0 -0.05 0.0" size="0.003"/>
            </body>
          </body>
          <body name="rod2b" pos="0 -0.025 0">
            <joint name="rod2b" type="hinge" axis="0 0 1"/>
            <inertial pos="0.11 0.0 0.0" mass="0.015" diaginertia="1.35e-07 6.05675e-05 6.05675e-05"/>
            <geom type="capsule" size="0.003" fromto="0 0 0 0.22 0 0" rgba="0.2 0.2 0.2 1"/>
            <site name="rod2b_end" pos="0.22 0.0 0.0" size="0.003"/>
          </body>
        </body>
      </body>
      <body name="arm3" pos="-0.050000000000000044 -0.08660254037844384 0.0" quat="-0.4829629131445339 -0.22414386804201336 -0.1294095225512603 0.836516303737808">
        <joint name="theta3" type="hinge" axis="0 1 0"/>
        <inertial pos="0.05 0.0 0.0" mass="0.08" diaginertia="2.88e-06 6.810666667e-05 6.810666667e-05"/>
        <geom type="capsule" size="0.006" fromto="0 0 0 0.1 0 0" rgba="0.15 0.35 0.8 1"/>
        <body name="upper3" pos="0.1 0 0" quat="0.6060995829498272 3.659066856896542e-17 0.7953887700665917 -2.1333044153255255e-17">
          <joint name="elbow3" type="hinge" axis="0 1 0"/>
          <inertial pos="0.0 0.0 0.0" mass="0.01" diaginertia="2.123333333e-06 8e-08 2.123333333e-06"/>
          <geom type="capsule" size="0.004" fromto="0 -0.025 0 0 0.025 0" rgba="0.8 0.8 0.8 1"/>
          <body name="rod3a" pos="0 0.025 0">
            <joint name="rod3a" type="hinge" axis="0 0 1"/>
            <inertial pos="0.11 0.0 0.0" mass="0.015" diaginertia="1.35e-07 6.05675e-05 6.05675e-05"/>
            <geom type="capsule" size="0.003" fromto="0 0 0 0.22 0 0" rgba="0.2 0.2 0.2 1"/>
            <body name="lower3" pos="0.22 0 0">
              <joint name="lower3" type="hinge" axis="0 0 1"/>
              <inertial pos="0.0 -0.025 0.0" mass="0.01" diaginertia="2.123333333e-06 8e-08 2.123333333e-06"/>
              <geom type="capsule" size="0.004" fromto="0 0 0 0 -0.05 0" rgba="0.8 0.8 0.8 1"/>
              <site name="lower3_corner" pos="0.0 -0.05 0.0" size="0.003"/>
              <site name="lower3_hingea" pos="0.0 0.0 0.0" size="0.003"/>
              <site name="lower3_hingeb" pos="0.0 -0.05 0.0" size="0.003"/>
            </body>
          </body>
          <body name="rod3b" pos="0 -0.025 0">
            <joint name="rod3b" type="hinge" axis="0 0 1"/>
            <inertial pos="0.11 0.0 0.0" mass="0.015" diaginertia="1.35e-07 6.05675e-05 6.05675e-05"/>
            <geom type="capsule" size="0.003" fromto="0 0 0 0.22 0 0" rgba="0.2 0.2 0.2 1"/>
            <site name="rod3b_end" pos="0.22 0.0 0.0" size="0.003"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <equality>
    <connect name="loop1" site1="lower1_corner" site2="rod1b_end"/>
    <connect name="loop2" site1="lower2_corner" site2="rod2b_end"/>
    <connect name="loop3" site1="lower3_corner" site2="rod3b_end"/>
    <connect name="loop4" site1="platform_hinge2a" site2="lower2_hingea"/>
    <connect name="loop5" site1="platform_hinge2b" site2="lower2_hingeb"/>
    <connect name="loop6" site1="platform_hinge3a" site2="lower3_hingea"/>
    <connect name="loop7" site1="platform_hinge3b" site2="lower3_hingeb"/>
  </equality>
  <actuator>
    <motor name="theta1" joint="theta1" gear="1" ctrlrange="-20 20"/>
    <motor name="theta2" joint="theta2" gear="1" ctrlrange="-20 20"/>
    <motor name="theta3" joint="theta3" gear="1" ctrlrange="-20 20"/>
  </actuator>
</mujoco>
