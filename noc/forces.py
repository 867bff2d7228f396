"""Forces at one sample: actuator forces, closure forces, eq. 33 (paper eq. 27-33).

:class:`ForceTerms` is the part of :class:`noc.State` that turns the state's motion into
forces: the tree's joint forces rnea(q, dq, ddq) (once per state), the actuator forces
tau_a = L^T (rnea + tau_f) = tree[a] - X^T tree[u] (eq. 27, 29) or the paper's literal eq. 30,
the closure forces that the NOC eliminates, and the forward dynamics of eq. 33 with
I = L^T M(q) L (one crba) and the bias at ddqa = 0.

The closure forces lambda_k act on the body of closure k's frame1, at the frame's origin, in
{B} [N, N m]; they solve Phi_u^T lambda = tree[u] in the least-squares sense.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

import numpy as np
import pinocchio as pin

if TYPE_CHECKING:
    from .state import State

__all__ = ["ForceTerms", "Method"]

Method = Literal["fast", "noc"]


class ForceTerms:
    """Forces of a :class:`noc.State` (a mixin: the state supplies q, dq, ddq and L)."""

    def tree_forces(self: State, tau_f: np.ndarray | None = None) -> np.ndarray:
        """rnea(q, dq, ddq) + tau_f, (nv,): the tree's joint forces for this motion."""
        tree = self._cache.get("rnea")
        if tree is None:
            if self.ddq is None:
                self._need("ddq")
            chain = self.chain
            data = self._data if chain._state_owner is self else self._own("jac")
            tree = self._cache["rnea"] = pin.rnea(chain.model, data, self.q, self.dq, self.ddq)
        return tree if tau_f is None else tree + tau_f  # type: ignore[operator]

    def inverse_dynamics(self: State, tau_f: np.ndarray | None = None,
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

    def closure_forces(self: State, tau_f: np.ndarray | None = None) -> np.ndarray:
        """The closure forces lambda, (nc,) [N, N m]: on frame1's body, at its origin, in {B}.

        The least-squares solution of Phi_u^T lambda = (rnea + tau_f)[u] (the passive rows
        of M ddq + h + tau_f = S^T tau_a + Phi^T lambda).
        """
        chain = self.chain
        if not chain.nc:
            return np.zeros(0)
        tree = self.tree_forces(tau_f)
        return self._to_world(self.factor.solve_transpose(tree[chain.idx_u]))

    def bias(self: State, tau_f: np.ndarray | None = None) -> np.ndarray:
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

    def forward_dynamics(self: State, tau_a: np.ndarray, tau_f: np.ndarray | None = None
                         ) -> np.ndarray:
        """The actuated accelerations under tau_a (eq. 33 solved), (na,).

        I ddqa = tau_a - bias with I = L^T M(q) L (one crba), by Cholesky.

        Raises:
            SingularConfiguration: I is not positive definite.
        """
        from .dynamics import spd_solve

        rhs = np.asarray(tau_a, dtype=float) - self.bias(tau_f)
        return spd_solve(self.generalized_inertia(), rhs, self.q, symmetric=True)

    def generalized_inertia(self: State) -> np.ndarray:
        """I = L^T M(q) L (eq. 32), (na, na), from one crba."""
        inertia = self._cache.get("I")
        if inertia is None:
            Mq = pin.crba(self.chain.model, self._own("jac"), self.q)
            self._have.discard("dJ")
            Lm = self.L
            inertia = Lm.T @ (Mq @ Lm)
            inertia = self._cache["I"] = 0.5 * (inertia + inertia.T)
        return inertia  # type: ignore[return-value]
