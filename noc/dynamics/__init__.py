"""The dynamics of a closed chain: what the actuators do and what they cause (eq. 27-33).

- :mod:`~noc.dynamics.inverse`: actuator forces for a motion, with the closure forces
  (eq. 27, 29, 30);
- :mod:`~noc.dynamics.forward`: the accelerations that actuator forces cause (eq. 33);
- :mod:`~noc.dynamics.joint_space`: the joint-space model I, C, tau_g (eq. 32-33);
- :mod:`~noc.dynamics.derivatives`: their derivatives in the actuated coordinates;
- :mod:`~noc.dynamics.friction`: viscous and Coulomb joint friction (eq. 27's w^f);
- :mod:`~noc.dynamics.samples`: the one per-sample loop they share;
- the compiled kernel ``noc._kernel`` (``NOC_KERNEL``; the layer :mod:`noc.compiled` below
  this one), on which :func:`~noc.dynamics.inverse.inverse_dynamics` runs where it applies.

Every function reads one :class:`noc.State` per sample (:mod:`noc.sample`). The names of the
former module ``noc.dynamics`` (``noc.dynamics.Friction``, ``noc.dynamics.inverse_dynamics``,
...) are importable from here.
"""

from .._linalg import spd_solve  # noqa: F401 (the former noc.dynamics.spd_solve)
from .derivatives import (
    ForwardDynamicsDerivatives,
    InverseDynamicsDerivatives,
    forward_dynamics_derivatives,
    inverse_dynamics_derivatives,
)
from .forward import forward_dynamics
from .friction import Friction
from .inverse import InverseDynamicsResult, inverse_dynamics, inverse_dynamics_result
from .joint_space import JointSpaceModel, joint_space_model
from .samples import Method, for_each_sample, validated  # noqa: F401 (for the users of noc)

__all__ = [
    "ForwardDynamicsDerivatives",
    "Friction",
    "InverseDynamicsDerivatives",
    "InverseDynamicsResult",
    "JointSpaceModel",
    "forward_dynamics",
    "forward_dynamics_derivatives",
    "inverse_dynamics",
    "inverse_dynamics_derivatives",
    "inverse_dynamics_result",
    "joint_space_model",
]
