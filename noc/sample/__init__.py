"""One sample of a closed chain: its state and the terms it caches (eq. 5-33 at one sample).

- :mod:`~noc.sample.state`: :class:`~noc.State`, built once per sample: the kinematics, the
  factorisation of Phi_u and the complement L;
- its terms, which read it through the :class:`~noc.sample.protocol.Sample` protocol:
  :mod:`~noc.sample.rates` (dq, ddq, drift, Phi_dot, L_dot), :mod:`~noc.sample.bodies` (K, T,
  M, Omega, w_g, eq. 30 and 32) and :mod:`~noc.sample.forces` (actuator and closure forces,
  eq. 33);
- the functions of one sample: :mod:`~noc.sample.complement` (Phi, L, drift, L_dot) and
  :mod:`~noc.sample.twists` (K, T, M, Omega, w_g).
"""

from .complement import (
    Complement,
    L,
    L_dot,
    L_dot_dqa,
    Phi,
    Phi_a,
    Phi_dot,
    Phi_u,
    complement,
    drift,
)
from .state import State
from .twists import K, K_dot, M, Omega, T, twist_rates, twists, w_g

__all__ = [
    "K",
    "L",
    "M",
    "T",
    "Complement",
    "K_dot",
    "L_dot",
    "L_dot_dqa",
    "Omega",
    "Phi",
    "Phi_a",
    "Phi_dot",
    "Phi_u",
    "State",
    "complement",
    "drift",
    "twist_rates",
    "twists",
    "w_g",
]
