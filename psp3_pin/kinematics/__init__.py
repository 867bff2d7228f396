"""Closed-form kinematics of the 3-PSP parallel manipulator (pure numpy).

The loop closure of leg i is ``P + b_i R e_i = S_i`` with ``S_i = V_i + a_i z`` (``V_i`` the foot
of rail i, ``a_i`` the actuated height, ``e_i`` the platform arm in {T}, ``b_i > 0`` the passive
prismatic coordinate, ``R = Rx(theta) Ry(phi) Rz(lambda)``). The robot has three degrees of
freedom (z, theta, phi); x, y and lambda are the small parasitic motions, which are never
neglected here.

The key concept is the *generalized isogonic point* of a triangle: the point inside the
triangle that sees each side under a prescribed angle. Since all three arms lie in the platform
plane, P is the generalized isogonic point of the triangle S_1 S_2 S_3 for the angles between the
arms (the Fermat point for the paper's 120 deg star). This gives the direct kinematics in closed
form, and, after the affine change of variables ``W_i = Q2^-1 V_i,xy``, the inverse kinematics
from (z, theta, phi) too. The inverse kinematics from the tool position (x, y, z) has several
solutions; they are all found from the roots of a degree-6 polynomial.

Velocities and accelerations follow from the closure differentiated once and twice (a 9x9
linear system per sample).

All quantities are SI (metres, radians, seconds), expressed in the base frame {B} unless said
otherwise. Batches are a leading axis: a single input gives unbatched outputs.
"""

from .pose import check_limits, closure_residual, direct_kinematics, inverse_kinematics
from .position import inverse_kinematics_position
from .rates import rates_from_actuated, rates_from_task
from .records import (
    CONDITION_THRESHOLD,
    LIMIT_TOL,  # noqa: F401 (used by psp3_pin.fast.layout)
    Pose,
    PoseRates,
)
from .rotation import angles_from_rotation, angular_velocity_matrix, rotation

__all__ = [
    "CONDITION_THRESHOLD",
    "Pose",
    "PoseRates",
    "angles_from_rotation",
    "angular_velocity_matrix",
    "check_limits",
    "closure_residual",
    "direct_kinematics",
    "inverse_kinematics",
    "inverse_kinematics_position",
    "rates_from_actuated",
    "rates_from_task",
    "rotation",
]
