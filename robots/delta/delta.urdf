<?xml version="1.0"?>
<!-- A small Delta robot (Clavel's) with parallelogram forearms, robots/delta/README.md. The tree
     opens each parallelogram at one lower corner and joins the platform to legs 2 and 3 by
     hinges written as two point closures each (delta.yaml). The zero pose is the home pose. -->
<robot name="delta">
  <link name="base"/>
  <link name="arm1"><inertial><origin xyz="0.05 0.0 0.0"/><mass value="0.08"/><inertia ixx="2.88e-06" ixy="0" ixz="0" iyy="6.810666667e-05" iyz="0" izz="6.810666667e-05"/></inertial></link>
  <link name="upper1"><inertial><origin xyz="0.0 0.0 0.0"/><mass value="0.01"/><inertia ixx="2.123333333e-06" ixy="0" ixz="0" iyy="8e-08" iyz="0" izz="2.123333333e-06"/></inertial></link>
  <link name="rod1a"><inertial><origin xyz="0.11 0.0 0.0"/><mass value="0.015"/><inertia ixx="1.35e-07" ixy="0" ixz="0" iyy="6.05675e-05" iyz="0" izz="6.05675e-05"/></inertial></link>
  <link name="rod1b"><inertial><origin xyz="0.11 0.0 0.0"/><mass value="0.015"/><inertia ixx="1.35e-07" ixy="0" ixz="0" iyy="6.05675e-05" iyz="0" izz="6.05675e-05"/></inertial></link>
  <link name="lower1"><inertial><origin xyz="0.0 -0.025 0.0"/><mass value="0.01"/><inertia ixx="2.123333333e-06" ixy="0" ixz="0" iyy="8e-08" iyz="0" izz="2.123333333e-06"/></inertial></link>
  <link name="rod1b_end"/>
  <link name="lower1_corner"/>
  <link name="arm2"><inertial><origin xyz="0.05 0.0 0.0"/><mass value="0.08"/><inertia ixx="2.88e-06" ixy="0" ixz="0" iyy="6.810666667e-05" iyz="0" izz="6.810666667e-05"/></inertial></link>
  <link name="upper2"><inertial><origin xyz="0.0 0.0 0.0"/><mass value="0.01"/><inertia ixx="2.123333333e-06" ixy="0" ixz="0" iyy="8e-08" iyz="0" izz="2.123333333e-06"/></inertial></link>
  <link name="rod2a"><inertial><origin xyz="0.11 0.0 0.0"/><mass value="0.015"/><inertia ixx="1.35e-07" ixy="0" ixz="0" iyy="6.05675e-05" iyz="0" izz="6.05675e-05"/></inertial></link>
  <link name="rod2b"><inertial><origin xyz="0.11 0.0 0.0"/><mass value="0.015"/><inertia ixx="1.35e-07" ixy="0" ixz="0" iyy="6.05675e-05" iyz="0" izz="6.05675e-05"/></inertial></link>
  <link name="lower2"><inertial><origin xyz="0.0 -0.025 0.0"/><mass value="0.01"/><inertia ixx="2.123333333e-06" ixy="0" ixz="0" iyy="8e-08" iyz="0" izz="2.123333333e-06"/></inertial></link>
  <link name="rod2b_end"/>
  <link name="lower2_corner"/>
  <link name="arm3"><inertial><origin xyz="0.05 0.0 0.0"/><mass value="0.08"/><inertia ixx="2.88e-06" ixy="0" ixz="0" iyy="6.810666667e-05" iyz="0" izz="6.810666667e-05"/></inertial></link>
  <link name="upper3"><inertial><origin xyz="0.0 0.0 0.0"/><mass value="0.01"/><inertia ixx="2.123333333e-06" ixy="0" ixz="0" iyy="8e-08" iyz="0" izz="2.123333333e-06"/></inertial></link>
  <link name="rod3a"><inertial><origin xyz="0.11 0.0 0.0"/><mass value="0.015"/><inertia ixx="1.35e-07" ixy="0" ixz="0" iyy="6.05675e-05" iyz="0" izz="6.05675e-05"/></inertial></link>
  <link name="rod3b"><inertial><origin xyz="0.11 0.0 0.0"/><mass value="0.015"/><inertia ixx="1.35e-07" ixy="0" ixz="0" iyy="6.05675e-05" iyz="0" izz="6.05675e-05"/></inertial></link>
  <link name="lower3"><inertial><origin xyz="0.0 -0.025 0.0"/><mass value="0.01"/><inertia ixx="2.123333333e-06" ixy="0" ixz="0" iyy="8e-08" iyz="0" izz="2.123333333e-06"/></inertial></link>
  <link name="rod3b_end"/>
  <link name="lower3_corner"/>
  <link name="platform"><inertial><origin xyz="-0.03 -0.0 -0.0"/><mass value="0.1"/><inertia ixx="4.083333333e-05" ixy="0" ixz="0" iyy="4.083333333e-05" iyz="0" izz="8e-05"/></inertial></link>
  <link name="tcp"/>
  <link name="lower2_hingea"/>
  <link name="platform_hinge2a"/>
  <link name="lower2_hingeb"/>
  <link name="platform_hinge2b"/>
  <link name="lower3_hingea"/>
  <link name="platform_hinge3a"/>
  <link name="lower3_hingeb"/>
  <link name="platform_hinge3b"/>
  <joint name="theta1" type="revolute"><parent link="base"/><child link="arm1"/><origin xyz="0.1 0.0 0.0" rpy="0.0 0.5235987755982988 0.0"/><axis xyz="0 1 0"/><limit lower="-3.14159" upper="3.14159" effort="20" velocity="30"/></joint>
  <joint name="elbow1" type="revolute"><parent link="arm1"/><child link="upper1"/><origin xyz="0.1 0.0 0.0" rpy="3.141592653589793 1.3022951752523488 3.141592653589793"/><axis xyz="0 1 0"/><limit lower="-3.14159" upper="3.14159" effort="20" velocity="30"/></joint>
  <joint name="rod1a" type="revolute"><parent link="upper1"/><child link="rod1a"/><origin xyz="0.0 0.025 0.0" rpy="0.0 -0.0 0.0"/><axis xyz="0 0 1"/><limit lower="-3.14159" upper="3.14159" effort="20" velocity="30"/></joint>
  <joint name="rod1b" type="revolute"><parent link="upper1"/><child link="rod1b"/><origin xyz="0.0 -0.025 0.0" rpy="0.0 -0.0 0.0"/><axis xyz="0 0 1"/><limit lower="-3.14159" upper="3.14159" effort="20" velocity="30"/></joint>
  <joint name="lower1" type="revolute"><parent link="rod1a"/><child link="lower1"/><origin xyz="0.22 0.0 0.0" rpy="0.0 -0.0 0.0"/><axis xyz="0 0 1"/><limit lower="-3.14159" upper="3.14159" effort="20" velocity="30"/></joint>
  <joint name="rod1b_end_frame" type="fixed"><parent link="rod1b"/><child link="rod1b_end"/><origin xyz="0.22 0.0 0.0"/></joint>
  <joint name="lower1_corner_frame" type="fixed"><parent link="lower1"/><child link="lower1_corner"/><origin xyz="0.0 -0.05 0.0"/></joint>
  <joint name="theta2" type="revolute"><parent link="base"/><child link="arm2"/><origin xyz="-0.04999999999999998 0.08660254037844388 0.0" rpy="0.0 0.5235987755982988 2.0943951023931953"/><axis xyz="0 1 0"/><limit lower="-3.14159" upper="3.14159" effort="20" velocity="30"/></joint>
  <joint name="elbow2" type="revolute"><parent link="arm2"/><child link="upper2"/><origin xyz="0.1 0.0 0.0" rpy="3.141592653589793 1.3022951752523488 -3.141592653589793"/><axis xyz="0 1 0"/><limit lower="-3.14159" upper="3.14159" effort="20" velocity="30"/></joint>
  <joint name="rod2a" type="revolute"><parent link="upper2"/><child link="rod2a"/><origin xyz="0.0 0.025 0.0" rpy="0.0 -0.0 0.0"/><axis xyz="0 0 1"/><limit lower="-3.14159" upper="3.14159" effort="20" velocity="30"/></joint>
  <joint name="rod2b" type="revolute"><parent link="upper2"/><child link="rod2b"/><origin xyz="0.0 -0.025 0.0" rpy="0.0 -0.0 0.0"/><axis xyz="0 0 1"/><limit lower="-3.14159" upper="3.14159" effort="20" velocity="30"/></joint>
  <joint name="lower2" type="revolute"><parent link="rod2a"/><child link="lower2"/><origin xyz="0.22 0.0 0.0" rpy="0.0 -0.0 0.0"/><axis xyz="0 0 1"/><limit lower="-3.14159" upper="3.14159" effort="20" velocity="30"/></joint>
  <joint name="rod2b_end_frame" type="fixed"><parent link="rod2b"/><child link="rod2b_end"/><origin xyz="0.22 0.0 0.0"/></joint>
  <joint name="lower2_corner_frame" type="fixed"><parent link="lower2"/><child link="lower2_corner"/><origin xyz="0.0 -0.05 0.0"/></joint>
  <joint name="theta3" type="revolute"><parent link="base"/><child link="arm3"/><origin xyz="-0.050000000000000044 -0.08660254037844384 0.0" rpy="0.0 0.5235987755982987 -2.094395102393196"/><axis xyz="0 1 0"/><limit lower="-3.14159" upper="3.14159" effort="20" velocity="30"/></joint>
  <joint name="elbow3" type="revolute"><parent link="arm3"/><child link="upper3"/><origin xyz="0.1 0.0 0.0" rpy="-3.141592653589793 1.3022951752523488 -3.141592653589793"/><axis xyz="0 1 0"/><limit lower="-3.14159" upper="3.14159" effort="20" velocity="30"/></joint>
  <joint name="rod3a" type="revolute"><parent link="upper3"/><child link="rod3a"/><origin xyz="0.0 0.025 0.0" rpy="0.0 -0.0 0.0"/><axis xyz="0 0 1"/><limit lower="-3.14159" upper="3.14159" effort="20" velocity="30"/></joint>
  <joint name="rod3b" type="revolute"><parent link="upper3"/><child link="rod3b"/><origin xyz="0.0 -0.025 0.0" rpy="0.0 -0.0 0.0"/><axis xyz="0 0 1"/><limit lower="-3.14159" upper="3.14159" effort="20" velocity="30"/></joint>
  <joint name="lower3" type="revolute"><parent link="rod3a"/><child link="lower3"/><origin xyz="0.22 0.0 0.0" rpy="0.0 -0.0 0.0"/><axis xyz="0 0 1"/><limit lower="-3.14159" upper="3.14159" effort="20" velocity="30"/></joint>
  <joint name="rod3b_end_frame" type="fixed"><parent link="rod3b"/><child link="rod3b_end"/><origin xyz="0.22 0.0 0.0"/></joint>
  <joint name="lower3_corner_frame" type="fixed"><parent link="lower3"/><child link="lower3_corner"/><origin xyz="0.0 -0.05 0.0"/></joint>
  <joint name="wrist1" type="revolute"><parent link="lower1"/><child link="platform"/><origin xyz="0.0 -0.025 0.0" rpy="-3.141592653589793 -0.7786963996540499 -3.141592653589793"/><axis xyz="0 1 0"/><limit lower="-3.14159" upper="3.14159" effort="20" velocity="30"/></joint>
  <joint name="tcp_frame" type="fixed"><parent link="platform"/><child link="tcp"/><origin xyz="-0.03 -0.0 -0.0"/></joint>
  <joint name="lower2_hingea_frame" type="fixed"><parent link="lower2"/><child link="lower2_hingea"/><origin xyz="0.0 0.0 0.0"/></joint>
  <joint name="platform_hinge2a_frame" type="fixed"><parent link="platform"/><child link="platform_hinge2a"/><origin xyz="-0.06665063509461096 0.013480762113533164 0.0"/></joint>
  <joint name="lower2_hingeb_frame" type="fixed"><parent link="lower2"/><child link="lower2_hingeb"/><origin xyz="0.0 -0.05 0.0"/></joint>
  <joint name="platform_hinge2b_frame" type="fixed"><parent link="platform"/><child link="platform_hinge2b"/><origin xyz="-0.02334936490538902 0.03848076211353316 0.0"/></joint>
  <joint name="lower3_hingea_frame" type="fixed"><parent link="lower3"/><child link="lower3_hingea"/><origin xyz="0.0 0.0 0.0"/></joint>
  <joint name="platform_hinge3a_frame" type="fixed"><parent link="platform"/><child link="platform_hinge3a"/><origin xyz="-0.023349364905389053 -0.03848076211353316 0.0"/></joint>
  <joint name="lower3_hingeb_frame" type="fixed"><parent link="lower3"/><child link="lower3_hingeb"/><origin xyz="0.0 -0.05 0.0"/></joint>
  <joint name="platform_hinge3b_frame" type="fixed"><parent link="platform"/><child link="platform_hinge3b"/><origin xyz="-0.06665063509461097 -0.013480762113533138 0.0"/></joint>
</robot>
