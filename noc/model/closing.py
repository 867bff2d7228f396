"""Closing the loops from afar: Levenberg-Marquardt on the configuration manifold.

:func:`solve_closure` solves the closure equations phi(q) = 0 (the paper's eq. 2) for the
chosen tangent coordinates by damped Newton (Levenberg-Marquardt) steps:
q <- ``pin.integrate(model, q, dv)`` with dv in the tangent space (nv). Each step is the damped
least-squares solution of Phi_free dv = -phi from the SVD of Phi_free, with the singular values
below :data:`RCOND` times the largest cut off, so that redundant closure rows (a planar loop
closed by a 3-D point has a zero row) or a rank-deficient Phi along the way do not stop it.
The damping shrinks after a step that reduces ||phi|| and grows after one that does not; at a
stationary point that does not close the loops the iteration restarts from a perturbed
iterate.

The residual rows are those of :meth:`noc.ClosedChain.residual`, in {B}: p1 - p2 for a point
and [p1 - p2; log3(R1 R2^T)] for a weld [m, rad]; their Jacobian is exact (``pin.Jlog3`` for
the rotation rows). The other kinds and the joint couplings give their public rows in c1
(:mod:`noc.model.kinds`), with their exact Jacobian. The solvers read the chain through
:class:`Closable`; the public entry is :func:`noc.assemble` (:mod:`noc.model.assembly`),
which also holds the actuated coordinates.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Protocol

import numpy as np
import pinocchio as pin

from ..errors import NotConverged
from .closures import Closure, JointCoupling

__all__ = ["MAX_ITER", "RCOND", "RESTARTS", "Closable", "residual_and_jacobian", "solve_closure"]

#: Singular values of Phi_u below RCOND times the largest are treated as zero (redundant rows).
RCOND = 1e-10

#: Steps before :class:`~noc.errors.NotConverged` (accepted and rejected ones).
MAX_ITER = 200

#: Perturbed restarts from a stationary point that does not close the loops.
RESTARTS = 5

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class Closable(Protocol):
    """What the solvers read of a chain (:class:`noc.ClosedChain` is one)."""

    model: pin.Model
    data: pin.Data
    nc: int
    closures: Sequence[Closure | JointCoupling]
    closure_frames: Sequence[tuple[int, int]]
    closure_rows: Sequence[slice]

    @property
    def nv(self) -> int:
        """Size of the velocity vector dq."""


def residual_and_jacobian(chain: Closable, q: np.ndarray, data: pin.Data | None = None
                          ) -> tuple[np.ndarray, np.ndarray]:
    """The closure residual phi(q) and its Jacobian, in {B}.

    Args:
        chain: the closed chain.
        q: a normalized configuration (nq,), not checked.
        data: the ``pin.Data`` to compute in; default ``chain.data``.

    Returns:
        phi (nc,) [m, rad], rows as :meth:`noc.ClosedChain.residual`, and d phi / dq (nc, nv)
        in the tangent space (exact for welds: ``pin.Jlog3``).
    """
    model = chain.model
    data = chain.data if data is None else data
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    r = np.empty(chain.nc)
    P = np.empty((chain.nc, chain.nv))
    for c, (f1, f2), rows in zip(chain.closures, chain.closure_frames, chain.closure_rows,
                                 strict=True):
        if c.kind not in ("point", "frame"):
            continue
        o1, o2 = data.oMf[f1], data.oMf[f2]
        J1 = pin.getFrameJacobian(model, data, f1, _LWA)
        J2 = pin.getFrameJacobian(model, data, f2, _LWA)
        a = rows.start
        r[a:a + 3] = o1.translation - o2.translation
        P[a:a + 3] = J1[:3] - J2[:3]
        if c.kind == "frame":
            R = o1.rotation @ o2.rotation.T
            r[a + 3:a + 6] = pin.log3(R)
            # dR/dt = [w1 - R w2]x R (w1, w2 in {B}), so d log3(R) = Jlog3(R) (R^T w1 - w2)
            P[a + 3:a + 6] = pin.Jlog3(R) @ (R.T @ J1[3:] - J2[3:])
    for ev in getattr(chain, "_kind_rows", ()):  # the other kinds: exact, public sign
        r[ev.rows] = ev.sign * ev.residual(data, q)
        P[ev.rows] = ev.sign * ev.jacobian(model, data, q)
    return r, P


def _damped_step(A: np.ndarray, r: np.ndarray, damping: float) -> np.ndarray:
    """The x minimising ||A x + r||^2 + damping ||x||^2 over the well-conditioned directions."""
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    if s.size == 0 or s[0] == 0.0:
        return np.zeros(A.shape[1])
    keep = s > RCOND * s[0]
    s, U, Vt = s[keep], U[:, keep], Vt[keep]
    return -(Vt.T @ ((s / (s * s + damping)) * (U.T @ r)))


def solve_closure(chain: Closable, q0: np.ndarray, free: np.ndarray, tol: float,
                  max_iter: int = MAX_ITER, restarts: int = RESTARTS) -> np.ndarray:
    """Levenberg-Marquardt on the tangent coordinates ``free`` (indices into nv) from q0.

    At a stationary point of ||phi||^2 that does not close the loops (a saddle such as a
    four-bar stretched straight, where Phi_u has lost the rank it needs, or a local
    minimum), it restarts from a perturbed iterate: ``restarts`` times at most, with
    perturbations of 0.1 in the tangent space from a fixed seed (so results are repeatable).

    Args:
        chain: the closed chain.
        q0: a normalized start (nq,).
        free: the tangent (nv) indices that may move; the others are held.
        tol: the residual norm accepted [m, rad].
        max_iter: steps (accepted or rejected) before giving up, restarts included.
        restarts: perturbed restarts allowed.

    Returns:
        q (nq,) with ||phi(q)|| <= tol.

    Raises:
        NotConverged: the residual is still above ``tol`` after ``max_iter`` steps, or at a
            stationary point after the restarts.
    """
    model = chain.model
    data = chain.data  # the chain's cache for its users (noc.State has its own)
    q = q0.copy()
    if chain.nc == 0:
        return q
    rng = np.random.default_rng(20261215)
    r, P = residual_and_jacobian(chain, q, data)
    norm = math.sqrt(float(r @ r))
    scale = max(float(np.abs(P[:, free]).max(initial=0.0)), 1.0) ** 2
    damping = 1e-3 * scale
    dv = np.zeros(chain.nv)
    it = 0
    while norm > tol:
        if it >= max_iter:
            raise NotConverged(norm, it, q, tol)
        it += 1
        dv[free] = _damped_step(P[:, free], r, damping)
        stalled = not np.all(np.isfinite(dv)) or not dv.any()
        if not stalled:
            q_new = pin.integrate(model, q, dv)
            r_new, P_new = residual_and_jacobian(chain, q_new, data)
            norm_new = math.sqrt(float(r_new @ r_new))
            if norm_new < norm:
                q, r, P, norm = q_new, r_new, P_new, norm_new
                damping = max(damping / 10.0, 1e-16 * scale)
                continue
            damping *= 10.0
            stalled = damping > 1e10 * scale  # no step reduces the residual
        if stalled:
            if restarts <= 0:
                raise NotConverged(norm, it, q, tol)
            restarts -= 1
            dv[:] = 0.0
            dv[free] = 0.1 * rng.standard_normal(len(free))
            q = pin.integrate(model, q, dv)
            r, P = residual_and_jacobian(chain, q, data)
            norm = math.sqrt(float(r @ r))
            damping = 1e-3 * scale
    if it:  # converged from afar: one more step towards round-off, kept if it helps
        dv[free] = _damped_step(P[:, free], r, 0.0)
        q_new = pin.integrate(model, q, dv)
        r_new, _ = residual_and_jacobian(chain, q_new, data)
        if math.sqrt(float(r_new @ r_new)) < norm:
            q = q_new
    return q


