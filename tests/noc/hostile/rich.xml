<mujoco model="fivebar_rich">
  <!-- robots/fivebar/fivebar.xml with a name reference of every kind that MuJoCo checks:
       default classes, assets, a tendon, sensors, a contact exclusion, a camera target and
       actuators by class, for the hostile corpus (tests/noc/hostile) to break. -->
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option gravity="0 0 -9.81" timestep="0.0001" integrator="RK4" jacobian="dense">
    <flag contact="disable"/>
  </option>
  <default>
    <geom contype="0" conaffinity="0"/>
    <default class="arm">
      <geom material="steel"/>
      <default class="thin">
        <geom size="0.004"/>
      </default>
    </default>
    <default class="drive">
      <motor gear="1"/>
    </default>
    <equality solref="0.002 1.0" solimp="0.9999 0.9999 0.001 0.5 2.0"/>
  </default>
  <asset>
    <texture name="grid" type="2d" builtin="checker" width="8" height="8"/>
    <material name="steel" rgba="0.6 0.6 0.65 1"/>
    <material name="floor" texture="grid"/>
  </asset>
  <worldbody>
    <camera name="watch" pos="0 -0.6 0.2" mode="targetbody" target="effector"/>
    <body name="base">
      <inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>
      <geom name="base_bar" material="floor" type="box" size="0.07 0.01 0.01" pos="0 0.02 -0.01" rgba="0.35 0.35 0.38 1"/>
      <body name="proximal1" pos="-0.05 0 0" quat="0.5000000000000001 0 -0.8660254037844386 0">
        <joint name="theta1" type="hinge" axis="0 -1 0"/>
        <inertial pos="0.06 0 0" mass="0.06" diaginertia="2.18e-06 7.4e-05 7.218e-05"/>
        <geom name="proximal1" class="arm" type="capsule" size="0.006" fromto="0 0 0 0.12 0 0" rgba="0.15 0.35 0.8 1"/>
        <body name="distal1" pos="0.12 0 0" quat="0.8016059252125748 0 0.5978527750743421 0">
          <joint name="elbow1" type="hinge" axis="0 -1 0"/>
          <inertial pos="0.08 0 0" mass="0.045" diaginertia="9.7875e-07 9.684375e-05 9.6135e-05"/>
          <geom name="distal1" type="capsule" size="0.005" fromto="0 0 0 0.16 0 0" rgba="0.2 0.7 0.3 1"/>
          <site name="tip1" pos="0.16 0 0" size="0.004"/>
          <body name="effector" pos="0.16 0 0">
            <inertial pos="0 0 0" mass="0.03" diaginertia="1.75e-06 1.5e-06 1.75e-06"/>
            <geom name="effector" type="cylinder" size="0.01 0.01" zaxis="0 1 0" rgba="0.85 0.15 0.15 1"/>
          </body>
        </body>
      </body>
      <body name="proximal2" pos="0.05 0 0" quat="0.8660254037844387 0 -0.49999999999999994 0">
        <joint name="theta2" type="hinge" axis="0 -1 0"/>
        <inertial pos="0.06 0 0" mass="0.06" diaginertia="2.18e-06 7.4e-05 7.218e-05"/>
        <geom name="proximal2" type="capsule" size="0.006" fromto="0 0 0 0.12 0 0" rgba="0.15 0.35 0.8 1"/>
        <body name="distal2" pos="0.12 0 0" quat="0.8016059252125747 0 -0.5978527750743423 0">
          <joint name="elbow2" type="hinge" axis="0 -1 0"/>
          <inertial pos="0.08 0 0" mass="0.045" diaginertia="9.7875e-07 9.684375e-05 9.6135e-05"/>
          <geom name="distal2" class="thin" type="capsule" size="0.005" fromto="0 0 0 0.16 0 0" rgba="0.2 0.7 0.3 1"/>
          <site name="tip2" pos="0.16 0 0" size="0.004"/>
        </body>
      </body>
    </body>
  </worldbody>
  <equality>
    <connect name="tip" site1="tip1" site2="tip2"/>
  </equality>
  <tendon>
    <fixed name="elbows">
      <joint joint="elbow1" coef="1"/>
      <joint joint="elbow2" coef="-1"/>
    </fixed>
  </tendon>
  <contact>
    <exclude body1="proximal1" body2="proximal2"/>
  </contact>
  <actuator>
    <motor name="theta1" class="drive" joint="theta1" ctrlrange="-5 5"/>
    <motor name="theta2" class="drive" joint="theta2" ctrlrange="-5 5"/>
  </actuator>
  <sensor>
    <jointpos name="q1" joint="theta1"/>
    <tendonpos name="spread" tendon="elbows"/>
    <actuatorfrc name="f1" actuator="theta1"/>
    <framepos name="tip" objtype="site" objname="tip1"/>
    <subtreecom name="com" body="base"/>
  </sensor>
</mujoco>
