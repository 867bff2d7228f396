<!-- The four-bar of fourbar.xml closed by a weld: a massless body "tip" hinged at the coupler's
     tip is welded to the rocker's tip (site to site), so the hinge is the loop's last revolute
     joint and the mechanism is the same four-bar. Its zero pose does not close the loop. -->
<mujoco model="fourbar_weld">
  <worldbody>
    <body name="ground">
      <body name="l_crank">
        <joint name="crank" type="hinge" axis="0 1 0"/>
        <inertial pos="0.2 0 0" mass="1.0" diaginertia="1e-4 0.013333333333333336 0.013333333333333336"/>
        <body name="l_coupler" pos="0.4 0 0">
          <joint name="knee" type="hinge" axis="0 1 0"/>
          <inertial pos="0.6 0 0" mass="2.0" diaginertia="1e-4 0.24 0.24"/>
          <body name="tip" pos="1.2 0 0">
            <joint name="tip_hinge" type="hinge" axis="0 1 0"/>
            <inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>
            <site name="tip_site"/>
          </body>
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
    <weld site1="tip_site" site2="rocker_tip"/>
  </equality>
  <actuator>
    <motor joint="crank"/>
  </actuator>
</mujoco>
