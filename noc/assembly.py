"""Assembly: a configuration that closes the loops, with the actuated coordinates held.

:func:`assemble` solves the closure equations phi(q) = 0 (the paper's eq. 2) for the passive
coordinates by damped Newton (Levenberg-Marquardt) steps on the configuration manifold:
q <- ``pin.integrate(model, q, dv)`` with dv in the tangent space (nv) of the passive joints.
Each step is the damped least-squares solution of Phi_u dv = -phi from the SVD of Phi_u, with
the singular values below :data:`RCOND` times the largest cut off, so that redundant closure
rows (a planar loop closed by a 3-D point has a zero row) or a rank-deficient Phi_u along the
way do not stop it. The damping shrinks after a step that reduces ||phi|| and grows after one
that does not; at a stationary point that does not close the loops the iteration restarts from
a perturbed iterate.

Unlike :meth:`noc.ClosedChain.complete` (Newton for a q near a known assembly, sample after
sample), this is meant for a start far from closure: a CAD export's reference pose, a
perturbed pose. The loaders use it when a file's reference pose does not close the loops.

The residual rows are those of :meth:`noc.ClosedChain.residual`, in {B}: p1 - p2 for a point
and [p1 - p2; log3(R1 R2^T)] for a weld [m, rad]; their Jacobian is exact (``pin.Jlog3`` for
the rotation rows).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from .chain import ClosedChain, check_chain
from .errors import NotConverged, ShapeError
from .validation import as_vector

__all__ = ["MAX_ITER", "RCOND", "RESTARTS", "assemble", "residual_and_jacobian",
           "solve_closure"]

#: Singular values of Phi_u below RCOND times the largest are treated as zero (redundant rows).
RCOND = 1e-10

#: Steps before :class:`~noc.errors.NotConverged` (accepted and rejected ones).
MAX_ITER = 200

#: Perturbed restarts from a stationary point that does not close the loops.
RESTARTS = 5

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def residual_and_jacobian(chain: ClosedChain, q: np.ndarray, data: pin.Data | None = None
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
    return r, P


def _damped_step(A: np.ndarray, r: np.ndarray, damping: float) -> np.ndarray:
    """The x minimising ||A x + r||^2 + damping ||x||^2 over the well-conditioned directions."""
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    if s.size == 0 or s[0] == 0.0:
        return np.zeros(A.shape[1])
    keep = s > RCOND * s[0]
    s, U, Vt = s[keep], U[:, keep], Vt[keep]
    return -(Vt.T @ ((s / (s * s + damping)) * (U.T @ r)))


def solve_closure(chain: ClosedChain, q0: np.ndarray, free: np.ndarray, tol: float,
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


def assemble(chain: ClosedChain, qa: np.ndarray, q_guess: np.ndarray | None = None, *,
             tol: float | None = None, max_iter: int = MAX_ITER) -> np.ndarray:
    """The full configuration (nq,) that closes the loops with the actuated coordinates at qa.

    Damped Newton (Levenberg-Marquardt) on the passive coordinates, on the configuration
    manifold (``pin.integrate``), from ``q_guess`` or else ``chain.q_reference``; the start's
    actuated entries are replaced by ``qa`` and held. The start picks the assembly mode: the
    result is the closed configuration the iteration reaches from it. Robust to redundant
    closure rows (least-squares steps with an SVD cut-off, :data:`RCOND`); from a stationary
    point that does not close the loops (a linkage stretched straight) it restarts from a
    perturbed iterate (:data:`RESTARTS` times at most, with a fixed seed). Uses
    ``chain.data``.

    Args:
        chain: the closed chain (:class:`~noc.chain.ClosedChain`).
        qa: actuated coordinates, shape (na,), in the order of ``chain.actuated`` [m or rad].
        q_guess: a start (nq,), normalized on the way in (``pin.normalize``); default
            ``chain.q_reference``.
        tol: the closure residual accepted, ||phi(q)|| [m, rad]; default ``chain.tol``.
        max_iter: steps before giving up (default :data:`MAX_ITER`).

    Returns:
        q, shape (nq,), with ``q[chain.idx_qa] == qa`` and ||phi(q)|| <= tol.

    Raises:
        InvalidChain: ``chain`` is not a :class:`~noc.chain.ClosedChain`.
        ShapeError: qa or q_guess of the wrong shape or not finite, q_guess with a zero
            quaternion, or tol not a positive finite number.
        NotConverged: the residual did not fall below ``tol`` (its norm, the iterations and
            the last iterate are attributes): qa may be outside the workspace, or the start
            too far from an assembly; give another ``q_guess``.
    """
    chain = check_chain(chain)
    qa = as_vector(qa, chain.na, "qa")
    start = chain.q_reference if q_guess is None else as_vector(q_guess, chain.nq, "q_guess")
    tol = chain.tol if tol is None else float(tol)
    if not (math.isfinite(tol) and tol > 0.0):
        raise ShapeError("tol", "a positive finite number [m, rad]", tol)
    q = pin.normalize(chain.model, np.array(start, dtype=float))
    if not pin.isNormalized(chain.model, q, 1e-10):
        raise ShapeError("q_guess", "a configuration whose quaternion and unit-complex blocks "
                         "are non-zero", "a zero block")
    q[chain.idx_qa] = qa
    return solve_closure(chain, q, chain.idx_u, tol, int(max_iter))
