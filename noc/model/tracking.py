"""The one completion routine: actuated coordinates to a full configuration, in one mode.

A parallel mechanism has several closed configurations at the same actuated coordinates qa
(its assembly modes). Every path of noc that turns qa into q (:meth:`noc.ClosedChain.complete`,
:func:`noc.assemble`, the states, the dynamics, the joint-space model, the simulation, the
regressor, the derivatives, the command line and the viewers) goes through :func:`follow`,
which keeps the mode it starts in:

1. the start is ``q_guess`` if given, else ``chain.q_reference`` (the file's reference pose,
   closed by the loader, or the user's ``q_reference``). A start that does not close the loops
   is first replaced by the closed pose closest to it, every joint free
   (:func:`noc.model.reference.closest_closed_pose`), reported as the distance it moved
   (:attr:`Start.moved`);
2. from the start, the first sample's qa are reached by continuation along the straight line
   in qa, in steps of at most :data:`FIRST_STEP` in every actuated coordinate;
3. from the previous sample of a motion, one step, predicted along the motion's tangent
   (dq_u = -X dq_a, eq. 9) and corrected by Newton's method (:meth:`noc.ClosedChain.newton`).

Each step is accepted only if it keeps the mode: the sign of det Phi_u (on the closure rows
chosen once per chain, :func:`signature`) is unchanged, and Newton's correction of the
prediction is at most :data:`CONTRACTION` times the step (a jump to another branch is not).
Otherwise the step is halved, down to :data:`MIN_FRACTION` of the interval; a step that still
fails there is a crossing of a parallel (type-II) singularity or a jump the motion cannot
explain: :class:`~noc.errors.ModeChange`. Never a silent switch. A motion that leaves the
workspace (a fold: the passive joints reach a singularity, past which no configuration closes
at its actuated coordinates) is :class:`~noc.errors.NotConverged` saying so.

The chain's closed form (``completion=``, the 3-PSP's) is used as it is when no ``q_guess`` is
given: it defines its own mode.

With idle coordinates (:mod:`noc.model.idle`) Phi_u is rank deficient: the predictor and
Newton's steps are minimum-norm (no step along the idle directions) and the signature is the
sign of det of the reduced block, Phi_u Q_ref on nu - ni rows (Q_ref: the complement of the
idle directions at the reference): continuous along a motion, so that a crossing is told, but
it depends on the spins, so two modes found apart may share it. With redundant actuation the
completion drives the chain by
``analysis.drivers`` and checks the other actuated joints (:mod:`noc.model.driven`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from .._linalg import PassiveFactor, minimum_norm
from ..errors import ModeChange, NotConverged
from .closing import solve_closure
from .reference import closest_closed_pose

__all__ = ["CONTRACTION", "FIRST_STEP", "MAX_STEPS", "MIN_FRACTION", "NEAR_SINGULAR", "Start",
           "follow", "mode_of", "signature", "start_of", "tangent"]

#: Samples of a motion whose condition number of Phi_u (the estimate of
#: :class:`noc.State`'s factorisation, a 1-norm figure within a factor nu of the 2-norm one)
#: exceeds this are named in one :class:`~noc.errors.NearSingularity` warning.
NEAR_SINGULAR = 1e4

#: Largest step of the continuation from a start to the first sample, in every actuated
#: coordinate [m or rad].
FIRST_STEP = 0.05

#: Largest Newton correction of a prediction, as a fraction of the predicted step (norm of the
#: tangent step, m and rad together), for the step to be accepted as staying in its mode.
CONTRACTION = 0.5

#: Smallest step, as a fraction of the interval between two samples, before
#: :class:`~noc.errors.ModeChange` is raised.
MIN_FRACTION = 2.0 ** -24

#: Steps (accepted or halved) of one completion before it gives up: a bound on its time.
MAX_STEPS = 10_000

#: Correction always accepted, whatever the step [m, rad] (Newton's own round-off).
_FLOOR = 1e-9


@dataclass(frozen=True)
class Start:
    """A closed start of the continuation.

    Attributes:
        q: the closed configuration (nq,).
        moved: how far the given start was moved to close the loops,
            ``|pin.difference(given, q)|`` [m, rad] (0.0 if it closed them already).
    """

    q: np.ndarray
    moved: float
    #: Phi at q in the closures' frames (nc, nv), if evaluated on the way (else None)
    P: np.ndarray | None = field(default=None, repr=False, compare=False)


def _block(chain) -> np.ndarray:
    """The flat indices into Phi (nc, nv) of the square block that decides the mode, cached.

    Phi_u itself when it is square; with redundant rows, its nu rows of largest pivots of a
    pivoted QR of Phi_u^T at the reference pose (in the closures' own frames).
    """
    flat = getattr(chain, "_noc_mode_block", None)
    if flat is None:
        nu = len(chain.idx_u)
        if chain.nc == nu:
            rows = np.arange(chain.nc)
        else:
            from scipy.linalg import qr
            _, P = chain._evaluate(chain.q_reference, chain.model.createData())
            _, _, piv = qr(P[:, chain.idx_u].T, pivoting=True, mode="economic")
            rows = np.sort(piv[:nu])
        flat = (rows[:, None] * chain.nv + chain.idx_u[None, :]).ravel()
        chain._noc_mode_block = flat
    return flat


def _det(A: np.ndarray) -> float:
    """The determinant of a small square A (explicit up to 3 x 3)."""
    n = A.shape[0]
    if n == 1:
        return float(A[0, 0])
    if n == 2:
        return float(A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0])
    if n == 3:
        return float(A[0, 0] * (A[1, 1] * A[2, 2] - A[1, 2] * A[2, 1])
                     - A[0, 1] * (A[1, 0] * A[2, 2] - A[1, 2] * A[2, 0])
                     + A[0, 2] * (A[1, 0] * A[2, 1] - A[1, 1] * A[2, 0]))
    return float(np.linalg.det(A))


def signature(chain, P: np.ndarray) -> int:
    """The sign of det Phi_u (+1, -1, or 0 if singular) from Phi in the closures' frames.

    ``P`` is (nc, nv) as :meth:`noc.ClosedChain._evaluate` returns it. 1 without passive
    joints. Two configurations with different signs are in different assembly modes; the sign
    alone does not tell every mode apart (a mechanism may have more than two).
    """
    nu = len(chain.idx_u)
    if not nu or not chain.nc:
        return 1
    analysis = getattr(chain, "_idle", None)
    if analysis is not None and analysis.internal:
        from .driven import driven
        return signature(driven(chain), P)
    if analysis is not None and analysis.idle:
        rows, Q = _reduced(chain, analysis)
        d = _det(P[rows][:, chain.idx_u] @ Q) if rows.size else 1.0
        return (d > 0.0) - (d < 0.0) if math.isfinite(d) else 0
    d = _det(P.take(_block(chain)).reshape(nu, nu))
    return (d > 0.0) - (d < 0.0) if math.isfinite(d) else 0


def _reduced(chain, analysis) -> tuple[np.ndarray, np.ndarray]:
    """The rows and the complement Q_ref (nu, nu - ni) of the reduced block, cached."""
    cached = getattr(chain, "_noc_reduced_block", None)
    if cached is None:
        from scipy.linalg import qr
        Q = analysis.Q_u
        _, P = chain._evaluate(chain.reference_start.q, chain.model.createData())
        A = P[:, chain.idx_u] @ Q
        _, _, piv = qr(A.T, pivoting=True, mode="economic")
        cached = chain._noc_reduced_block = (np.sort(piv[:Q.shape[1]]), Q)
    return cached


def mode_of(chain, q: np.ndarray) -> int:
    """The signature (sign of det Phi_u, :func:`signature`) of a closed configuration q (nq,)."""
    return signature(chain, chain._evaluate(q)[1]) if chain.nc else 1


def _inverse(A: np.ndarray) -> np.ndarray | None:
    """The inverse of a small square A (up to 3 x 3, by its adjugate), or None if singular."""
    n = A.shape[0]
    d = _det(A)
    if not (math.isfinite(d) and d != 0.0):
        return None
    if n == 1:
        return np.array([[1.0 / d]])
    if n == 2:
        return np.array([[A[1, 1], -A[0, 1]], [-A[1, 0], A[0, 0]]]) / d
    c = np.cross(A[:, [1, 2, 0]].T, A[:, [2, 0, 1]].T)  # rows: the cofactors' columns
    return c / d


def tangent(chain, P: np.ndarray) -> np.ndarray | None:
    """X = Phi_u^+ Phi_a (nu, na) from Phi (nc, nv), or None where Phi_u is singular.

    For the predictor only: up to 3 passive velocities by an explicit inverse (of Phi_u, or
    of Phi_u^T Phi_u with redundant rows), else by :class:`noc._linalg.PassiveFactor`.
    """
    Pu, Pa = P[:, chain.idx_u], P[:, chain.idx_a]
    nc, nu = Pu.shape
    analysis = getattr(chain, "_idle", None)
    if analysis is not None and analysis.idle:
        X = np.column_stack([minimum_norm(Pu, Pa[:, k], nu - len(analysis.idle))
                             for k in range(Pa.shape[1])]) if Pa.shape[1] else Pa.T
        return X if np.all(np.isfinite(X)) else None
    if nu <= 3:
        inv = _inverse(Pu) if nc == nu else _inverse(Pu.T @ Pu)
        if inv is None:
            return None
        X = inv @ Pa if nc == nu else inv @ (Pu.T @ Pa)
    else:
        try:
            X = PassiveFactor(Pu, None, math.inf).solve(Pa)
        except Exception:  # noqa: BLE001 (a singular or non-finite block: no prediction)
            return None
    return X if np.all(np.isfinite(X)) else None


def start_of(chain, q_start: np.ndarray) -> Start:
    """A normalized start (nq,) brought onto the closure: the closed pose closest to it.

    The one search of :mod:`noc.model.reference`
    (:func:`~noc.model.reference.closest_closed_pose`): damped least squares with every joint
    free, the actuated ones included, from the start and seeded perturbations of it. For
    ``chain.q_reference`` every start is tried and the nearest closed pose kept (once per
    chain); for another start (a ``q_guess``, per sample), the closed pose that damped least
    squares reaches from the first start that closes the loops.

    Raises:
        NotConverged: the loops cannot be closed near ``q_start``
            (:class:`~noc.model.reference.LoopsLeftOpen`, naming the closures left open).
    """
    if chain.nc == 0:
        return Start(q_start, 0.0)
    r, P = chain._evaluate(q_start)
    if math.sqrt(float(r @ r)) <= chain.tol:
        return Start(q_start, 0.0, P)
    closed = closest_closed_pose(chain, q_start, chain.tol,
                                 exhaustive=q_start is chain.q_reference)
    return Start(closed.q, closed.moved)


def follow(chain, q: np.ndarray, qa: np.ndarray, data: pin.Data | None = None, *,
           P: np.ndarray | None = None, X: np.ndarray | None = None, sig: int | None = None,
           first: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """From a closed q (nq,) to the closed configuration at qa (na,) in q's mode.

    Args:
        chain: the closed chain.
        q: a closed, normalized configuration (the previous sample, or a :class:`Start`'s).
        qa: the actuated coordinates to reach, validated (na,).
        data: the ``pin.Data`` to compute in (default ``chain.data``).
        P: Phi at q in the closures' frames (nc, nv) if known (the previous state's), else
            evaluated.
        X: X = Phi_u^+ Phi_a at q (nu, na) if known (the previous state's), else computed.
        sig: the signature at q (:func:`signature`) if known, else computed.
        first: continuation from a start (steps of at most :data:`FIRST_STEP`), not from the
            previous sample (one step, subdivided only on a suspicion).

    Returns:
        q (nq,), the residual (nc,) and Phi (nc, nv) in the closures' frames at q, as
        :meth:`noc.ClosedChain.newton` leaves them, and the signature at q.

    Raises:
        ModeChange: the mode cannot be kept: a step of :data:`MIN_FRACTION` of the interval
            still changes the sign of det Phi_u or jumps.
        NotConverged: the loops cannot be closed on the way nor at qa (qa outside the
            workspace: the message says how far the continuation got and, where it stopped
            at a singularity of Phi_u, that this is a limit of the mechanism, a fold where
            the actuated coordinates can go no further), or :data:`MAX_STEPS` steps did not
            reach qa (the last one's residual).
    """
    analysis = getattr(chain, "_idle", None)
    if analysis is not None and analysis.internal:
        from .driven import follow_driven
        return follow_driven(chain, q, qa, data, first, follow)
    model, idx_a, idx_u, idx_qa = chain.model, chain.idx_a, chain.idx_u, chain.idx_qa
    if chain.nc == 0:
        out = q.copy()
        out[idx_qa] = qa
        return out, np.zeros(0), np.zeros((0, chain.nv)), 1
    qa0 = q[idx_qa].copy()
    delta = qa - qa0
    if not delta.any():
        q, r, P = chain._newton(qa, q, data)
        return q, r, P, signature(chain, P)
    if P is None:
        P = chain._evaluate(q, data)[1]
    if X is None:
        X = tangent(chain, P)
    if sig is None:
        sig = signature(chain, P)
    span = float(np.abs(delta).max())
    t, h = 0.0, (min(1.0, FIRST_STEP / span) if first else 1.0)
    h_max = h
    dv = np.zeros(chain.nv)
    failure: tuple[str, np.ndarray | None, float] | None = None
    for _ in range(MAX_STEPS):
        h = min(h, 1.0 - t)
        target = qa if t + h >= 1.0 else qa0 + (t + h) * delta
        dqa = target - q[idx_qa]
        dv[:] = 0.0
        dv[idx_a] = dqa
        if X is not None:
            dv[idx_u] = -(X @ dqa)
        q_pred = pin.integrate(model, q, dv)
        ok = False
        try:
            q_new, r_new, P_new = chain._newton(target, q_pred, data, True)
        except NotConverged as exc:
            failure = ("not closed", exc.q, exc.residual)
        else:
            sig_new = signature(chain, P_new)
            d_u = pin.difference(model, q_pred, q_new)[idx_u]
            jump, step = math.sqrt(float(d_u @ d_u)), math.sqrt(float(dv @ dv))
            if sig_new != sig and sig != 0:  # from a singular start, any sign
                failure = ("sign", q_new, 0.0)
            elif jump > CONTRACTION * step + _FLOOR:
                failure = ("jump", q_new, jump)
            else:
                ok = True
        if ok:
            t = 1.0 if target is qa else t + h
            q, P, sig = q_new, P_new, sig_new
            if t >= 1.0:
                return q, r_new, P, sig
            X = tangent(chain, P)
            h = min(2.0 * h, h_max)
            continue
        h *= 0.5
        if h < MIN_FRACTION:
            kind, q_bad, value = failure  # type: ignore[misc]
            # a fold of the workspace (two modes merge) or a crossing: is qa reachable at all?
            q_end = q.copy()
            q_end[idx_qa] = qa
            try:
                q_end = solve_closure(chain, q_end, idx_u, chain.tol)
            except NotConverged as exc:
                raise _beyond_reach(chain, exc, t, P, first) from None
            if kind == "not closed":
                kind, q_bad = "leaves", q_end
            sig_bad = signature(chain, chain._evaluate(q_bad, data)[1])
            raise ModeChange(kind, q, q_bad, sig, sig_bad, _condition(chain, P),
                             value if kind == "jump" else float("nan"))
    r = chain._evaluate(q, data)[0]
    raise NotConverged(float(np.linalg.norm(r)), MAX_STEPS, q, chain.tol)


def _beyond_reach(chain, exc: NotConverged, t: float, P: np.ndarray,
                  first: bool) -> NotConverged:
    """The error of a completion stopped at a fold of the workspace.

    The continuation (from the start if ``first``, else from the previous sample) reached the
    fraction t of the way, at the last closed configuration (Phi there: P, (nc, nv)), and qa
    closes neither from there nor by least squares (``exc``).
    """
    s = np.linalg.svd(P[:, chain.idx_u], compute_uv=False)
    analysis = getattr(chain, "_idle", None)
    # rank nu - ni at a regular pose: the idle spins' zero singular values are no singularity
    rank = len(chain.idx_u) - (len(analysis.idle) if analysis is not None else 0)
    s = s[:max(min(rank, s.size), 1)]
    condition = float(s[0] / s[-1]) if s[-1] > 0.0 else float("inf")
    origin = "the start" if first else "the previous sample"
    if condition > NEAR_SINGULAR:
        reason = (f"the motion leaves the workspace: from {origin} the loops close "
                  f"only {t:.0%} of the way, where the passive joints reach a singularity "
                  f"(condition number of Phi_u {condition:.3g}: with the actuators locked "
                  "the mechanism gains a motion, a limit of its actuated coordinates), and "
                  "the loops do not close at these actuated coordinates in this mode (they "
                  "are outside its workspace); this is a limit of the mechanism, not of the "
                  "solver: keep the motion inside its workspace (a smaller amplitude, or "
                  "away from this pose)")
    else:
        reason = (f"the continuation stops: from {origin} the loops close only {t:.0%} "
                  f"of the way (condition number of Phi_u there {condition:.3g}) and not at "
                  "these actuated coordinates from there (they may be outside the "
                  "workspace); keep the motion inside the workspace, or give a q_guess")
    return NotConverged(exc.residual, exc.iterations, exc.q, exc.tol, reason)


def _condition(chain, P: np.ndarray) -> float:
    """The 2-norm condition number of Phi_u from Phi (nc, nv)."""
    s = np.linalg.svd(P[:, chain.idx_u], compute_uv=False)
    return float(s[0] / s[-1]) if s.size and s[-1] > 0.0 else float("inf")
