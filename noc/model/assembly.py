"""Assembly: a configuration that closes the loops, with the actuated coordinates held.

:func:`assemble` solves the closure equations phi(q) = 0 (the paper's eq. 2) for the passive
coordinates by damped Newton (Levenberg-Marquardt) steps on the configuration manifold
(:mod:`noc.model.closing`), from a start that picks the assembly mode.

Unlike :meth:`noc.ClosedChain.complete` (Newton for a q near a known assembly, sample after
sample), this is meant for a start far from closure: a CAD export's reference pose, a
perturbed pose. The loaders use it when a file's reference pose does not close the loops.
"""

from __future__ import annotations

import numpy as np

from .chain import ClosedChain, check_chain
from .closing import MAX_ITER, RCOND, RESTARTS, residual_and_jacobian, solve_closure

__all__ = ["MAX_ITER", "RCOND", "RESTARTS", "assemble", "residual_and_jacobian",
           "solve_closure"]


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
        chain: the closed chain (:class:`~noc.ClosedChain`).
        qa: actuated coordinates, shape (na,), in the order of ``chain.actuated`` [m or rad].
        q_guess: a start (nq,), normalized on the way in (``pin.normalize``); default
            ``chain.q_reference``.
        tol: the closure residual accepted, ||phi(q)|| [m, rad]; default ``chain.tol``.
        max_iter: steps before giving up (default :data:`MAX_ITER`).

    Returns:
        q, shape (nq,), with ``q[chain.idx_qa] == qa`` and ||phi(q)|| <= tol.

    Raises:
        InvalidChain: ``chain`` is not a :class:`~noc.ClosedChain`.
        ShapeError: qa or q_guess of the wrong shape or not finite, q_guess with a zero
            quaternion, or tol not a positive finite number.
        NotConverged: the residual did not fall below ``tol`` (its norm, the iterations and
            the last iterate are attributes): qa may be outside the workspace, or the start
            too far from an assembly; give another ``q_guess``.
    """
    return check_chain(chain).assemble(qa, q_guess, tol=tol, max_iter=max_iter)
