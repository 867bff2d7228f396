<?xml version="1.0"?>
<!-- A desktop planar five-bar in the vertical xz plane (robots/fivebar/README.md):
     all joints turn about -y, so a positive angle turns +x towards +z. The zero pose is
     the home pose (closed). The closure (fivebar.yaml) joins frames tip1 and tip2. -->
<robot name="fivebar">
  <link name="base"/>
  <link name="proximal1"><inertial><origin xyz="0.06 0 0"/><mass value="0.06"/><inertia ixx="2.18e-06" ixy="0" ixz="0" iyy="7.4e-05" iyz="0" izz="7.218e-05"/></inertial></link>
  <link name="distal1"><inertial><origin xyz="0.08 0 0"/><mass value="0.045"/><inertia ixx="9.7875e-07" ixy="0" ixz="0" iyy="9.684375e-05" iyz="0" izz="9.6135e-05"/></inertial></link>
  <link name="proximal2"><inertial><origin xyz="0.06 0 0"/><mass value="0.06"/><inertia ixx="2.18e-06" ixy="0" ixz="0" iyy="7.4e-05" iyz="0" izz="7.218e-05"/></inertial></link>
  <link name="distal2"><inertial><origin xyz="0.08 0 0"/><mass value="0.045"/><inertia ixx="9.7875e-07" ixy="0" ixz="0" iyy="9.684375e-05" iyz="0" izz="9.6135e-05"/></inertial></link>
  <link name="effector"><inertial><origin xyz="0 0 0"/><mass value="0.03"/><inertia ixx="1.75e-06" ixy="0" ixz="0" iyy="1.5e-06" iyz="0" izz="1.75e-06"/></inertial></link>
  <link name="tip1"/>
  <link name="tip2"/>
  <joint name="theta1" type="revolute"><parent link="base"/><child link="proximal1"/>
    <origin xyz="-0.05 0 0" rpy="0 -2.0943951023931953 0"/><axis xyz="0 -1 0"/><limit lower="-3.14159" upper="3.14159" effort="5" velocity="20"/></joint>
  <joint name="elbow1" type="revolute"><parent link="proximal1"/><child link="distal1"/>
    <origin xyz="0.12 0 0" rpy="0 1.2816395410245345 0"/><axis xyz="0 -1 0"/><limit lower="-3.14159" upper="3.14159" effort="5" velocity="20"/></joint>
  <joint name="tip1_frame" type="fixed"><parent link="distal1"/><child link="tip1"/><origin xyz="0.16 0 0"/></joint>
  <joint name="theta2" type="revolute"><parent link="base"/><child link="proximal2"/>
    <origin xyz="0.05 0 0" rpy="0 -1.0471975511965976 0"/><axis xyz="0 -1 0"/><limit lower="-3.14159" upper="3.14159" effort="5" velocity="20"/></joint>
  <joint name="elbow2" type="revolute"><parent link="proximal2"/><child link="distal2"/>
    <origin xyz="0.12 0 0" rpy="0 -1.281639541024535 0"/><axis xyz="0 -1 0"/><limit lower="-3.14159" upper="3.14159" effort="5" velocity="20"/></joint>
  <joint name="tip2_frame" type="fixed"><parent link="distal2"/><child link="tip2"/><origin xyz="0.16 0 0"/></joint>
  <joint name="effector_frame" type="fixed"><parent link="distal1"/><child link="effector"/><origin xyz="0.16 0 0"/></joint>
</robot>
