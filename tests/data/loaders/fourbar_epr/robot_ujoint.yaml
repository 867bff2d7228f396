# The knee retyped as a universal joint (about y, then z): the loop then constrains the
# out-of-plane rotation, which stays zero, and the mechanism is the planar four-bar.
closed_loop: [['closedloop1_A', 'closedloop1_B']]
type: ['3d']
name_mot: ['crank']
joint_name: ['knee']
joint_type: ['UJOINT_YZ']
