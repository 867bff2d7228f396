"""The constraint Jacobian Phi and the joint orthogonal complement L (paper eq. 5-11).

Differentiating the closures phi(q) = 0 gives Phi dq = 0 (eq. 6), with Phi split by columns into
the actuated block Phi_a and the passive block Phi_u (eq. 7, 8). The dependent velocities follow
as dq_u = -Phi_u^+ Phi_a dq_a (eq. 9), so dq = L dq_a (eq. 10) with L = [1; -Phi_u^+ Phi_a]
(eq. 11). At the acceleration level, ddq = L ddq_a + L_dot dq_a, where L_dot dq_a comes from the
constraint drift gamma = Phi_dot dq.

Conventions:
    Rows of Phi: closure k occupies ``chain.closure_rows[k]``. A point closure contributes the
    world-frame (x, y, z) components of v(p1) - v(p2); a weld contributes
    [v(p1) - v(p2); omega1 - omega2], all in {B} (Pinocchio's LOCAL_WORLD_ALIGNED). The other
    kinds (revolute, prismatic, cylindrical, universal, planar, distance) contribute their
    rows in frame1's coordinates c1 and a joint coupling its one row
    (:mod:`noc.model.kinds`); ``chain.closure_row_names`` names every row.
    Columns of Phi and rows of L: Pinocchio's velocity order (``chain.velocity_names``), not
    the paper's stacked order [q^a; q^u]: ``L[chain.idx_a]`` is the identity and
    ``L[chain.idx_u]`` is -Phi_u^+ Phi_a.

Sizes: only the configuration q has nq entries; Phi (nc, nv), L (nv, na), dq, ddq and every
column index (``idx_a``, ``idx_u``) live in the tangent space, nv. For a free-flyer or spherical
joint the columns are Pinocchio's local velocity of the joint (``pin.integrate(q, dv)`` moves
along them), so nq != nv changes nothing here.

Redundant closure rows (a planar loop closed by a 3-D point has a row that is identically zero)
are handled by the least-squares (pseudo-inverse) complement: Phi_u needs full column rank, not
full row rank. A condition number of Phi_u above ``chain.singular_threshold`` raises
:class:`~noc.errors.SingularConfiguration`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.chain import ClosedChain, check_chain
from .state import State

__all__ = [
    "L",
    "Complement",
    "L_dot",
    "L_dot_dqa",
    "Phi",
    "Phi_a",
    "Phi_dot",
    "Phi_u",
    "complement",
    "drift",
]


@dataclass(frozen=True)
class Complement:
    """Phi, its split and L at one configuration.

    Attributes:
        q: the configuration, shape (nq,).
        Phi: constraint Jacobian (eq. 5), shape (nc, nv).
        Phi_a: its actuated columns (eq. 7), shape (nc, na).
        Phi_u: its passive columns (eq. 7), shape (nc, nv - na).
        Phi_u_pinv: pseudo-inverse of Phi_u, shape (nv - na, nc) (with idle coordinates,
            truncated at rank nu - ni: the minimum-norm solves).
        condition_number: condition number of Phi_u (2-norm, by the SVD; with idle
            coordinates, of its nu - ni non-zero singular values).
        L: joint orthogonal complement (eq. 11), shape (nv, na), rows in velocity order.
        idx_u: velocity indices of the passive joints, shape (nv - na,).
    """

    q: np.ndarray
    Phi: np.ndarray
    Phi_a: np.ndarray
    Phi_u: np.ndarray
    Phi_u_pinv: np.ndarray
    condition_number: float
    L: np.ndarray
    idx_u: np.ndarray

    def passive(self, rhs: np.ndarray) -> np.ndarray:
        """Least-squares solution x of Phi_u x = rhs."""
        return self.Phi_u_pinv @ rhs


def _state(chain: ClosedChain, q: np.ndarray, dq: np.ndarray | None = None) -> State:
    return State(check_chain(chain), q, dq)


def complement(chain: ClosedChain, q: np.ndarray) -> Complement:
    """Phi, Phi_a, Phi_u and L at q (eq. 5-11), computed once.

    For several quantities at one sample, :class:`noc.State` is the cheaper route; this
    record adds the explicit pseudo-inverse and the exact condition number (an SVD).

    Args:
        chain: the closed chain.
        q: a configuration that closes the loops, shape (nq,).

    Raises:
        InvalidChain: ``chain`` is not a :class:`noc.ClosedChain`.
        ShapeError: q is not a finite configuration of shape (nq,).
        SingularConfiguration: Phi_u is (nearly) singular, or the closures also constrain the
            actuated joints here (Phi_a is not in the range of Phi_u).
    """
    s = _state(chain, q)
    Lm = s.L
    Pu = s.Phi_u
    if chain._idle is not None and chain._idle.idle:  # rank nu - ni: the truncated pinv
        pinv = _truncated_pinv(Pu, Pu.shape[1] - len(chain.idle))
    else:
        pinv = np.linalg.pinv(Pu) if Pu.size else np.zeros((Pu.shape[1], Pu.shape[0]))
    return Complement(s.q.copy(), s.Phi, s.Phi_a, Pu, pinv, s.condition_number, Lm,
                      chain.idx_u)


def _truncated_pinv(A: np.ndarray, rank: int) -> np.ndarray:
    """The pseudo-inverse of A (m, n) truncated at ``rank`` (its idle directions dropped)."""
    U, sv, Vt = np.linalg.svd(A, full_matrices=False)
    return (Vt[:rank].T / sv[:rank]) @ U[:, :rank].T


def Phi(chain: ClosedChain, q: np.ndarray) -> np.ndarray:
    """The constraint Jacobian Phi = d phi / dq (eq. 5-6), shape (nc, nv).

    Rows of points and welds in {B}; of the other kinds in frame1's coordinates c1, of a
    joint coupling its row (see the module notes and ``chain.closure_row_names``).
    """
    return _state(chain, q).Phi


def Phi_a(chain: ClosedChain, q: np.ndarray) -> np.ndarray:
    """The actuated columns of Phi (eq. 7), shape (nc, na), in the order of ``chain.actuated``."""
    return _state(chain, q).Phi_a


def Phi_u(chain: ClosedChain, q: np.ndarray) -> np.ndarray:
    """The passive columns of Phi (eq. 7), shape (nc, nv - na), in the order of ``chain.idx_u``."""
    return _state(chain, q).Phi_u


def L(chain: ClosedChain, q: np.ndarray) -> np.ndarray:
    """The joint orthogonal complement (eq. 11), shape (nv, na): dq = L dqa, Phi L = 0.

    Raises:
        SingularConfiguration: Phi_u is (nearly) singular at q.
    """
    return _state(chain, q).L


def drift(chain: ClosedChain, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """The constraint drift gamma = Phi_dot dq, shape (nc,), rows as :func:`Phi`.

    For points and welds the relative classical acceleration of the closure frames at
    ddq = 0 (in {B}); for every row the time derivative of Phi dq at ddq = 0, so that a
    consistent acceleration satisfies Phi ddq + gamma = 0.
    """
    return _state(chain, q, dq).drift()


def L_dot_dqa(chain: ClosedChain, q: np.ndarray, dq: np.ndarray,
              comp: Complement | None = None) -> np.ndarray:
    """The velocity-dependent part of ddq: ddq = L ddqa + L_dot dqa, shape (nv,).

    Zero on the actuated entries; on the passive ones the least-squares solution of
    Phi_u x = -gamma (gamma from :func:`drift`). ``comp`` is accepted for compatibility and
    not needed (the factorisation is cheaper than reading it back).
    """
    del comp
    return _state(chain, q, dq).L_dot_dqa()


def Phi_dot(chain: ClosedChain, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """The time derivative of Phi along dq, (nc, nv), rows as :func:`Phi`; Phi_dot dq = gamma."""
    return _state(chain, q, dq).Phi_dot()


def L_dot(chain: ClosedChain, q: np.ndarray, dq: np.ndarray,
          comp: Complement | None = None) -> np.ndarray:
    """The time derivative of L along the motion, shape (nv, na).

    From d/dt (Phi L) = 0: zero actuated rows, passive rows Y with Phi_u Y = -Phi_dot L.
    ``L_dot(q, dq) @ dqa`` equals :func:`L_dot_dqa` when dq = L dqa. ``comp``: as in
    :func:`L_dot_dqa`.
    """
    del comp
    return _state(chain, q, dq).L_dot()
