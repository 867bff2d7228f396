"""Forces at one sample: actuator forces, closure forces, eq. 33 (paper eq. 27-33).

:class:`ForceTerms` is the part of :class:`noc.State` that turns the state's motion into
forces: the tree's joint forces rnea(q, dq, ddq) (once per state), the actuator forces
tau_a = L^T (rnea + tau_f) = tree[a] - X^T tree[u] (eq. 27, 29) or the paper's literal eq. 30,
the closure forces that the NOC eliminates, and the forward dynamics of eq. 33 with
I = L^T M(q) L (one crba) and the bias at ddqa = 0.

The closure forces lambda_k act on the body of closure k's frame1, at the frame's origin, in
{B} [N, N m] for a point or a weld; for the other kinds they are the rows' components in c1
(forces at frame2's origin, moments about the rows' axes, :mod:`noc.model.kinds`), for a
joint coupling the generalized force on joint1; they solve Phi_u^T lambda = tree[u] in the
least-squares sense.

Redundant closure rows (nc > rank Phi = nv - na) make the closure forces statically
indeterminate: every lambda + n with n in the null space of Phi^T (of dimension nc - rank)
produces the same motion under the same actuator forces. The state returns the minimum-norm
lambda (the one in the range of Phi, as ``pinv(Phi^T)`` gives and as Pinocchio's proximal
``constraintDynamics`` converges to), and :meth:`ForceTerms.closure_forces_determined` says
which of its components all solutions share.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import pinocchio as pin

from .protocol import Sample

__all__ = ["DETERMINED_TOL", "ForceTerms", "Method"]

Method = Literal["fast", "noc"]

#: A closure-force component is determined when the norm of its projection on the null space
#: of Phi^T (the largest change a unit statically indeterminate force makes in it) is below
#: this: exactly 0 in exact arithmetic, about 1e-16 cond(Phi_u) in floating point.
DETERMINED_TOL = 1e-8


class ForceTerms:
    """Forces of a :class:`noc.State` (a mixin: the state supplies q, dq, ddq and L)."""

    def tree_forces(self: Sample, tau_f: np.ndarray | None = None) -> np.ndarray:
        """rnea(q, dq, ddq) + tau_f, (nv,): the tree's joint forces for this motion."""
        tree = self._cache.get("rnea")
        if tree is None:
            if self.ddq is None:
                self._need("ddq")
            chain = self.chain
            data = self._data if chain._state_owner is self else self._own("jac")
            tree = self._cache["rnea"] = pin.rnea(chain.model, data, self.q, self.dq, self.ddq)
        return tree if tau_f is None else tree + tau_f  # type: ignore[operator]

    def inverse_dynamics(self: Sample, tau_f: np.ndarray | None = None,
                         method: Method = "fast") -> np.ndarray:
        """Actuator forces (eq. 27, 29, 30), (na,) [N or N m].

        Args:
            tau_f: joint friction forces (nv,) taken from the actuators, or None.
            method: ``"fast"``: L^T (rnea + tau_f) = tree[a] - X^T tree[u];
                ``"noc"``: the paper's literal T^T (M t_dot + Omega M t - w_g) + L^T tau_f.
        """
        chain = self.chain
        if method != "fast":
            tau = self._literal_forces()
            return tau if tau_f is None else tau + self.L.T @ tau_f
        tree = self.tree_forces(tau_f)
        if not chain.nc:
            return tree[chain.idx_a]
        # tau_a = tree_a - X^T tree_u = (tree - Phi^T lambda)_a, lambda = Phi_u^+T tree_u
        lam = tree[chain.idx_u] @ (self._factor or self.factor).pinv
        return (tree - lam @ self._P)[chain.idx_a]

    def closure_forces(self: Sample, tau_f: np.ndarray | None = None) -> np.ndarray:
        """The closure forces lambda, (nc,) [N, N m]: on frame1's body (rows as the module notes).

        The least-squares solution of Phi_u^T lambda = (rnea + tau_f)[u] (the passive rows
        of M ddq + h + tau_f = S^T tau_a + Phi^T lambda); with redundant closure rows the
        minimum-norm one, (Phi_u^T)^+ (rnea + tau_f)[u], which is also the minimum-norm
        solution of the whole equation (see the module notes and
        :meth:`closure_forces_determined`).
        """
        chain = self.chain
        if not chain.nc:
            return np.zeros(0)
        tree = self.tree_forces(tau_f)
        return self._to_world(self.factor.solve_transpose(tree[chain.idx_u]))

    @property
    def rank(self: Sample) -> int:
        """The rank of Phi here, nv - na, known from the factorisation (no SVD).

        Raises:
            SingularConfiguration, MobilityError: as :attr:`X` (the NOC does not solve here).
        """
        _ = self.X
        return len(self.chain.idx_u)

    @property
    def redundant_rows(self: Sample) -> int:
        """The number of redundant closure rows here, nc - rank (0: none)."""
        return self.chain.nc - self.rank

    def closure_force_null_space(self: Sample) -> np.ndarray:
        """An orthonormal basis of the null space of Phi^T in {B}, (nc, nc - rank).

        The statically indeterminate closure forces: lambda + N c for any c (nc - rank,) is
        also a solution. From the SVD Phi = U S V^T of {B}'s Phi: the last nc - rank columns of
        U, with rank = nv - na (:attr:`State.rank`); (nc, 0) without redundant rows (no SVD).

        Raises:
            SingularConfiguration, MobilityError: as :attr:`State.X`.
        """
        basis = self._cache.get("null_PhiT")
        if basis is None:
            chain, rank = self.chain, self.rank
            if chain.nc == rank:
                basis = np.zeros((chain.nc, 0))
            else:
                basis = np.linalg.svd(self.Phi)[0][:, rank:]
            self._cache["null_PhiT"] = basis
        return basis  # type: ignore[return-value]

    def closure_forces_determined(self: Sample) -> np.ndarray:
        """Which components of :meth:`closure_forces` are determined, (nc,) bool, in {B}.

        Component i is determined when every solution lambda agrees on it, i.e. e_i is
        orthogonal to the null space of Phi^T: the norm of row i of
        :meth:`closure_force_null_space` is at most :data:`DETERMINED_TOL`. The others are
        statically indeterminate: the minimum-norm solution is one choice among many. All True
        without redundant rows. The mask depends on the frame of the components ({B}).
        """
        N = self.closure_force_null_space()
        if N.shape[1] == 0:
            return np.ones(self.chain.nc, dtype=bool)
        return np.sqrt(np.einsum("ij,ij->i", N, N)) <= DETERMINED_TOL

    def bias(self: Sample, tau_f: np.ndarray | None = None) -> np.ndarray:
        """The actuator forces at ddqa = 0 for this q, dq, (na,): tau_a = I ddqa + bias.

        From rnea at ddq = [0; -Phi_u^+ gamma] (eq. 33's C dqa - tau_g, plus L^T tau_f).
        """
        chain = self.chain
        key = "bias"
        if key not in self._cache:
            if self.ddq is not None and self._at_rest:
                zero = self
            else:
                zero = type(self).__new__(type(self))
                zero.__dict__.update(self.__dict__)
                zero._cache = {}
                zero._actuated_rates(self._need("dq")[chain.idx_a], np.zeros(chain.na))
            self._cache[key] = zero
        zero = self._cache[key]
        return zero.inverse_dynamics(tau_f)  # type: ignore[union-attr]

    def forward_dynamics(self: Sample, tau_a: np.ndarray, tau_f: np.ndarray | None = None
                         ) -> np.ndarray:
        """The actuated accelerations under tau_a (eq. 33 solved), (na,).

        I ddqa = tau_a - bias with I = L^T M(q) L (one crba), by Cholesky.

        Raises:
            SingularConfiguration: I is not positive definite.
        """
        from .._linalg import spd_solve

        rhs = np.asarray(tau_a, dtype=float) - self.bias(tau_f)
        return spd_solve(self.generalized_inertia(), rhs, self.q, symmetric=True)

    def generalized_inertia(self: Sample) -> np.ndarray:
        """I = L^T M(q) L (eq. 32), (na, na), from one crba."""
        inertia = self._cache.get("I")
        if inertia is None:
            Mq = pin.crba(self.chain.model, self._own("jac"), self.q)
            self._have.discard("dJ")
            Lm = self.L
            inertia = Lm.T @ (Mq @ Lm)
            inertia = self._cache["I"] = 0.5 * (inertia + inertia.T)
        return inertia  # type: ignore[return-value]
