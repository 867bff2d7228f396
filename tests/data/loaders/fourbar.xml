<!-- A planar four-bar (tests/fourbar.py) in MJCF: one world-fixed root body "ground" holds the
     crank and the rocker (Pinocchio reads only the first top-level body), the loop closed by a
     connect between two sites, the crank driven by a motor. -->
<mujoco model="fourbar">
  <compiler angle="radian"/>
  <option gravity="0 0 -9.81"/>
  <worldbody>
    <body name="ground">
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
    </body>
  </worldbody>
  <equality>
    <connect name="loop" site1="coupler_tip" site2="rocker_tip"/>
  </equality>
  <actuator>
    <motor name="crank_motor" joint="crank" gear="1"/>
  </actuator>
</mujoco>
