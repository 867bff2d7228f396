# The Delta's closures in the example-parallel-robots format (robots/delta/README.md):
# per leg, the parallelogram closed at its lower corner (a planar loop closed by a 3-D point:
# one redundant row); legs 2 and 3 hinged to the platform by two points on the wrist axis.
closed_loop:
  - ['lower1_corner', 'rod1b_end']
  - ['lower2_corner', 'rod2b_end']
  - ['lower3_corner', 'rod3b_end']
  - ['platform_hinge2a', 'lower2_hingea']
  - ['platform_hinge2b', 'lower2_hingeb']
  - ['platform_hinge3a', 'lower3_hingea']
  - ['platform_hinge3b', 'lower3_hingeb']
type: ['3d', '3d', '3d', '3d', '3d', '3d', '3d']
name_mot: ['theta1', 'theta2', 'theta3']
