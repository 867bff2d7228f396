# The 3-RPS's closures in the example-parallel-robots format (robots/3rps/README.md):
# the spherical joints of legs 2 and 3 are opened in robot.urdf, closed here by two point
# closures (platform side A, leg side B, both at B_i); the dummy revolute s1 of leg 1 is
# retyped into a spherical joint; the three prismatic legs are the motors.
closed_loop: [['closedloop2_A', 'closedloop2_B'], ['closedloop3_A', 'closedloop3_B']]
type: ['3d', '3d']
name_mot: ['p1', 'p2', 'p3']
joint_name: ['s1']
joint_type: ['SPHERICAL']
