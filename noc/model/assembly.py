"""Assembly: a configuration that closes the loops, with the actuated coordinates held.

:func:`assemble` gives the closed configuration at qa in the assembly mode of its start
(``q_guess``, else the chain's reference pose), by the one completion routine
(:mod:`noc.model.tracking`): a start that does not close the loops is projected onto the
closure by damped least squares (Levenberg-Marquardt on the configuration manifold,
:mod:`noc.model.closing`), then carried to qa by continuation in the actuated coordinates.
The loaders use it when a file's reference pose does not close the loops.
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

    The one completion routine (:mod:`noc.model.tracking`), never the closed form: the start
    (``q_guess`` or else ``chain.q_reference``) is projected onto the closure by damped least
    squares if it does not close the loops (robust to redundant closure rows and to
    stationary points, :data:`RCOND`, :data:`RESTARTS`), then its actuated coordinates are
    carried to qa by continuation, each step checked to keep the assembly mode. The start
    picks the mode: the result is the closed configuration of that mode at qa. Uses
    ``chain.data``.

    Args:
        chain: the closed chain (:class:`~noc.ClosedChain`).
        qa: actuated coordinates, shape (na,), in the order of ``chain.actuated`` [m or rad].
        q_guess: a start (nq,), normalized on the way in (``pin.normalize``); default
            ``chain.q_reference``.
        tol: the closure residual the projection of the start accepts, ||phi(q)|| [m, rad]
            (the continuation closes to ``chain.tol``); default ``chain.tol``.
        max_iter: steps of the projection before giving up (default :data:`MAX_ITER`).

    Returns:
        q, shape (nq,), with ``q[chain.idx_qa] == qa`` and ||phi(q)|| <= tol.

    Raises:
        InvalidChain: ``chain`` is not a :class:`~noc.ClosedChain`.
        ShapeError: qa or q_guess of the wrong shape or not finite, q_guess with a zero
            quaternion, or tol not a positive finite number.
        NotConverged: the residual did not fall below ``tol`` (its norm, the iterations and
            the last iterate are attributes): qa may be outside the workspace, or the start
            too far from an assembly; give another ``q_guess``.
        ModeChange: the straight path in qa from the start crosses a parallel singularity or
            leaves the workspace; give a ``q_guess`` nearer qa in the mode wanted.
    """
    return check_chain(chain).assemble(qa, q_guess, tol=tol, max_iter=max_iter)
