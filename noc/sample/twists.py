"""Body twists, the twist map K, the NOC T = K L, and the block matrices M, Omega, w_g.

The paper's twist of body i is t_i = [omega_i; v_i] (eq. 12, 14): its angular velocity and the
velocity of its centre of mass, both in the base frame {B}. Stacking all bodies gives
t = K dq (eq. 16) and, with dq = L dqa, t = T dqa where T = K L is the natural orthogonal
complement (eq. 17-18). The inertia wrench of body i is -M_i t_dot_i - Omega_i M_i t_i (eq. 19)
with M_i = diag(I_i, m_i 1) and Omega_i = diag([omega_i]x, 0) (eq. 20), I_i the inertia about
the centre of mass in {B}; the gravity wrench is w_i^g = [0; m_i g] (eq. 28).

Sizes: q has nq entries, dq and ddq nv; K, K_dot have nv columns and T = K L has na. A
free-flyer or spherical joint is one body with 3 or 6 velocity columns, so nq != nv is handled
by Pinocchio's Jacobians.

Conventions:
    Bodies are Pinocchio's: body i moves with joint i (``chain.body_names``), including
    massless ones (their blocks are zero). K has 6 rows per body, [omega; v] in {B}; its
    columns are in Pinocchio's velocity order. Pinocchio's motion vectors are
    [linear; angular]: the swap to the paper's order happens in :mod:`noc.sample.bodies`, which
    these functions call through a :class:`noc.State` built for the one call (several
    quantities at one sample: build the state once and ask it).
"""

from __future__ import annotations

import numpy as np

from ..model.chain import ClosedChain, check_chain
from .bodies import w_g_of
from .state import State

__all__ = ["K", "M", "T", "K_dot", "Omega", "twist_rates", "twists", "w_g"]


def _state(chain: ClosedChain, q: np.ndarray, dq: np.ndarray | None = None,
           ddq: np.ndarray | None = None) -> State:
    return State(check_chain(chain), q, dq, ddq)


def K(chain: ClosedChain, q: np.ndarray) -> np.ndarray:
    """The twist map (eq. 14-16): t = K dq, shape (6 nb, nv), rows [omega; v_com] in {B}."""
    return _state(chain, q).K()


def K_dot(chain: ClosedChain, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """The time derivative of K along dq, shape (6 nb, nv); t_dot = K ddq + K_dot dq."""
    return _state(chain, q, dq).K_dot()


def T(chain: ClosedChain, q: np.ndarray) -> np.ndarray:
    """The natural orthogonal complement T = K L (eq. 17-18), shape (6 nb, na): t = T dqa.

    Raises:
        SingularConfiguration: Phi_u is (nearly) singular at q.
    """
    return _state(chain, q).T()


def twists(chain: ClosedChain, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """Body twists t_i = [omega_i; v_i] at the centres of mass in {B}, shape (nb, 6)."""
    return _state(chain, q, dq).twists()


def twist_rates(chain: ClosedChain, q: np.ndarray, dq: np.ndarray,
                ddq: np.ndarray) -> np.ndarray:
    """Time derivatives of the body twists, [omega_dot; c_ddot] in {B}, shape (nb, 6).

    The linear part is the classical acceleration of the centre of mass (not Pinocchio's
    spatial acceleration), as the paper's d/dt t_i requires.
    """
    return _state(chain, q, dq, ddq).twist_rates()


def body_inertias(chain: ClosedChain, q: np.ndarray) -> list[np.ndarray]:
    """The 6x6 blocks M_i = diag(R_i I_i R_i^T, m_i 1) (eq. 20) at q, in {B}."""
    return list(_state(chain, q).body_inertias())


def M(chain: ClosedChain, q: np.ndarray) -> np.ndarray:
    """The block-diagonal mass matrix diag(M_1, ..., M_nb) (eq. 20, 31), shape (6 nb, 6 nb)."""
    return _state(chain, q).M()


def Omega(chain: ClosedChain, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """The block-diagonal angular-velocity matrix diag(Omega_i) (eq. 20, 31), (6 nb, 6 nb).

    Omega_i = diag([omega_i]x, 0), with omega_i the angular velocity of body i in {B}.
    """
    return _state(chain, q, dq).Omega()


def w_g(chain: ClosedChain) -> np.ndarray:
    """The generalized gravity wrench (eq. 28): [0; m_i g] per body, shape (6 nb,) [N m, N].

    g is ``chain.model.gravity.linear``, in {B}.
    """
    return w_g_of(check_chain(chain))
