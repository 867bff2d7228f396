"""Rates at one sample: dq, ddq, the drift and the rates of Phi and L (paper eq. 9-12).

:class:`RateTerms` is the part of :class:`noc.State` that differentiates the closures along the
motion: dq = L dqa and ddq from the actuated rates (eq. 9-10), the drift gamma = Phi_dot dq
(the closure frames' relative classical acceleration at ddq = 0), Phi_dot itself, and L_dot,
whose passive rows Y solve Phi_u Y = -Phi_dot L. They give ddq = L ddqa + L_dot dqa (eq. 10
differentiated). The closure rows are the public ones: {B} for points and welds, c1 for the
other kinds (:mod:`noc.model.kinds`).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from scipy.linalg import lapack

from ..model.mobility import Mobility
from .protocol import Sample

__all__ = ["CONSISTENCY", "RateTerms"]

_LWA = pin.LOCAL_WORLD_ALIGNED
_dlange = lapack.dlange  # the largest |entry| with "M"

#: |Phi_a + Phi_u X| above this (relative to max |Phi|) means the closures lock the actuators.
CONSISTENCY = 1e-8


class RateTerms:
    """Rates of a :class:`noc.State` (a mixin of it): dq, ddq, drift, Phi_dot, L_dot."""

    def _actuated_rates(self: Sample, dqa: np.ndarray, ddqa: np.ndarray | None,
                        owned: bool = False) -> None:
        """Set dq = L dqa and, with ddqa, ddq from one forwardKinematics(q, dq, [ddqa; 0]).

        dq_u = -Phi_u^+ Phi_a dqa (eq. 9) is computed as -Phi_u^+ (Phi v) with v = [dqa; 0]
        (no explicit X); the anchors' acceleration errors at [ddqa; 0] are
        Phi_a ddqa + gamma in the closure frames, so ddq_u = -Phi_u^+ (Phi_a ddqa + gamma):
        eq. 10 differentiated.
        """
        chain = self.chain
        idx_a, idx_u, nv = chain.idx_a, chain.idx_u, chain.nv
        dq = np.zeros(nv)
        dq[idx_a] = dqa
        nc = chain.nc
        if nc:
            pinv = (self._factor or self.factor).pinv
            if nc == len(idx_u):
                dq[idx_u] = -(pinv @ (self._P @ dq))
                if chain._count_pending and self._closed:  # Phi_u invertible: dof = na
                    chain._set_mobility(Mobility(nc, chain.na, 0, self.q.copy(),
                                                 "first state"))
            else:  # redundant rows: check that Phi_a is in the range of Phi_u
                M = pinv @ self._P
                # the gap of _check_range, inline (the per-sample path)
                if _dlange("M", (self._P - self._factor.Phi_u @ M).T) > CONSISTENCY:
                    self._check_range(M)
                dq[idx_u] = -(M @ dq)
                if chain._count_pending and self._closed:  # the NOC solves: dof = na
                    nu = len(idx_u)
                    chain._set_mobility(Mobility(nu, chain.na, nc - nu, self.q.copy(),
                                                 "first state"))
        self.dq = dq
        if ddqa is None:
            self.ddq = None
            return
        ddq = np.zeros(nv)
        ddq[idx_a] = ddqa
        self._at_rest = not any(ddqa.tolist())  # ddqa = 0: the forces are the bias
        if nc:
            model, data = chain.model, self._data if owned else self._own("jac")
            pin.forwardKinematics(model, data, self.q, dq, ddq)
            e = np.empty(nc)
            for cm, cd, rows, _ in chain._anchors:
                cm.calc(model, data, cd)
                e[rows] = cd.constraint_acceleration_error
            if chain._general:
                chain._accelerations(data, self.q, dq, ddq, e)
            ddq[idx_u] = -(pinv @ e)
        self.ddq = ddq

    def drift(self: Sample) -> np.ndarray:
        """The drift gamma = Phi_dot dq, (nc,), in the public rows (:func:`noc.drift`).

        For a point or a weld, the closure frames' relative classical acceleration at ddq = 0,
        in {B}; for the other kinds (rows in c1) and the couplings, the second time derivative
        of their rows at ddq = 0 (:mod:`noc.model.kinds`).
        """
        if "drift" not in self._cache:
            chain, dq = self.chain, self._need("dq")
            model, data = chain.model, self._own("jac")
            pin.forwardKinematics(model, data, self.q, dq, np.zeros(chain.nv))
            gamma = np.empty(chain.nc)
            for c, (f1, f2), rows in zip(chain.closures, chain.closure_frames,
                                         chain.closure_rows, strict=True):
                if c.kind not in ("point", "frame"):
                    continue
                a1 = pin.getFrameClassicalAcceleration(model, data, f1, _LWA)
                a2 = pin.getFrameClassicalAcceleration(model, data, f2, _LWA)
                gamma[rows.start:rows.start + 3] = a1.linear - a2.linear
                if c.kind == "frame":
                    gamma[rows.start + 3:rows.stop] = a1.angular - a2.angular
            zero = np.zeros(chain.nv)
            for ev in chain._kind_rows:
                gamma[ev.rows] = ev.sign * ev.acceleration(model, data, self.q, dq, zero)
            self._cache["drift"] = gamma
        return self._cache["drift"]  # type: ignore[return-value]

    def L_dot_dqa(self: Sample) -> np.ndarray:
        """The velocity part L_dot dqa of ddq = L ddqa + L_dot dqa, (nv,).

        Zero on the actuated entries; on the passive ones the least-squares x of
        Phi_u x = -gamma.
        """
        chain = self.chain
        out = np.zeros(chain.nv)
        if chain.nc:
            out[chain.idx_u] = -self.passive(self.drift())
        return out

    def Phi_dot(self: Sample) -> np.ndarray:
        """The time derivative of Phi along dq, (nc, nv), public rows; Phi_dot dq = gamma."""
        if "Phi_dot" not in self._cache:
            chain = self.chain
            model, data = chain.model, self._time_variation()
            out = np.empty((chain.nc, chain.nv))
            if chain.nc:
                for c, (f1, f2), rows in zip(chain.closures, chain.closure_frames,
                                             chain.closure_rows, strict=True):
                    if c.kind not in ("point", "frame"):
                        continue
                    d1 = pin.getFrameJacobianTimeVariation(model, data, f1, _LWA)
                    d2 = pin.getFrameJacobianTimeVariation(model, data, f2, _LWA)
                    out[rows] = (d1 - d2)[: c.size]
                dq = self._need("dq")
                for ev in chain._kind_rows:
                    out[ev.rows] = ev.sign * ev.jacobian_rate(model, data, self.q, dq)
            self._cache["Phi_dot"] = out
        return self._cache["Phi_dot"]  # type: ignore[return-value]

    def L_dot(self: Sample) -> np.ndarray:
        """The time derivative of L, (nv, na): passive rows Y with Phi_u Y = -Phi_dot L."""
        chain = self.chain
        out = np.zeros((chain.nv, chain.na))
        if chain.nc:
            out[chain.idx_u] = -self.passive(self.Phi_dot() @ self.L)
        return out
