"""Hybrid dynamics at one sample: idle coordinates and redundant actuation (issue 24, 2-3).

:class:`HybridTerms` is the part of :class:`noc.State` for the chains of
:mod:`noc.model.idle` (``chain._idle`` not None); the common chain never reaches it.

Idle coordinates. N (nv, ni) is an orthonormal basis of the idle directions at the sample: the
null space of Phi_u (from its SVD, :class:`noc._linalg.MinimumNormFactor`), turned within its
span to be closest to the previous sample's N, or to the reference's (so that an idle velocity
means the same thing along a motion). The velocity is the minimum-norm one plus the idle
velocity, dq = L dqa + N dq_idle (L = [1; -Phi_u^+ Phi_a] is orthogonal to N). The
acceleration is hybrid: ddqa is prescribed, the idle accelerations are free and no generalized
force acts along N:

    ddq = ddq0 + N y,   N^T (M ddq + h + tau_f) = 0,   so   (N^T M N) y = -N^T (M ddq0 + h + tau_f)

with ddq0 = [ddqa; -Phi_u^+ (Phi_a ddqa + gamma)], orthogonal to N. Then tau_a = L^T (M ddq + h
+ tau_f) and M ddq + h + tau_f - S^T tau_a lies in the range of Phi^T: the forward dynamics
with S^T tau_a gives ddq back. The idle velocities are N^T dq, the idle accelerations N^T ddq.
The generalized inertia seen by the actuators is the Schur complement
I = L^T M L - L^T M N (N^T M N)^-1 N^T M L.

Redundant actuation (``internal`` > 0). The given dqa, ddqa must keep the closures
(``|Phi dq|``, ``|Phi ddq + gamma|`` at most ``CONSISTENT`` relative; else
:class:`~noc.errors.InconsistentActuation`). With B an orthonormal basis of null(Phi), the
actuator forces solve (S B)^T tau_a = B^T (M ddq + h + tau_f); the default is the solution of
least 2-norm, ``actuator_weights`` w > 0 give the least sum w_i tau_a,i^2. The internal-force
directions, the null space of (S B)^T, move nothing. The forward dynamics under any tau_a is
the constrained one: ddq = ddq_p + B y with (B^T M B) y = B^T (S^T tau_a - tau_f - M ddq_p - h).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .._linalg import MinimumNormFactor, PassiveFactor, spd_solve
from ..errors import InconsistentActuation, InvalidChain
from ..model.driven import driven
from ..model.idle import aligned, null_basis
from .bodies import BodyTerms
from .forces import ForceTerms, Method
from .protocol import Sample

__all__ = ["CONSISTENT", "HybridTerms"]

#: Largest closure residual of a redundantly actuated dq or ddq, relative to max(1, |L dqa|)
#: (or |ddq|): the rates given must keep the closures.
CONSISTENT = 1e-8


def _solve_sym(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The least-norm x = A^+ b for a small symmetric positive semi-definite A."""
    if A.size == 0:
        return np.zeros(A.shape[1:] if b.ndim == 1 else (A.shape[1], b.shape[1]))
    w, V = np.linalg.eigh(0.5 * (A + A.T))
    keep = w > 1e-12 * max(float(w[-1]), 1e-300)
    return V[:, keep] @ ((V[:, keep].T @ b) / (w[keep] if b.ndim == 1 else w[keep, None]))


class HybridTerms:
    """Idle coordinates and redundant actuation of a :class:`noc.State` (a mixin)."""

    # ------------------------------------------------------------------ idle basis

    def _general_factor(self: Sample) -> MinimumNormFactor | PassiveFactor:
        """Phi_u factorised for a general chain: minimum-norm at rank nu - ni if idle."""
        chain = self.chain
        ni = len(chain._idle.idle)
        Pu = self._P[:, chain.idx_u]
        if ni:
            return MinimumNormFactor(Pu, self.q, chain.singular_threshold, Pu.shape[1] - ni)
        return PassiveFactor(Pu, self.q, chain.singular_threshold)

    @property
    def idle_basis(self: Sample) -> np.ndarray:
        """N, the idle directions at this sample, (nv, ni), orthonormal, continuous."""
        N = self._cache.get("N")
        if N is None:
            chain = self.chain
            analysis = chain._idle
            ni = 0 if analysis is None else len(analysis.idle)
            N = np.zeros((chain.nv, ni))
            if ni:
                N[chain.idx_u] = self.factor.null
                reference = self._N_previous
                N = aligned(N, analysis.N if reference is None else reference)
            self._cache["N"] = N
        return N  # type: ignore[return-value]

    def idle_velocity(self: Sample) -> np.ndarray:
        """The idle velocities N^T dq, (ni,) [rad/s]."""
        return self.idle_basis.T @ self._need("dq")

    def idle_acceleration(self: Sample) -> np.ndarray:
        """The idle accelerations N^T ddq, (ni,) [rad/s^2] (hybrid: no force on them)."""
        return self.idle_basis.T @ self._need("ddq")

    # ------------------------------------------------------------------ rates

    def _mass_matrix(self: Sample) -> np.ndarray:
        Mq = self._cache.get("crba")
        if Mq is None:
            Mq = pin.crba(self.chain.model, self._own("jac"), self.q)
            self._have.discard("dJ")
            Mq = self._cache["crba"] = np.triu(Mq) + np.triu(Mq, 1).T
        return Mq  # type: ignore[return-value]

    def _general_rates(self: Sample, ddqa: np.ndarray | None, dq_idle: np.ndarray | None
                       ) -> None:
        """Complete the rates of a general chain from the state's minimum-norm ones."""
        chain = self.chain
        analysis = chain._idle
        N = self.idle_basis
        if dq_idle is not None and N.shape[1]:
            self.dq = self.dq + N @ dq_idle
            self._cache.pop("drift", None)
            if ddqa is not None:
                self.ddq = self._particular(ddqa)
        if analysis.internal and chain.nc:
            self._consistent("dqa", self.Phi @ self.dq, self.dq)
            if ddqa is not None:
                self._consistent("ddqa", self.Phi @ self.ddq + self.drift(), self.ddq)
        if ddqa is not None and N.shape[1]:
            self.ddq = self._hybrid(self.ddq, None)

    def _particular(self: Sample, ddqa: np.ndarray) -> np.ndarray:
        """ddq0 = [ddqa; -Phi_u^+ (Phi_a ddqa + gamma)], (nv,), at the state's dq."""
        chain = self.chain
        ddq = np.zeros(chain.nv)
        ddq[chain.idx_a] = ddqa
        if chain.nc:
            ddq[chain.idx_u] = -self.passive(self.Phi_a @ ddqa + self.drift())
        return ddq

    def _consistent(self: Sample, what: str, residual: np.ndarray, rate: np.ndarray) -> None:
        """Refuse redundantly actuated rates whose closure residual (in {B}) is not zero.

        The gap reported is the joint's: the rates that the driving actuators imply for the
        other actuated joints (least squares on the closures) minus the given ones.
        """
        scale = max(1.0, float(np.abs(rate).max(initial=0.0)))
        if float(np.abs(residual).max(initial=0.0)) <= CONSISTENT * scale:
            return
        chain = self.chain
        view = driven(chain)
        Phi = self.Phi
        x = np.zeros(chain.nv)
        x[view.idx_a] = rate[view.idx_a]
        # Phi x + d = 0 with the drivers' rates: d = residual - Phi rate (the drift, or 0)
        rhs = residual - Phi @ rate + Phi[:, view.idx_a] @ rate[view.idx_a]
        x[view.idx_u] = -np.linalg.lstsq(Phi[:, view.idx_u], rhs, rcond=1e-12)[0]
        others = chain.idx_a[view.others]
        gap = np.abs(x[others] - rate[others])
        k = int(np.argmax(gap))
        raise InconsistentActuation(what, float(gap[k]), chain.actuated[view.others[k]],
                                    CONSISTENT * scale)

    def _hybrid_parts(self: Sample, ddq0: np.ndarray, tau_f: np.ndarray | None
                      ) -> tuple[np.ndarray, np.ndarray]:
        """ddq0 + N y with no generalized force along N, and rnea(q, dq, that ddq) (nv,).

        The force along N is N_u^T (w_u - Phi_u^T Phi_u^+T w_u) (w = rnea + tau_f; equal to
        N^T w as Phi_u N_u = 0): N's round-off then multiplies what the closures do not carry,
        not w, which keeps a spin of tiny inertia (1e-11 kg m^2) at round-off, not 1e-6.
        """
        N = self.idle_basis
        Mq = self._mass_matrix()
        chain = self.chain
        w0 = pin.rnea(chain.model, self._own("jac"), self.q, self.dq, ddq0)
        w = w0 if tau_f is None else w0 + tau_f
        u = chain.idx_u
        w_u = w[u]
        factor = self.factor
        if chain.nc and N.shape[1] and isinstance(factor, MinimumNormFactor):
            w_u = w_u - self._P[:, u].T @ (factor.pinv.T @ w_u)
        MN = Mq @ N
        y = _solve_sym(N.T @ MN, -(N[u].T @ w_u))
        return ddq0 + N @ y, w0 + MN @ y

    def _hybrid(self: Sample, ddq0: np.ndarray, tau_f: np.ndarray | None) -> np.ndarray:
        """The hybrid ddq from ddq0, with the rnea cache set to match."""
        ddq, self._cache["rnea"] = self._hybrid_parts(ddq0, tau_f)
        return ddq

    def _with_friction(self: Sample, tau_f: np.ndarray | None) -> None:
        """Redo the idle accelerations with the friction forces (once per state)."""
        if tau_f is None or not self.idle_basis.shape[1] or self._cache.get("friction_done"):
            return
        self._cache["friction_done"] = True
        self.ddq = self._hybrid(self.ddq, tau_f)
        for key in ("twist_rates", "tau_general", "bias"):
            self._cache.pop(key, None)

    # ------------------------------------------------------------------ forces

    def _null_phi(self: Sample) -> np.ndarray:
        """B, an orthonormal basis of null(Phi) at the sample, (nv, dof)."""
        B = self._cache.get("B")
        if B is None:
            chain = self.chain
            B = (null_basis(self._P)[0] if chain.nc else np.eye(chain.nv))
            self._cache["B"] = B
        return B  # type: ignore[return-value]

    def _general_forces(self: Sample, tau_f: np.ndarray | None) -> np.ndarray:
        """tau_a of a redundantly actuated chain: the least (weighted) norm solution."""
        tau = self._cache.get("tau_general")
        if tau is None:
            chain = self.chain
            self._with_friction(tau_f)
            w = self.tree_forces(tau_f)
            B = self._null_phi()
            D = self._scale()
            A = (B[chain.idx_a] * D[:, None]).T  # (S B)^T D, (dof, na)
            driven = chain.dof - len(chain.idle)
            U, s, Vt = np.linalg.svd(A, full_matrices=False)
            t = Vt[:driven].T @ ((U[:, :driven].T @ (B.T @ w)) / s[:driven])
            tau = self._cache["tau_general"] = D * t
        return tau  # type: ignore[return-value]

    def _scale(self: Sample) -> np.ndarray:
        """D = 1 / sqrt(actuator_weights), (na,)."""
        weights = self._weights
        return np.ones(self.chain.na) if weights is None else 1.0 / np.sqrt(weights)

    def internal_force_directions(self: Sample) -> np.ndarray:
        """An orthonormal basis of the internal actuator forces here, (na, k).

        The null space of (S B)^T: actuator forces tau_a + E c (any c) produce the same
        motion. (na, 0) without redundant actuation.
        """
        chain = self.chain
        k = 0 if chain._idle is None else chain._idle.internal
        if not k:
            return np.zeros((chain.na, 0))
        SB = self._null_phi()[chain.idx_a]
        U = np.linalg.svd(SB)[0]
        return U[:, chain.na - k:]

    def _general_closure_forces(self: Sample, tau_f: np.ndarray | None) -> np.ndarray:
        """The least-norm lambda of M ddq + h + tau_f = S^T tau_a + Phi^T lambda, in {B}."""
        chain = self.chain
        rhs = self.tree_forces(tau_f).copy()
        rhs[chain.idx_a] -= self._general_forces(tau_f)
        return np.linalg.lstsq(self.Phi.T, rhs, rcond=1e-12)[0]

    # ------------------------------------------------------------------ forward

    def _general_forward(self: Sample, tau_a: np.ndarray, tau_f: np.ndarray | None
                         ) -> np.ndarray:
        """The constrained ddqa under tau_a (na,) at the state's q, dq (any chain)."""
        chain = self.chain
        dq = self._need("dq")
        ddq_p = np.zeros(chain.nv)
        if chain.nc:  # the least-norm particular solution of Phi ddq = -gamma
            ddq_p = np.linalg.lstsq(self.Phi, -self.drift(), rcond=1e-12)[0]
        B = self._null_phi()
        Mq = self._mass_matrix()
        w = pin.rnea(chain.model, self._own("jac"), self.q, dq, ddq_p)
        if tau_f is not None:
            w = w + tau_f
        rhs = -(B.T @ w) + B[chain.idx_a].T @ np.asarray(tau_a, dtype=float)
        y = spd_solve(B.T @ Mq @ B, rhs, self.q)
        return (ddq_p + B @ y)[chain.idx_a]

    def _schur_inertia(self: Sample) -> np.ndarray:
        """I = L^T M L - L^T M N (N^T M N)^+ N^T M L (na, na): idle chains."""
        inertia = self._cache.get("I")
        if inertia is None:
            Mq, Lm, N = self._mass_matrix(), self.L, self.idle_basis
            ML, MN = Mq @ Lm, Mq @ N
            inertia = Lm.T @ ML - (MN.T @ Lm).T @ _solve_sym(N.T @ MN, MN.T @ Lm)
            inertia = self._cache["I"] = 0.5 * (inertia + inertia.T)
        return inertia  # type: ignore[return-value]

    # ------------------------------------------------------------------ the state's terms

    @property
    def rank(self: Sample) -> int:
        """The rank of Phi here: nv - na (:attr:`ForceTerms.rank`), or nv - dof if general."""
        chain = self.chain
        if chain._idle is None:
            return ForceTerms.rank.fget(self)  # type: ignore[attr-defined]
        _ = self.X
        return chain.nv - chain.dof

    def inverse_dynamics(self: Sample, tau_f: np.ndarray | None = None,
                         method: Method = "fast") -> np.ndarray:
        """Actuator forces (eq. 27, 29, 30), (na,) [N or N m]: :meth:`ForceTerms.inverse_dynamics`.

        With idle coordinates, at the hybrid ddq (no force along the idle directions, friction
        included); with redundant actuation, the least (weighted) norm solution (module notes).
        """
        analysis = self.chain._idle
        if analysis is None:
            return ForceTerms.inverse_dynamics(self, tau_f, method)
        if analysis.internal:
            if method != "fast":
                self._refuse_literal()
            return self._general_forces(tau_f).copy()
        self._with_friction(tau_f)
        return ForceTerms.inverse_dynamics(self, tau_f, method)

    def closure_forces(self: Sample, tau_f: np.ndarray | None = None) -> np.ndarray:
        """The closure forces lambda, (nc,) [N, N m]: :meth:`ForceTerms.closure_forces`."""
        analysis = self.chain._idle
        if analysis is None:
            return ForceTerms.closure_forces(self, tau_f)
        if analysis.internal:
            return self._general_closure_forces(tau_f)
        self._with_friction(tau_f)
        return ForceTerms.closure_forces(self, tau_f)

    def bias(self: Sample, tau_f: np.ndarray | None = None) -> np.ndarray:
        """The actuator forces at ddqa = 0, (na,): :meth:`ForceTerms.bias` (hybrid if idle).

        Raises:
            InvalidChain: the chain is redundantly actuated (no unique bias).
        """
        analysis = self.chain._idle
        if analysis is None:
            return ForceTerms.bias(self, tau_f)
        if analysis.internal:
            self._refuse_joint_space()
        key = "bias" if tau_f is None else "bias_f"
        if key not in self._cache:
            ddq0 = self._particular(np.zeros(self.chain.na))
            w = self._hybrid_parts(ddq0, tau_f)[1]
            self._cache[key] = self.L.T @ (w if tau_f is None else w + tau_f)
        return self._cache[key]  # type: ignore[return-value]

    def generalized_inertia(self: Sample) -> np.ndarray:
        """I (na, na): L^T M L, or with idle coordinates its Schur complement (module notes).

        Raises:
            InvalidChain: the chain is redundantly actuated (I is singular).
        """
        analysis = self.chain._idle
        if analysis is None:
            return ForceTerms.generalized_inertia(self)
        if analysis.internal:
            self._refuse_joint_space()
        return self._schur_inertia()

    def forward_dynamics(self: Sample, tau_a: np.ndarray, tau_f: np.ndarray | None = None
                         ) -> np.ndarray:
        """The actuated accelerations under tau_a, (na,): :meth:`ForceTerms.forward_dynamics`.

        For idle coordinates and redundant actuation, the constrained dynamics on null(Phi).
        """
        if self.chain._idle is None:
            return ForceTerms.forward_dynamics(self, tau_a, tau_f)
        return self._general_forward(tau_a, tau_f)

    def joint_space_model(self: Sample) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """I, C, tau_g of eq. 32-33: :meth:`BodyTerms.joint_space_model`, or the hybrid one.

        With idle coordinates (zero idle velocity), tau_a = I ddqa + C dqa - tau_g with
        Pi = 1 - M N (N^T M N)^-1 N^T (no force along the idle directions):
        I = L^T Pi M L (the Schur complement), C = L^T Pi (M L_dot + C_tree L) (C_tree:
        Pinocchio's Coriolis matrix) and tau_g = -L^T Pi g. C is one factorisation of the
        velocity terms; I_dot - 2 C is not skew-symmetric here.

        Raises:
            InvalidChain: the chain is redundantly actuated, or the state has idle velocities.
        """
        analysis = self.chain._idle
        if analysis is None:
            return BodyTerms.joint_space_model(self)
        dq = self._need("dq")
        spin = float(np.abs(self.idle_velocity()).max(initial=0.0))
        if analysis.internal or spin > 1e-12 * max(1.0, float(np.abs(dq).max())):
            self._refuse_joint_space()
        if "jsm" not in self._cache:
            chain = self.chain
            model, data = chain.model, self._own("jac")
            Mq, Lm, N = self._mass_matrix(), self.L, self.idle_basis
            MN = Mq @ N

            def project(x: np.ndarray) -> np.ndarray:  # Pi x = x - M N (N^T M N)^+ N^T x
                return x - MN @ _solve_sym(N.T @ MN, N.T @ x)

            Cq = pin.computeCoriolisMatrix(model, data, self.q, dq)
            g = pin.computeGeneralizedGravity(model, data, self.q)
            self._have.discard("dJ")
            L_dot = self.L_dot() if chain.nc else np.zeros_like(Lm)
            inertia = Lm.T @ project(Mq @ Lm)
            coriolis = Lm.T @ project(Mq @ L_dot + Cq @ Lm)
            tau_g = -(Lm.T @ project(g))
            self._cache["jsm"] = (0.5 * (inertia + inertia.T), coriolis, tau_g)
        return self._cache["jsm"]  # type: ignore[return-value]

    def _refuse_joint_space(self: Sample) -> None:
        raise InvalidChain("the joint-space model (I, C, tau_g) of a redundantly actuated "
                           "chain, or of a state with idle velocities, is not computed; use "
                           "noc.inverse_dynamics and noc.forward_dynamics, which are")

    def _refuse_literal(self: Sample) -> None:
        raise InvalidChain("method='noc' (the paper's literal eq. 30) needs as many actuated "
                           "joints as driven motions; this chain is redundantly actuated: use "
                           "method='fast'")
