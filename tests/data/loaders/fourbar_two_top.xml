<!-- The four-bar of fourbar.xml with the crank and the rocker as two top-level bodies: valid
     MuJoCo, but Pinocchio 4.1's MJCF parser silently keeps only the first one (2 joints of 3). -->
<mujoco model="fourbar_two_top">
  <worldbody>
    <body name="l_crank">
      <joint name="crank" type="hinge" axis="0 1 0"/>
      <inertial pos="0.2 0 0" mass="1.0" diaginertia="1e-4 0.013333333333333336 0.013333333333333336"/>
      <body name="l_coupler" pos="0.4 0 0">
        <joint name="knee" type="hinge" axis="0 1 0"/>
        <inertial pos="0.6 0 0" mass="2.0" diaginertia="1e-4 0.24 0.24"/>
        <site name="coupler_tip" pos="1.2 0 0"/>
      </body>
    </body>
    <body name="l_rocker" pos="1.0 0 0">
      <joint name="rocker" type="hinge" axis="0 1 0"/>
      <inertial pos="0.4 0 0" mass="1.5" diaginertia="1e-4 0.08000000000000002 0.08000000000000002"/>
      <site name="rocker_tip" pos="0.8 0 0"/>
    </body>
  </worldbody>
  <equality>
    <connect site1="coupler_tip" site2="rocker_tip"/>
  </equality>
  <actuator>
    <motor joint="crank"/>
  </actuator>
</mujoco>
