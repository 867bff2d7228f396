"""One sample of a closed chain: the state every NOC quantity at that sample reads from.

:class:`State` is built once from a configuration (and optionally velocities and
accelerations), in the spirit of pink's and mink's ``Configuration``. Building it runs one
``computeJointJacobians`` and, per closure, the Pinocchio 4 anchor constraint's ``calc`` and
``jacobian``; it factorises the passive block Phi_u of the constraint Jacobian once (LU, or QR
for redundant rows; :mod:`noc._linalg`), and from that factorisation come the complement
X = Phi_u^+ Phi_a (so dq_u = -X dq_a, L = [1; -X], eq. 9-11), the dependent accelerations, the
actuator forces tau_a = tau[a] - X^T tau[u] (eq. 27, 29), the closure forces, the joint-space
model (eq. 32-33) and the paper's matrices K, T, M, Omega, w_g (eq. 14-31). Everything is
computed when first asked for and kept.

:meth:`State.from_actuated` completes the state from the actuated coordinates, as the public
functions do: qa -> q (the chain's closed form, whose residual is checked from the same closure
pass, or Newton's method, whose last pass is reused), dq = L dqa, and ddq from one
``forwardKinematics(q, dq, [ddqa; 0])``, whose constraint acceleration errors are
Phi_a ddqa + gamma in one pass.

Frames: internally the closure rows are in each closure's frame c1 (the anchors' convention,
sign p2 - p1), an orthogonal change of rows that changes neither L nor any least-squares
solution. What the state returns is in the documented {B} convention: :attr:`State.Phi` and
:meth:`State.closure_forces` as :func:`noc.Phi` and :class:`noc.InverseDynamicsResult`.

A state keeps Pinocchio's results in a cache of its chain that only states use; a later state
of the same chain takes the cache over, and a quantity asked of the earlier state afterwards is
recomputed (correctly, a little slower). Like the chain, a state is not thread-safe.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
import pinocchio as pin

from ._linalg import PassiveFactor
from .chain import ClosedChain, check_chain
from .errors import ShapeError, SingularConfiguration
from .validation import as_vector

__all__ = ["State"]

_LWA = pin.LOCAL_WORLD_ALIGNED
#: |Phi_a + Phi_u X| above this (relative to max |Phi|) means the closures lock the actuators.
_CONSISTENCY = 1e-8

Method = Literal["fast", "noc"]


class State:
    """The closed chain at one sample: kinematics, closure Jacobians, split, factorisation, L.

    Args:
        chain: the closed chain.
        q: a configuration that closes the loops, (nq,); normalized (``pin.normalize``).
        dq: optional joint velocity, (nv,) (for the quantities that need one).
        ddq: optional joint acceleration, (nv,).

    Raises:
        InvalidChain: ``chain`` is not a :class:`noc.ClosedChain`.
        ShapeError: q, dq or ddq of the wrong shape or not finite.

    The complement is factorised on first use (:attr:`L` and everything built on it), so a
    state at a singular configuration still gives Phi and K; those raise
    :class:`~noc.errors.SingularConfiguration`.

    Attributes:
        chain: the chain.
        q: the configuration (nq,), normalized.
        dq: the velocity (nv,), or None.
        ddq: the acceleration (nv,), or None.
    """

    def __init__(self, chain: ClosedChain, q: np.ndarray, dq: np.ndarray | None = None,
                 ddq: np.ndarray | None = None):
        check_chain(chain)
        q = chain._normalized(q, "q")
        self._setup(chain, q, None)
        self._r = None
        self.dq = None if dq is None else as_vector(dq, chain.nv, "dq").copy()
        self.ddq = None if ddq is None else as_vector(ddq, chain.nv, "ddq").copy()

    @classmethod
    def from_actuated(cls, chain: ClosedChain, qa: np.ndarray, dqa: np.ndarray | None = None,
                      ddqa: np.ndarray | None = None, *,
                      q_guess: np.ndarray | None = None) -> State:
        """The state completed from the actuated coordinates (eq. 9-11 and their rate).

        Args:
            chain: the closed chain.
            qa: actuated positions, (na,) [m or rad].
            dqa: actuated velocities, (na,), or None.
            ddqa: actuated accelerations, (na,), or None (needs dqa).
            q_guess: full configuration (nq,) for Newton's method (picks the assembly mode);
                without it, the chain's closed form or Newton from ``chain.q_reference``.

        Raises:
            InvalidChain, ShapeError: as :class:`State`; ShapeError also for ddqa without dqa.
            NotConverged: the loops cannot be closed.
            SingularConfiguration: Phi_u is singular (when dqa is given).
        """
        check_chain(chain)
        qa = as_vector(qa, chain.na, "qa")
        dqa = None if dqa is None else as_vector(dqa, chain.na, "dqa")
        ddqa = None if ddqa is None else as_vector(ddqa, chain.na, "ddqa")
        if ddqa is not None and dqa is None:
            raise ShapeError("dqa", "given with ddqa", None)
        guess = None if q_guess is None else as_vector(q_guess, chain.nq, "q_guess")
        return cls._complete(chain, qa, dqa, ddqa, guess)

    @classmethod
    def _complete(cls, chain: ClosedChain, qa: np.ndarray, dqa: np.ndarray | None,
                  ddqa: np.ndarray | None, guess: np.ndarray | None) -> State:
        """from_actuated without validation (the public functions validate once)."""
        data = chain._state_data
        if guess is None and chain.completion is not None:
            q = pin.normalize(chain.model, chain._closed_form(qa))
            if chain.nc:
                r, P = chain._evaluate(q, data)
                res2 = float(r @ r)
                if res2 > chain._accepted ** 2 or res2 != res2:
                    chain.check_closed_form(q, math.sqrt(res2))
            else:
                r = P = None
        else:
            q, r, P = chain._newton(qa, chain.q_reference if guess is None else guess, data)
        self = cls.__new__(cls)
        self._setup(chain, q, P)
        self._r = r
        if dqa is not None:
            self._actuated_rates(dqa, ddqa)
        else:
            self.dq = self.ddq = None
        return self

    def _setup(self, chain: ClosedChain, q: np.ndarray, P: np.ndarray | None) -> None:
        self.chain, self.q = chain, q
        self._data = data = chain._state_data
        if not chain.nc:
            pin.computeJointJacobians(chain.model, data, q)
            P = np.zeros((0, chain.nv))
        elif P is None:
            self._r, P = chain._evaluate(q, data)
        chain._state_owner = self
        self._have = {"jac"}
        self._P = P  # Phi in the closures' frames (c1), (nc, nv)
        self._R1: list[np.ndarray] | None = None
        self._factor: PassiveFactor | None = None
        self._X: np.ndarray | None = None
        self._at_rest = False
        self._cache: dict[str, object] = {}

    # ------------------------------------------------------------------ Pinocchio's cache

    def _own(self, need: str) -> pin.Data:
        """The state data holding ``need`` ("jac": J and placements at q) for this state."""
        chain = self.chain
        if chain._state_owner is not self:
            self._have = set()
        if need not in self._have:
            if chain.nc:
                chain._evaluate(self.q, self._data)
            else:
                pin.computeJointJacobians(chain.model, self._data, self.q)
            chain._state_owner = self
            self._have = {"jac"}
        return self._data

    def _time_variation(self) -> pin.Data:
        """The state data after computeJointJacobiansTimeVariation(q, dq) and the frames."""
        data = self._own("jac")
        if "dJ" not in self._have:
            pin.computeJointJacobiansTimeVariation(self.chain.model, data, self.q,
                                                   self._need("dq"))
            pin.updateFramePlacements(self.chain.model, data)
            self._have.add("dJ")
        return data

    def _rotations(self) -> list[np.ndarray]:
        if self._R1 is None:
            self._own("jac")
            self._R1 = self.chain._rotations()
        return self._R1

    def _to_world(self, local: np.ndarray) -> np.ndarray:
        """Closure rows (nc, ...) from the c1 frames to {B} (and the sign p1 - p2)."""
        out = np.empty_like(local)
        for (_, _, rows, weld), R1 in zip(self.chain._anchors, self._rotations(), strict=True):
            block = local[rows]
            if weld:
                out[rows.start:rows.start + 3] = -(R1 @ block[:3])
                out[rows.start + 3:rows.stop] = -(R1 @ block[3:])
            else:
                out[rows] = -(R1 @ block)
        return out

    def _to_local(self, world: np.ndarray) -> np.ndarray:
        """Closure rows (nc, ...) from {B} to the c1 frames (the inverse of _to_world)."""
        out = np.empty_like(world)
        for (_, _, rows, weld), R1 in zip(self.chain._anchors, self._rotations(), strict=True):
            block = world[rows]
            if weld:
                out[rows.start:rows.start + 3] = -(R1.T @ block[:3])
                out[rows.start + 3:rows.stop] = -(R1.T @ block[3:])
            else:
                out[rows] = -(R1.T @ block)
        return out

    # ------------------------------------------------------------------ the complement

    @property
    def factor(self) -> PassiveFactor:
        """The factorisation of Phi_u (LU, QR, or the SVD where the estimate is poor)."""
        if self._factor is None:
            chain = self.chain
            self._factor = PassiveFactor(self._P[:, chain.idx_u], self.q,
                                         chain.singular_threshold)
        return self._factor

    @property
    def X(self) -> np.ndarray:
        """X = Phi_u^+ Phi_a, (nv - na, na): dq_u = -X dq_a (eq. 9).

        Raises:
            SingularConfiguration: Phi_u is (nearly) singular, or the closures lock the
                actuated joints here (Phi_a is not in the range of Phi_u).
        """
        if self._X is None:
            chain, P = self.chain, self._P
            Pa = P[:, chain.idx_a]
            X = self.factor.solve(Pa) if chain.nc else np.zeros((len(chain.idx_u), chain.na))
            if P.shape[0] != len(chain.idx_u) and P.size:
                # redundant rows: Phi_a must lie in the range of Phi_u
                scale = max(1.0, float(np.abs(P).max()))
                gap = float(np.abs(Pa - P[:, chain.idx_u] @ X).max(initial=0.0))
                if gap > _CONSISTENCY * scale:
                    raise SingularConfiguration(
                        self.q, float("inf"), chain.singular_threshold,
                        what=f"Phi (the closures lock the actuated joints: |Phi L| = {gap:.2g})")
            self._X = X
        return self._X

    @property
    def L(self) -> np.ndarray:
        """The joint orthogonal complement (eq. 11), (nv, na): dq = L dqa, Phi L = 0."""
        Lm = self._cache.get("L")
        if Lm is None:
            chain = self.chain
            Lm = _identity_rows(chain).copy()
            Lm[chain.idx_u] = -self.X
            self._cache["L"] = Lm
        return Lm  # type: ignore[return-value]

    @property
    def Phi(self) -> np.ndarray:
        """The constraint Jacobian (eq. 5-6), (nc, nv), rows in {B} (:func:`noc.Phi`)."""
        if "Phi" not in self._cache:
            self._cache["Phi"] = self._to_world(self._P) if self.chain.nc else self._P.copy()
        return self._cache["Phi"]  # type: ignore[return-value]

    @property
    def Phi_a(self) -> np.ndarray:
        """The actuated columns of Phi (eq. 7), (nc, na)."""
        return self.Phi[:, self.chain.idx_a]

    @property
    def Phi_u(self) -> np.ndarray:
        """The passive columns of Phi (eq. 7), (nc, nv - na)."""
        return self.Phi[:, self.chain.idx_u]

    @property
    def closure_residual(self) -> float:
        """The norm of the closure residual phi(q) (eq. 2) [m, rad].

        From the state's own closure pass: equal to ``|chain.residual(q)|`` (its rows rotated).
        """
        if self._r is None:
            self._r = self.chain._evaluate(self.q, self._own("jac"))[0] if self.chain.nc \
                else np.zeros(0)
            self.chain._state_owner = self
        return float(np.linalg.norm(self._r))

    @property
    def condition_number(self) -> float:
        """The 2-norm condition number of Phi_u (by the SVD; 1.0 without passive joints)."""
        Pu = self._P[:, self.chain.idx_u]
        if Pu.size == 0:
            return 1.0
        s = np.linalg.svd(Pu, compute_uv=False)
        return float(s[0] / s[-1]) if s[-1] > 0.0 else float("inf")

    def passive(self, rhs: np.ndarray) -> np.ndarray:
        """The least-squares x of Phi_u x = rhs, rhs (nc,) or (nc, k) in {B}'s rows."""
        if not self.chain.nc:
            return np.zeros((len(self.chain.idx_u), *np.shape(rhs)[1:]))
        return self.factor.solve(self._to_local(np.asarray(rhs, dtype=float)))

    # ------------------------------------------------------------------ velocities

    def _actuated_rates(self, dqa: np.ndarray, ddqa: np.ndarray | None) -> None:
        """Set dq = L dqa and, with ddqa, ddq from one forwardKinematics(q, dq, [ddqa; 0]).

        dq_u = -Phi_u^+ Phi_a dqa (eq. 9) is computed as -Phi_u^+ (Phi v) with v = [dqa; 0]
        (no explicit X); the anchors' acceleration errors at [ddqa; 0] are
        Phi_a ddqa + gamma in the closure frames, so ddq_u = -Phi_u^+ (Phi_a ddqa + gamma):
        eq. 10 differentiated.
        """
        chain = self.chain
        idx_a, idx_u = chain.idx_a, chain.idx_u
        dq = np.zeros(chain.nv)
        dq[idx_a] = dqa
        if chain.nc:
            pinv = self.factor.pinv
            dq[idx_u] = -(pinv @ (self._P @ dq))
        self.dq = dq
        if ddqa is None:
            self.ddq = None
            return
        ddq = np.zeros(chain.nv)
        ddq[idx_a] = ddqa
        self._at_rest = not any(ddqa.tolist())  # ddqa = 0: the forces are the bias
        if chain.nc:
            model, data = chain.model, self._own("jac")
            pin.forwardKinematics(model, data, self.q, dq, ddq)
            e = np.empty(chain.nc)
            for cm, cd, rows, _ in chain._anchors:
                cm.calc(model, data, cd)
                e[rows] = cd.constraint_acceleration_error
            ddq[idx_u] = -(pinv @ e)
        self.ddq = ddq

    def _need(self, name: str) -> np.ndarray:
        value = getattr(self, name)
        if value is None:
            raise ShapeError(name, f"given to the noc.State (it was built without {name})",
                             None)
        return value

    def drift(self) -> np.ndarray:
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

    def L_dot_dqa(self) -> np.ndarray:
        """The velocity part L_dot dqa of ddq = L ddqa + L_dot dqa, (nv,).

        Zero on the actuated entries; on the passive ones the least-squares x of
        Phi_u x = -gamma.
        """
        chain = self.chain
        out = np.zeros(chain.nv)
        if chain.nc:
            out[chain.idx_u] = -self.passive(self.drift())
        return out

    def Phi_dot(self) -> np.ndarray:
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

    def L_dot(self) -> np.ndarray:
        """The time derivative of L, (nv, na): passive rows Y with Phi_u Y = -Phi_dot L."""
        chain = self.chain
        out = np.zeros((chain.nv, chain.na))
        if chain.nc:
            out[chain.idx_u] = -self.passive(self.Phi_dot() @ self.L)
        return out

    # ------------------------------------------------------------------ bodies (eq. 12-31)

    def K(self) -> np.ndarray:
        """The twist map (eq. 14-16), (6 nb, nv): t = K dq, rows [omega; v_com] in {B}."""
        if "K" not in self._cache:
            chain = self.chain
            model, data = chain.model, self._own("jac")
            out = np.empty((6 * len(chain.com_frames), chain.nv))
            for i, f in enumerate(chain.com_frames):
                J = pin.getFrameJacobian(model, data, f, _LWA)
                out[6 * i:6 * i + 3] = J[3:6]
                out[6 * i + 3:6 * i + 6] = J[0:3]
            self._cache["K"] = out
        return self._cache["K"]  # type: ignore[return-value]

    def K_dot(self) -> np.ndarray:
        """The time derivative of K along dq, (6 nb, nv); t_dot = K ddq + K_dot dq."""
        if "K_dot" not in self._cache:
            chain = self.chain
            model, data = chain.model, self._time_variation()
            out = np.empty((6 * len(chain.com_frames), chain.nv))
            for i, f in enumerate(chain.com_frames):
                J = pin.getFrameJacobianTimeVariation(model, data, f, _LWA)
                out[6 * i:6 * i + 3] = J[3:6]
                out[6 * i + 3:6 * i + 6] = J[0:3]
            self._cache["K_dot"] = out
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

    # ------------------------------------------------------------------ dynamics

    def tree_forces(self, tau_f: np.ndarray | None = None) -> np.ndarray:
        """rnea(q, dq, ddq) + tau_f, (nv,): the tree's joint forces for this motion."""
        tree = self._cache.get("rnea")
        if tree is None:
            if self.ddq is None:
                self._need("ddq")
            tree = self._cache["rnea"] = pin.rnea(self.chain.model, self._data, self.q,
                                                  self.dq, self.ddq)
        return tree if tau_f is None else tree + tau_f  # type: ignore[operator]

    def inverse_dynamics(self, tau_f: np.ndarray | None = None,
                         method: Method = "fast") -> np.ndarray:
        """Actuator forces (eq. 27, 29, 30), (na,) [N or N m].

        Args:
            tau_f: joint friction forces (nv,) taken from the actuators, or None.
            method: ``"fast"``: L^T (rnea + tau_f) = tree[a] - X^T tree[u];
                ``"noc"``: the paper's literal T^T (M t_dot + Omega M t - w_g) + L^T tau_f.
        """
        chain = self.chain
        if method == "noc":
            # T^T (M t_dot + Omega M t - w_g) over the bodies that carry mass (eq. 30)
            frames, joints, inertia_c, mass = _massive_bodies(chain)
            model, data = chain.model, self._own("jac")
            K = np.empty((6 * len(frames), chain.nv))
            for i, f in enumerate(frames):
                J = pin.getFrameJacobian(model, data, f, _LWA)
                K[6 * i:6 * i + 3], K[6 * i + 3:6 * i + 6] = J[3:6], J[0:3]
            R = np.array([data.oMi[j].rotation for j in joints])
            pin.forwardKinematics(model, data, self.q, self.dq, self._need("ddq"))
            self._have.discard("dJ")
            t_dot = np.empty((len(frames), 6))
            for i, f in enumerate(frames):
                acc = pin.getFrameClassicalAcceleration(model, data, f, _LWA)
                t_dot[i, :3], t_dot[i, 3:] = acc.angular, acc.linear
            t = (K @ self.dq).reshape(-1, 6)
            wrench = _wrenches(chain, R, inertia_c, mass, t, t_dot)
            tau = (wrench.reshape(-1) @ K) @ self.L
            return tau if tau_f is None else tau + self.L.T @ tau_f
        tree = self.tree_forces(tau_f)
        if not chain.nc:
            return tree[chain.idx_a]
        # tau_a = tree_a - X^T tree_u = (tree - Phi^T lambda)_a, lambda = Phi_u^+T tree_u
        lam = self.factor.pinv.T @ tree[chain.idx_u]
        return (tree - lam @ self._P)[chain.idx_a]

    def closure_forces(self, tau_f: np.ndarray | None = None) -> np.ndarray:
        """The closure forces lambda, (nc,) [N, N m]: on frame1's body, at its origin, in {B}.

        The least-squares solution of Phi_u^T lambda = (rnea + tau_f)[u] (the passive rows
        of M ddq + h + tau_f = S^T tau_a + Phi^T lambda).
        """
        chain = self.chain
        if not chain.nc:
            return np.zeros(0)
        tree = self.tree_forces(tau_f)
        return self._to_world(self.factor.pinv.T @ tree[chain.idx_u])

    def bias(self, tau_f: np.ndarray | None = None) -> np.ndarray:
        """The actuator forces at ddqa = 0 for this q, dq, (na,): tau_a = I ddqa + bias.

        From rnea at ddq = [0; -Phi_u^+ gamma] (eq. 33's C dqa - tau_g, plus L^T tau_f).
        """
        chain = self.chain
        key = "bias"
        if key not in self._cache:
            if self.ddq is not None and self._at_rest:
                zero = self
            else:
                zero = State.__new__(State)
                zero.__dict__.update(self.__dict__)
                zero._cache = {}
                zero._actuated_rates(self._need("dq")[chain.idx_a], np.zeros(chain.na))
            self._cache[key] = zero
        zero = self._cache[key]
        return zero.inverse_dynamics(tau_f)  # type: ignore[union-attr]

    def forward_dynamics(self, tau_a: np.ndarray, tau_f: np.ndarray | None = None
                         ) -> np.ndarray:
        """The actuated accelerations under tau_a (eq. 33 solved), (na,).

        I ddqa = tau_a - bias with I = L^T M(q) L (one crba), by Cholesky.

        Raises:
            SingularConfiguration: I is not positive definite.
        """
        from .dynamics import spd_solve

        rhs = np.asarray(tau_a, dtype=float) - self.bias(tau_f)
        return spd_solve(self.generalized_inertia(), rhs, self.q, symmetric=True)

    def _massive(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """K, K_dot (6 m, nv) and the rotations (m, 3, 3) of the m bodies that carry mass.

        Bodies without mass or inertia have M_i = 0 (eq. 20): they add exactly nothing to
        the sums of eq. 30 and 32, so these skip them.
        """
        if "massive" not in self._cache:
            chain = self.chain
            frames, joints, _, _ = _massive_bodies(chain)
            model = chain.model
            data = self._time_variation()
            K = np.empty((6 * len(frames), chain.nv))
            Kd = np.empty_like(K)
            for i, f in enumerate(frames):
                J = pin.getFrameJacobian(model, data, f, _LWA)
                K[6 * i:6 * i + 3], K[6 * i + 3:6 * i + 6] = J[3:6], J[0:3]
                J = pin.getFrameJacobianTimeVariation(model, data, f, _LWA)
                Kd[6 * i:6 * i + 3], Kd[6 * i + 3:6 * i + 6] = J[3:6], J[0:3]
            R = np.array([data.oMi[j].rotation for j in joints])
            self._cache["massive"] = (K, Kd, R)
        return self._cache["massive"]  # type: ignore[return-value]

    def joint_space_model(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """I, C, tau_g of eq. 32-33, (na, na), (na, na), (na,).

        I = T^T M T, C = T^T M T_dot + T^T Omega M T with T_dot = K_dot L + K L_dot, and
        tau_g = T^T w_g, summed over the bodies that carry mass with the blocks of eq. 20.
        """
        if "jsm" not in self._cache:
            chain = self.chain
            Lm = self.L
            L_dot = self.L_dot() if chain.nc else np.zeros_like(Lm)
            K, Kd, R = self._massive()
            _, _, inertia_c, mass = _massive_bodies(chain)
            m, na = mass.shape[0], chain.na
            Tm = K @ Lm
            Td = Kd @ Lm + K @ L_dot
            Tb, Tdb = Tm.reshape(m, 6, na), Td.reshape(m, 6, na)
            I_w = R @ inertia_c @ R.transpose(0, 2, 1)
            MT = np.empty_like(Tb)
            MT[:, :3] = I_w @ Tb[:, :3]
            MT[:, 3:] = mass[:, None, None] * Tb[:, 3:]
            MTd = np.empty_like(Tdb)
            MTd[:, :3] = I_w @ Tdb[:, :3]
            MTd[:, 3:] = mass[:, None, None] * Tdb[:, 3:]
            w = (K @ self._need("dq")).reshape(m, 6)[:, :3]
            # Omega_i M_i T_i: [omega_i]x times the angular rows, column by column
            a = MT[:, :3]
            OmMT = np.zeros_like(Tb)
            OmMT[:, 0] = w[:, 1, None] * a[:, 2] - w[:, 2, None] * a[:, 1]
            OmMT[:, 1] = w[:, 2, None] * a[:, 0] - w[:, 0, None] * a[:, 2]
            OmMT[:, 2] = w[:, 0, None] * a[:, 1] - w[:, 1, None] * a[:, 0]
            Tt = Tm.T
            inertia = Tt @ MT.reshape(6 * m, na)
            coriolis = Tt @ (MTd + OmMT).reshape(6 * m, na)
            g = np.asarray(chain.model.gravity.linear)
            tau_g = (mass[:, None] * g) .reshape(-1) @ Tb[:, 3:].reshape(3 * m, na) \
                if m else np.zeros(na)
            self._cache["jsm"] = (0.5 * (inertia + inertia.T), coriolis, tau_g)
        return self._cache["jsm"]  # type: ignore[return-value]

    def generalized_inertia(self) -> np.ndarray:
        """I = L^T M(q) L (eq. 32), (na, na), from one crba."""
        inertia = self._cache.get("I")
        if inertia is None:
            Mq = pin.crba(self.chain.model, self._data, self.q)
            self._have.discard("dJ")
            Lm = self.L
            inertia = Lm.T @ (Mq @ Lm)
            inertia = self._cache["I"] = 0.5 * (inertia + inertia.T)
        return inertia  # type: ignore[return-value]

    def __repr__(self) -> str:
        return (f"State(q={np.round(self.q, 6)}, dq={'given' if self.dq is not None else None}"
                f", ddq={'given' if self.ddq is not None else None})")


# ---------------------------------------------------------------------- per-chain constants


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


def _identity_rows(chain: ClosedChain) -> np.ndarray:
    """L's actuated rows (the identity) in an (nv, na) array of zeros, cached per chain."""
    cached = getattr(chain, "_noc_L0", None)
    if cached is None:
        cached = np.zeros((chain.nv, chain.na))
        cached[chain.idx_a, np.arange(chain.na)] = 1.0
        chain._noc_L0 = cached
    return cached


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


def _wrenches(chain: ClosedChain, R: np.ndarray, inertia_c: np.ndarray, mass: np.ndarray,
              t: np.ndarray, t_dot: np.ndarray) -> np.ndarray:
    """M_i t_dot_i + Omega_i M_i t_i - w_i^g per body (eq. 19, 28), (m, 6)."""
    I_w = R @ inertia_c @ R.transpose(0, 2, 1)
    w = t[:, :3]
    Iw = (I_w @ w[:, :, None])[:, :, 0]
    out = np.empty_like(t)
    out[:, :3] = (I_w @ t_dot[:, :3, None])[:, :, 0]
    out[:, 0] += w[:, 1] * Iw[:, 2] - w[:, 2] * Iw[:, 1]
    out[:, 1] += w[:, 2] * Iw[:, 0] - w[:, 0] * Iw[:, 2]
    out[:, 2] += w[:, 0] * Iw[:, 1] - w[:, 1] * Iw[:, 0]
    out[:, 3:] = mass[:, None] * (t_dot[:, 3:] - np.asarray(chain.model.gravity.linear))
    return out
