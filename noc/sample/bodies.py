"""The paper's body terms at one sample: twists, K, T, M, Omega, w_g (eq. 12-31, 30, 32).

:class:`BodyTerms` is the part of :class:`noc.State` that works body by body: the twist map K
(eq. 14-16) and its rate, T = K L (eq. 17-18), the blocks M_i and Omega_i (eq. 20, 31), the
gravity wrench w_g (eq. 28), the paper's literal actuator forces T^T (M t_dot + Omega M t - w_g)
(eq. 30) and the joint-space model I, C, tau_g (eq. 32). It reads the state's kinematics
(``State._own``, ``State._time_variation``) and its complement L.

Conventions: bodies are Pinocchio's (body i moves with joint i, ``chain.body_names``); the
paper's twist is [omega; v] at the centre of mass in {B}, Pinocchio's motion vectors are
[linear; angular]: the swap happens here and nowhere else. The sums of eq. 30 and 32 run over
the bodies that carry mass; the others have M_i = 0 and add exactly nothing.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin

from ..model.chain import ClosedChain
from .protocol import Sample

__all__ = ["BodyTerms", "w_g_of"]

_LWA = pin.LOCAL_WORLD_ALIGNED


class BodyTerms:
    """Body quantities of a :class:`noc.State` (a mixin: the state supplies the kinematics)."""

    def K(self) -> np.ndarray:
        """The twist map (eq. 14-16), (6 nb, nv): t = K dq, rows [omega; v_com] in {B}."""
        if "K" not in self._cache:
            self._cache["K"] = _twist_rows(self.chain, self._own("jac"),
                                           pin.getFrameJacobian)
        return self._cache["K"]  # type: ignore[return-value]

    def K_dot(self) -> np.ndarray:
        """The time derivative of K along dq, (6 nb, nv); t_dot = K ddq + K_dot dq."""
        if "K_dot" not in self._cache:
            self._cache["K_dot"] = _twist_rows(self.chain, self._time_variation(),
                                               pin.getFrameJacobianTimeVariation)
        return self._cache["K_dot"]  # type: ignore[return-value]

    def T(self) -> np.ndarray:
        """The natural orthogonal complement T = K L (eq. 17-18), (6 nb, na): t = T dqa."""
        return self.K() @ self.L

    def twists(self) -> np.ndarray:
        """Body twists [omega_i; v_i] at the centres of mass in {B}, (nb, 6) [rad/s, m/s]."""
        return (self.K() @ self._need("dq")).reshape(-1, 6)

    def twist_rates(self) -> np.ndarray:
        """Their time derivatives [omega_dot; c_ddot] (classical) in {B}, (nb, 6)."""
        if "twist_rates" not in self._cache:
            chain = self.chain
            model, data = chain.model, self._own("jac")
            pin.forwardKinematics(model, data, self.q, self._need("dq"), self._need("ddq"))
            out = np.empty((len(chain.com_frames), 6))
            for i, f in enumerate(chain.com_frames):
                a = pin.getFrameClassicalAcceleration(model, data, f, _LWA)
                out[i, :3], out[i, 3:] = a.angular, a.linear
            self._cache["twist_rates"] = out
        return self._cache["twist_rates"]  # type: ignore[return-value]

    def rotations(self) -> np.ndarray:
        """The orientation R_i of every body (joint frame to {B}), (nb, 3, 3)."""
        if "rotations" not in self._cache:
            data = self._own("jac")
            self._cache["rotations"] = np.array(
                [data.oMi[j].rotation for j in range(1, self.chain.model.njoints)])
        return self._cache["rotations"]  # type: ignore[return-value]

    def body_inertias(self) -> np.ndarray:
        """The blocks M_i = diag(R_i I_i R_i^T, m_i 1) (eq. 20) in {B}, (nb, 6, 6)."""
        R = self.rotations()
        inertia, mass = _inertias(self.chain)
        out = np.zeros((R.shape[0], 6, 6))
        out[:, :3, :3] = R @ inertia @ np.swapaxes(R, 1, 2)
        out[:, 3:, 3:] = mass[:, None, None] * np.eye(3)
        return out

    def M(self) -> np.ndarray:
        """The block-diagonal mass matrix diag(M_i) (eq. 20, 31), (6 nb, 6 nb)."""
        return _block_diag(self.body_inertias())

    def Omega(self) -> np.ndarray:
        """The block-diagonal diag(Omega_i), Omega_i = diag([omega_i]x, 0) (eq. 20, 31)."""
        w = self.twists()[:, :3]
        blocks = np.zeros((w.shape[0], 6, 6))
        blocks[:, 0, 1], blocks[:, 0, 2], blocks[:, 1, 2] = -w[:, 2], w[:, 1], -w[:, 0]
        blocks[:, 1, 0], blocks[:, 2, 0], blocks[:, 2, 1] = w[:, 2], -w[:, 1], w[:, 0]
        return _block_diag(blocks)

    def w_g(self) -> np.ndarray:
        """The gravity wrench (eq. 28): [0; m_i g] per body, (6 nb,) [N m, N]."""
        return w_g_of(self.chain)

    def _literal_forces(self: Sample) -> np.ndarray:
        """T^T (M t_dot + Omega M t - w_g) over the bodies that carry mass (eq. 30), (na,).

        Per body, in Pinocchio's [linear; angular] order (the sum does not depend on the
        order): f = m (c_ddot - g) and n = I_w omega_dot + omega x (I_w omega).
        """
        chain = self.chain
        frames, joints, inertia_c, mass = _massive_bodies(chain)
        model, data = chain.model, self._own("jac")
        J = np.array([pin.getFrameJacobian(model, data, f, _LWA) for f in frames])
        R = np.array([data.oMi[j].rotation for j in joints])
        pin.forwardKinematics(model, data, self.q, self.dq, self._need("ddq"))
        self._have.discard("dJ")
        acc = [pin.getFrameClassicalAcceleration(model, data, f, _LWA) for f in frames]
        lin = np.array([x.linear for x in acc])
        ang = np.array([x.angular for x in acc])
        I_w = R @ inertia_c @ R.transpose(0, 2, 1)
        w = J[:, 3:] @ self.dq
        Iw = (I_w @ w[:, :, None])[:, :, 0]
        wrench = np.empty((len(frames), 6))
        wrench[:, :3] = mass[:, None] * (lin - np.asarray(chain.model.gravity.linear))
        wrench[:, 3:] = (I_w @ ang[:, :, None])[:, :, 0] + _cross(w, Iw)
        return (wrench.reshape(-1) @ J.reshape(-1, chain.nv)) @ self.L

    def _massive(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """J, J_dot (m, 6, nv) in Pinocchio's order [v_com; omega], and R (m, 3, 3).

        Of the m bodies that carry mass, at their centres of mass in {B} (LOCAL_WORLD_ALIGNED).
        Bodies without mass or inertia have M_i = 0 (eq. 20): they add exactly nothing to the
        sums of eq. 30 and 32, so these skip them.
        """
        if "massive" not in self._cache:
            chain = self.chain
            frames, joints, _, _ = _massive_bodies(chain)
            model = chain.model
            data = self._time_variation()
            J = np.array([pin.getFrameJacobian(model, data, f, _LWA) for f in frames])
            Jd = np.array([pin.getFrameJacobianTimeVariation(model, data, f, _LWA)
                           for f in frames])
            R = np.array([data.oMi[j].rotation for j in joints])
            self._cache["massive"] = (J, Jd, R)
        return self._cache["massive"]  # type: ignore[return-value]

    def joint_space_model(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """I, C, tau_g of eq. 32-33, (na, na), (na, na), (na,).

        I = T^T M T, C = T^T M T_dot + T^T Omega M T with T_dot = K_dot L + K L_dot, and
        tau_g = T^T w_g, summed over the bodies that carry mass with the blocks of eq. 20
        (in Pinocchio's [linear; angular] row order: the sums do not depend on it).
        """
        if "jsm" not in self._cache:
            chain = self.chain
            Lm = self.L
            L_dot = self.L_dot() if chain.nc else np.zeros_like(Lm)
            J, Jd, R = self._massive()
            _, _, inertia_c, mass = _massive_bodies(chain)
            m, na = mass.shape[0], chain.na
            Tb = J @ Lm  # (m, 6, na): T of each body
            Tdb = Jd @ Lm + J @ L_dot
            I_w = R @ inertia_c @ R.transpose(0, 2, 1)
            MT = np.empty_like(Tb)
            MT[:, :3] = mass[:, None, None] * Tb[:, :3]
            MT[:, 3:] = I_w @ Tb[:, 3:]
            G = np.empty_like(Tdb)  # M T_dot + Omega M T
            G[:, :3] = mass[:, None, None] * Tdb[:, :3]
            w = J[:, 3:] @ self._need("dq")
            G[:, 3:] = I_w @ Tdb[:, 3:] + (w @ _SKEW).reshape(m, 3, 3) @ MT[:, 3:]
            Tt = Tb.reshape(6 * m, na).T
            inertia = Tt @ MT.reshape(6 * m, na)
            coriolis = Tt @ G.reshape(6 * m, na)
            g = np.asarray(chain.model.gravity.linear)
            tau_g = (mass[:, None] * g).reshape(-1) @ np.ascontiguousarray(
                Tb[:, :3]).reshape(3 * m, na)
            self._cache["jsm"] = (0.5 * (inertia + inertia.T), coriolis, tau_g)
        return self._cache["jsm"]  # type: ignore[return-value]


# ---------------------------------------------------------------------- per-chain constants


def _twist_rows(chain: ClosedChain, data: pin.Data, jacobian: Callable) -> np.ndarray:
    """The centre-of-mass frames' Jacobians (or their rates) in the paper's order, (6 nb, nv).

    ``jacobian(model, data, frame, LOCAL_WORLD_ALIGNED)`` gives Pinocchio's rows [linear;
    angular]; each body's block becomes [angular; linear] (the paper's [omega; v]).
    """
    model = chain.model
    out = np.empty((6 * len(chain.com_frames), chain.nv))
    for i, f in enumerate(chain.com_frames):
        J = jacobian(model, data, f, _LWA)
        out[6 * i:6 * i + 3] = J[3:6]
        out[6 * i + 3:6 * i + 6] = J[0:3]
    return out


def _inertias(chain: ClosedChain) -> tuple[np.ndarray, np.ndarray]:
    """Rotational inertia about each centre of mass in the joint frame (nb, 3, 3), masses."""
    cached = getattr(chain, "_noc_inertias", None)
    if cached is None:
        model = chain.model
        cached = (np.array([model.inertias[j].inertia for j in range(1, model.njoints)]),
                  np.array([model.inertias[j].mass for j in range(1, model.njoints)]))
        chain._noc_inertias = cached
    return cached


def w_g_of(chain: ClosedChain) -> np.ndarray:
    """The gravity wrench (eq. 28) [0; m_i g] per body, (6 nb,), g = model.gravity.linear."""
    _, mass = _inertias(chain)
    out = np.zeros((mass.shape[0], 6))
    out[:, 3:] = mass[:, None] * np.asarray(chain.model.gravity.linear)
    return out.reshape(-1)


def _block_diag(blocks: np.ndarray) -> np.ndarray:
    n = blocks.shape[0]
    out = np.zeros((6 * n, 6 * n))
    for i in range(n):
        out[6 * i:6 * i + 6, 6 * i:6 * i + 6] = blocks[i]
    return out


def _massive_bodies(chain: ClosedChain) -> tuple[list[int], list[int], np.ndarray, np.ndarray]:
    """The bodies with a mass or an inertia: COM frames, joints, inertias (m, 3, 3), masses."""
    cached = getattr(chain, "_noc_massive", None)
    if cached is None:
        inertia, mass = _inertias(chain)
        keep = [i for i in range(mass.shape[0]) if mass[i] != 0.0 or np.any(inertia[i])]
        cached = ([chain.com_frames[i] for i in keep], [i + 1 for i in keep],
                  inertia[keep].reshape(-1, 3, 3), mass[keep])
        chain._noc_massive = cached
    return cached


#: skew(w) = w @ _SKEW, reshaped (3, 3): the cross-product matrices of the unit vectors
_SKEW = np.array([[0, 0, 0, 0, 0, -1, 0, 1, 0],
                  [0, 0, 1, 0, 0, 0, -1, 0, 0],
                  [0, -1, 0, 1, 0, 0, 0, 0, 0]], dtype=float)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross products of (m, 3) arrays (``np.cross`` costs microseconds)."""
    out = np.empty_like(a)
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out
