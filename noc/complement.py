"""The constraint Jacobian Phi and the joint orthogonal complement L (paper eq. 5-11).

Differentiating the closures phi(q) = 0 gives Phi dq = 0 (eq. 6), with Phi split by columns into
the actuated block Phi_a and the passive block Phi_u (eq. 7, 8). The dependent velocities follow
as dq_u = -Phi_u^+ Phi_a dq_a (eq. 9), so dq = L dq_a (eq. 10) with L = [1; -Phi_u^+ Phi_a]
(eq. 11). At the acceleration level, ddq = L ddq_a + L_dot dq_a, where L_dot dq_a comes from the
constraint drift gamma = Phi_dot dq.

Conventions:
    Rows of Phi: closure k occupies ``chain.closure_rows[k]``. A point closure contributes the
    world-frame (x, y, z) components of v(p1) - v(p2); a weld contributes
    [v(p1) - v(p2); omega1 - omega2], all in {B} (Pinocchio's LOCAL_WORLD_ALIGNED).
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
import pinocchio as pin

from ._validate import as_vector
from .chain import ClosedChain
from .errors import SingularConfiguration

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

_CONSISTENCY = 1e-8


def _pinv(chain: ClosedChain, q: np.ndarray, Phi_u: np.ndarray) -> tuple[np.ndarray, float]:
    """Pseudo-inverse of Phi_u (nu, nc) and its condition number; raise when singular."""
    nu = Phi_u.shape[1]
    if nu == 0:
        return np.zeros((0, Phi_u.shape[0])), 1.0
    try:
        U, s, Vt = np.linalg.svd(Phi_u, full_matrices=False)
    except np.linalg.LinAlgError:  # LAPACK did not converge: treat as singular
        raise SingularConfiguration(q, float("inf"), chain.singular_threshold) from None
    cond = float(s[0] / s[-1]) if s[-1] > 0.0 else float("inf")
    if not np.isfinite(cond) or cond > chain.singular_threshold:
        raise SingularConfiguration(q, cond, chain.singular_threshold)
    return (Vt.T / s) @ U.T, cond


def passive_solve(chain: ClosedChain, q: np.ndarray, Phi_u: np.ndarray,
                  rhs: np.ndarray) -> np.ndarray:
    """Least-squares x with Phi_u x = rhs, shape (nu,) (or (nu, k) for rhs (nc, k)).

    Raises:
        SingularConfiguration: Phi_u is (nearly) rank deficient.
    """
    pinv, _ = _pinv(chain, q, Phi_u)
    return pinv @ rhs


@dataclass(frozen=True)
class Complement:
    """Phi, its split and L at one configuration.

    Attributes:
        q: the configuration, shape (nq,).
        Phi: constraint Jacobian (eq. 5), shape (nc, nv).
        Phi_a: its actuated columns (eq. 7), shape (nc, na).
        Phi_u: its passive columns (eq. 7), shape (nc, nv - na).
        Phi_u_pinv: pseudo-inverse of Phi_u, shape (nv - na, nc).
        condition_number: condition number of Phi_u.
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

    def expand(self, passive: np.ndarray) -> np.ndarray:
        """A tangent vector (nv,): zero on the actuated entries, ``passive`` on the others."""
        out = np.zeros(self.L.shape[0])
        out[self.idx_u] = passive
        return out


def _jacobian(chain: ClosedChain, q: np.ndarray) -> np.ndarray:
    pin.computeJointJacobians(chain.model, chain.data, q)
    pin.updateFramePlacements(chain.model, chain.data)
    return chain._closure_jacobian_from_data()


def complement(chain: ClosedChain, q: np.ndarray) -> Complement:
    """Phi, Phi_a, Phi_u and L at q (eq. 5-11), computed once.

    Args:
        chain: the closed chain.
        q: a configuration that closes the loops, shape (nq,).

    Raises:
        SingularConfiguration: Phi_u is (nearly) singular, or the closures also constrain the
            actuated joints here (Phi_a is not in the range of Phi_u).
    """
    q = chain._normalized(q, "q")
    Phi_full = _jacobian(chain, q) if chain.nc else np.zeros((0, chain.nv))
    Pa, Pu = Phi_full[:, chain.idx_a], Phi_full[:, chain.idx_u]
    pinv, cond = _pinv(chain, q, Pu)
    X = -pinv @ Pa
    scale = max(1.0, float(np.abs(Phi_full).max(initial=0.0)))
    gap = float(np.abs(Pa + Pu @ X).max(initial=0.0))
    if gap > _CONSISTENCY * scale:
        raise SingularConfiguration(q, float("inf"), chain.singular_threshold,
                                    what="Phi (the closures lock the actuated joints: "
                                         f"|Phi L| = {gap:.2g})")
    Lm = np.zeros((chain.nv, chain.na))
    Lm[chain.idx_a, np.arange(chain.na)] = 1.0
    Lm[chain.idx_u] = X
    return Complement(q.copy(), Phi_full, Pa, Pu, pinv, cond, Lm, chain.idx_u)


def Phi(chain: ClosedChain, q: np.ndarray) -> np.ndarray:
    """The constraint Jacobian Phi = d phi / dq (eq. 5-6), shape (nc, nv), in {B}."""
    q = chain._normalized(q, "q")
    return _jacobian(chain, q) if chain.nc else np.zeros((0, chain.nv))


def Phi_a(chain: ClosedChain, q: np.ndarray) -> np.ndarray:
    """The actuated columns of Phi (eq. 7), shape (nc, na), in the order of ``chain.actuated``."""
    return Phi(chain, q)[:, chain.idx_a]


def Phi_u(chain: ClosedChain, q: np.ndarray) -> np.ndarray:
    """The passive columns of Phi (eq. 7), shape (nc, nv - na), in the order of ``chain.idx_u``."""
    return Phi(chain, q)[:, chain.idx_u]


def L(chain: ClosedChain, q: np.ndarray) -> np.ndarray:
    """The joint orthogonal complement (eq. 11), shape (nv, na): dq = L dqa, Phi L = 0.

    Raises:
        SingularConfiguration: Phi_u is (nearly) singular at q.
    """
    return complement(chain, q).L


def drift(chain: ClosedChain, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """The constraint drift gamma = Phi_dot dq, shape (nc,), in {B}.

    It is the relative classical acceleration of the closure frames at ddq = 0, so that a
    consistent acceleration satisfies Phi ddq + gamma = 0.
    """
    q = chain._normalized(q, "q")
    dq = as_vector(dq, chain.nv, "dq")
    model, data = chain.model, chain.data
    pin.forwardKinematics(model, data, q, dq, np.zeros(chain.nv))
    return _drift_from_data(chain)


def _drift_from_data(chain: ClosedChain) -> np.ndarray:
    gamma = np.empty(chain.nc)
    lwa = pin.LOCAL_WORLD_ALIGNED
    for c, (f1, f2), rows in zip(chain.closures, chain.closure_frames, chain.closure_rows,
                                 strict=True):
        a1 = pin.getFrameClassicalAcceleration(chain.model, chain.data, f1, lwa)
        a2 = pin.getFrameClassicalAcceleration(chain.model, chain.data, f2, lwa)
        gamma[rows.start:rows.start + 3] = a1.linear - a2.linear
        if c.kind == "frame":
            gamma[rows.start + 3:rows.stop] = a1.angular - a2.angular
    return gamma


def L_dot_dqa(chain: ClosedChain, q: np.ndarray, dq: np.ndarray,
              comp: Complement | None = None) -> np.ndarray:
    """The velocity-dependent part of ddq: ddq = L ddqa + L_dot dqa, shape (nv,).

    Zero on the actuated entries; on the passive ones the least-squares solution of
    Phi_u x = -gamma (gamma from :func:`drift`).
    """
    q = chain._normalized(q, "q")
    dq = as_vector(dq, chain.nv, "dq")
    comp = comp or complement(chain, q)
    out = np.zeros(chain.nv)
    if chain.nc:
        out[chain.idx_u] = -comp.passive(drift(chain, q, dq))
    return out


def Phi_dot(chain: ClosedChain, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """The time derivative of Phi along dq, shape (nc, nv), in {B}; Phi_dot dq = gamma."""
    q = chain._normalized(q, "q")
    dq = as_vector(dq, chain.nv, "dq")
    model, data = chain.model, chain.data
    if not chain.nc:
        return np.zeros((0, chain.nv))
    pin.computeJointJacobiansTimeVariation(model, data, q, dq)
    pin.updateFramePlacements(model, data)
    out = np.empty((chain.nc, chain.nv))
    lwa = pin.LOCAL_WORLD_ALIGNED
    for c, (f1, f2), rows in zip(chain.closures, chain.closure_frames, chain.closure_rows,
                                 strict=True):
        d1 = pin.getFrameJacobianTimeVariation(model, data, f1, lwa)
        d2 = pin.getFrameJacobianTimeVariation(model, data, f2, lwa)
        out[rows] = (d1 - d2)[: c.size]
    return out


def L_dot(chain: ClosedChain, q: np.ndarray, dq: np.ndarray,
          comp: Complement | None = None) -> np.ndarray:
    """The time derivative of L along the motion, shape (nv, na).

    From d/dt (Phi L) = 0: zero actuated rows, passive rows Y with Phi_u Y = -Phi_dot L.
    ``L_dot(q, dq) @ dqa`` equals :func:`L_dot_dqa` when dq = L dqa.
    """
    q = chain._normalized(q, "q")
    dq = as_vector(dq, chain.nv, "dq")
    comp = comp or complement(chain, q)
    out = np.zeros((chain.nv, chain.na))
    if chain.nc:
        out[chain.idx_u] = -comp.passive(Phi_dot(chain, q, dq) @ comp.L)
    return out
