# The four-bar's closure in the example-parallel-robots format: a point closure between the
# coupler's tip and the rocker's tip; the crank is the motor.
closed_loop: [['closedloop1_A', 'closedloop1_B']]
type: ['3d']
name_mot: ['crank']
