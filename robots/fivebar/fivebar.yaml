# The five-bar's closure in the example-parallel-robots format (robots/fivebar/README.md):
# one point closure at the distal joint, between the tips of the two distal links. The planar
# loop closed by a 3-D point has one redundant row (out of the plane): rank 2 of 3.
closed_loop: [['tip1', 'tip2']]
type: ['3d']
name_mot: ['theta1', 'theta2']
