"""Rates at one sample: the drift and the time derivatives of Phi and L (paper eq. 10-12).

:class:`RateTerms` is the part of :class:`noc.State` that differentiates the closures along the
motion: the drift gamma = Phi_dot dq (the closure frames' relative classical acceleration at
ddq = 0), Phi_dot itself, and L_dot, whose passive rows Y solve Phi_u Y = -Phi_dot L. They give
ddq = L ddqa + L_dot dqa (eq. 10 differentiated). All in {B}.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

if TYPE_CHECKING:
    from .state import State

__all__ = ["RateTerms"]

_LWA = pin.LOCAL_WORLD_ALIGNED


class RateTerms:
    """The drift, Phi_dot, L_dot and L_dot dqa of a :class:`noc.State` (a mixin of it)."""

    def drift(self: State) -> np.ndarray:
        """The drift gamma = Phi_dot dq, (nc,), in {B} (:func:`noc.drift`).

        The closure frames' relative classical acceleration at ddq = 0.
        """
        if "drift" not in self._cache:
            chain, dq = self.chain, self._need("dq")
            model, data = chain.model, self._own("jac")
            pin.forwardKinematics(model, data, self.q, dq, np.zeros(chain.nv))
            gamma = np.empty(chain.nc)
            for c, (f1, f2), rows in zip(chain.closures, chain.closure_frames,
                                         chain.closure_rows, strict=True):
                a1 = pin.getFrameClassicalAcceleration(model, data, f1, _LWA)
                a2 = pin.getFrameClassicalAcceleration(model, data, f2, _LWA)
                gamma[rows.start:rows.start + 3] = a1.linear - a2.linear
                if c.kind == "frame":
                    gamma[rows.start + 3:rows.stop] = a1.angular - a2.angular
            self._cache["drift"] = gamma
        return self._cache["drift"]  # type: ignore[return-value]

    def L_dot_dqa(self: State) -> np.ndarray:
        """The velocity part L_dot dqa of ddq = L ddqa + L_dot dqa, (nv,).

        Zero on the actuated entries; on the passive ones the least-squares x of
        Phi_u x = -gamma.
        """
        chain = self.chain
        out = np.zeros(chain.nv)
        if chain.nc:
            out[chain.idx_u] = -self.passive(self.drift())
        return out

    def Phi_dot(self: State) -> np.ndarray:
        """The time derivative of Phi along dq, (nc, nv), in {B}; Phi_dot dq = gamma."""
        if "Phi_dot" not in self._cache:
            chain = self.chain
            model, data = chain.model, self._time_variation()
            out = np.empty((chain.nc, chain.nv))
            if chain.nc:
                for c, (f1, f2), rows in zip(chain.closures, chain.closure_frames,
                                             chain.closure_rows, strict=True):
                    d1 = pin.getFrameJacobianTimeVariation(model, data, f1, _LWA)
                    d2 = pin.getFrameJacobianTimeVariation(model, data, f2, _LWA)
                    out[rows] = (d1 - d2)[: c.size]
            self._cache["Phi_dot"] = out
        return self._cache["Phi_dot"]  # type: ignore[return-value]

    def L_dot(self: State) -> np.ndarray:
        """The time derivative of L, (nv, na): passive rows Y with Phi_u Y = -Phi_dot L."""
        chain = self.chain
        out = np.zeros((chain.nv, chain.na))
        if chain.nc:
            out[chain.idx_u] = -self.passive(self.Phi_dot() @ self.L)
        return out
