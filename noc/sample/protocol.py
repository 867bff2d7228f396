"""What the terms of one sample read of it: the :class:`Sample` protocol that noc.State satisfies.

The terms at one sample (:mod:`noc.sample.bodies`, :mod:`noc.sample.forces`,
:mod:`noc.sample.rates`) are bases of :class:`noc.State` that compute from the state's
kinematics and complement; they see the state through this protocol, so that they do not
import the state that builds them. The private members are the state's cache of Pinocchio's
results (see :class:`noc.State`).
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
import pinocchio as pin

from .._linalg import PassiveFactor
from ..model.chain import ClosedChain

__all__ = ["Sample"]


class Sample(Protocol):
    """One sample of a closed chain as its terms read it (:class:`noc.State` is one).

    Attributes:
        chain: the chain.
        q: the configuration (nq,), normalized.
        dq: the velocity (nv,), or None.
        ddq: the acceleration (nv,), or None.
    """

    chain: ClosedChain
    q: np.ndarray
    dq: np.ndarray | None
    ddq: np.ndarray | None
    _cache: dict[str, object]
    _data: pin.Data
    _have: set[str]
    _P: np.ndarray
    _factor: PassiveFactor | None
    _at_rest: bool

    @property
    def factor(self) -> PassiveFactor:
        """The factorisation of Phi_u."""

    @property
    def X(self) -> np.ndarray:
        """X = Phi_u^+ Phi_a, (nv - na, na)."""

    @property
    def L(self) -> np.ndarray:
        """The joint orthogonal complement, (nv, na)."""

    @property
    def Phi(self) -> np.ndarray:
        """The constraint Jacobian, (nc, nv), rows in {B}."""

    def passive(self, rhs: np.ndarray) -> np.ndarray:
        """The least-squares x of Phi_u x = rhs, rhs (nc,) or (nc, k) in {B}'s rows."""

    def _own(self, need: str) -> pin.Data:
        """The state's data holding J and the placements at q."""

    def _time_variation(self) -> pin.Data:
        """The state's data after computeJointJacobiansTimeVariation(q, dq)."""

    def _need(self, name: str) -> np.ndarray:
        """Dq or ddq, or ShapeError if the state was built without it."""

    def _to_world(self, local: np.ndarray) -> np.ndarray:
        """Closure rows from the closure frames c1 to {B}."""

    def _check_range(self, M: np.ndarray) -> None:
        """Refuse a Phi_a outside the range of Phi_u (redundant rows)."""
