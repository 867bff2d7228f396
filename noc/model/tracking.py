"""The one completion routine: actuated coordinates to a full configuration, in one mode.

A parallel mechanism has several closed configurations at the same actuated coordinates qa
(its assembly modes). Every path of noc that turns qa into q (:meth:`noc.ClosedChain.complete`,
:func:`noc.assemble`, the states, the dynamics, the joint-space model, the simulation, the
regressor, the derivatives, the command line and the viewers) goes through :func:`follow`,
which keeps the mode it starts in:

1. the start is ``q_guess`` if given, else ``chain.q_reference`` (the file's reference pose:
   the URDF zero pose, the MJCF keyframe or ``qpos0``, or the user's ``q_reference``). A start
   that does not close the loops is first projected onto the closure: damped least squares on
   its passive coordinates (:func:`noc.model.closing.solve_closure`), or on all of them if
   that does not close the loops, reported as the distance it moved (:attr:`Start.moved`);
2. from a start far from the wanted qa (the first sample of a motion) the qa are reached by
   continuation: at least :data:`FIRST_STEPS` steps along the straight line in qa;
3. from the previous sample of a motion, one step, predicted along the motion's tangent
   (dq_u = -X dq_a, eq. 9) and corrected by Newton's method (:meth:`noc.ClosedChain.newton`).

Each step is accepted only if it keeps the mode: the sign of det Phi_u (on the closure rows
chosen once per chain, :func:`signature`) is unchanged, and Newton's correction of the
prediction is at most :data:`CONTRACTION` times the step (a jump to another branch is not).
Otherwise the step is halved, down to :data:`MIN_FRACTION` of the interval; a step that still
fails there is a crossing of a parallel (type-II) singularity or a jump the motion cannot
explain: :class:`~noc.errors.ModeChange`. Never a silent switch.

The chain's closed form (``completion=``, the 3-PSP's) is used as it is when no ``q_guess`` is
given: it defines its own mode.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .._linalg import PassiveFactor
from ..errors import ModeChange, NotConverged
from .closing import solve_closure

__all__ = ["CONTRACTION", "FIRST_STEPS", "MIN_FRACTION", "NEAR_SINGULAR", "Start", "follow",
           "mode_of", "signature", "start_of", "tangent"]

#: Samples of a motion whose condition number of Phi_u (the estimate of
#: :class:`noc.State`'s factorisation, a 1-norm figure within a factor nu of the 2-norm one)
#: exceeds this are named in one :class:`~noc.errors.NearSingularity` warning.
NEAR_SINGULAR = 1e4

#: Steps of the continuation from a start to the first sample (at least).
FIRST_STEPS = 8

#: Largest Newton correction of a prediction, as a fraction of the predicted step (norm of the
#: tangent step, m and rad together), for the step to be accepted as staying in its mode.
CONTRACTION = 0.5

#: Smallest step, as a fraction of the interval between two samples, before
#: :class:`~noc.errors.ModeChange` is raised.
MIN_FRACTION = 2.0 ** -24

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


def _rows(chain) -> np.ndarray:
    """The closure rows whose passive block decides the mode, chosen once per chain.

    All rows when Phi_u is square; with redundant rows, the nu rows of largest pivots of a
    pivoted QR of Phi_u^T at the reference pose (in the closures' own frames).
    """
    rows = getattr(chain, "_noc_mode_rows", None)
    if rows is None:
        nu = len(chain.idx_u)
        if chain.nc == nu or chain.nc == 0:
            rows = np.arange(chain.nc)
        else:
            from scipy.linalg import qr
            _, P = chain._evaluate(chain.q_reference, chain.model.createData())
            _, _, piv = qr(P[:, chain.idx_u].T, pivoting=True, mode="economic")
            rows = np.sort(piv[:nu])
        chain._noc_mode_rows = rows
    return rows


def signature(chain, P: np.ndarray) -> int:
    """The sign of det Phi_u (+1, -1, or 0 if singular) from Phi in the closures' frames.

    ``P`` is (nc, nv) as :meth:`noc.ClosedChain._evaluate` returns it. 1 without passive
    joints. Two configurations with different signs are in different assembly modes; the sign
    alone does not tell every mode apart (a mechanism may have more than two).
    """
    idx_u = chain.idx_u
    if not len(idx_u) or not chain.nc:
        return 1
    d = np.linalg.det(P[np.ix_(_rows(chain), idx_u)])
    return int(np.sign(d)) if math.isfinite(d) else 0


def mode_of(chain, q: np.ndarray) -> int:
    """The signature (sign of det Phi_u, :func:`signature`) of a closed configuration q (nq,)."""
    return signature(chain, chain._evaluate(q)[1]) if chain.nc else 1


def tangent(chain, P: np.ndarray) -> np.ndarray | None:
    """X = Phi_u^+ Phi_a (nu, na) from Phi (nc, nv), or None where Phi_u is singular."""
    try:
        f = PassiveFactor(P[:, chain.idx_u], None, math.inf)
    except Exception:  # noqa: BLE001 (a singular or non-finite block: no prediction)
        return None
    X = f.solve(P[:, chain.idx_a])
    return X if np.all(np.isfinite(X)) else None


def start_of(chain, q_start: np.ndarray) -> Start:
    """A normalized start (nq,) brought onto the closure (least squares).

    Damped least squares on the passive coordinates, the actuated ones held; if that does not
    close the loops (the start's qa outside the workspace), on all coordinates.

    Raises:
        NotConverged: the loops cannot be closed near ``q_start``.
    """
    if chain.nc == 0:
        return Start(q_start, 0.0)
    r = chain._evaluate(q_start)[0]
    if math.sqrt(float(r @ r)) <= chain.tol:
        return Start(q_start, 0.0)
    try:  # the actuated coordinates held, as far as the loops close so
        q = solve_closure(chain, q_start, chain.idx_u, chain.tol)
    except NotConverged:
        q = solve_closure(chain, q_start, np.arange(chain.nv), chain.tol)
    return Start(q, float(np.linalg.norm(pin.difference(chain.model, q_start, q))))


def follow(chain, q: np.ndarray, qa: np.ndarray, data: pin.Data | None = None, *,
           P: np.ndarray | None = None, X: np.ndarray | None = None, first: bool = False
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """From a closed q (nq,) to the closed configuration at qa (na,) in q's mode.

    Args:
        chain: the closed chain.
        q: a closed, normalized configuration (the previous sample, or a :class:`Start`'s).
        qa: the actuated coordinates to reach, validated (na,).
        data: the ``pin.Data`` to compute in (default ``chain.data``).
        P: Phi at q in the closures' frames (nc, nv) if known (the previous state's), else
            evaluated.
        X: X = Phi_u^+ Phi_a at q (nu, na) if known (the previous state's), else computed.
        first: continuation from afar (at least :data:`FIRST_STEPS` steps), not from the
            previous sample (one step, subdivided only on a suspicion).

    Returns:
        q (nq,), and the residual (nc,) and Phi (nc, nv) in the closures' frames at q, as
        :meth:`noc.ClosedChain.newton` leaves them.

    Raises:
        ModeChange: the mode cannot be kept: a step of :data:`MIN_FRACTION` of the interval
            still changes the sign of det Phi_u or jumps.
        NotConverged: the loops cannot be closed on the way (qa outside the workspace).
    """
    model, idx_a, idx_u, idx_qa = chain.model, chain.idx_a, chain.idx_u, chain.idx_qa
    if chain.nc == 0:
        out = q.copy()
        out[idx_qa] = qa
        return out, np.zeros(0), np.zeros((0, chain.nv))
    qa0 = q[idx_qa].copy()
    delta = qa - qa0
    if not delta.any():
        return chain._newton(qa, q, data)
    if P is None:
        P = chain._evaluate(q, data)[1]
    if X is None:
        X = tangent(chain, P)
    sig = signature(chain, P)
    t, h = 0.0, (1.0 / FIRST_STEPS if first else 1.0)
    h_max = h
    dv = np.zeros(chain.nv)
    failure: tuple[str, np.ndarray | None, float] | None = None
    while True:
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
            q_new, r_new, P_new = chain._newton(target, q_pred, data)
        except NotConverged as exc:
            failure = ("not closed", exc.q, exc.residual)
        else:
            sig_new = signature(chain, P_new)
            jump = float(np.linalg.norm(pin.difference(model, q_pred, q_new)[idx_u]))
            step = float(np.linalg.norm(dv))
            if sig_new != sig:
                failure = ("sign", q_new, 0.0)
            elif jump > CONTRACTION * step + _FLOOR:
                failure = ("jump", q_new, jump)
            else:
                ok = True
        if ok:
            t = 1.0 if target is qa else t + h
            q, P = q_new, P_new
            if t >= 1.0:
                return q, r_new, P
            X = tangent(chain, P)
            h = min(2.0 * h, h_max)
            continue
        h *= 0.5
        if h < MIN_FRACTION:
            kind, q_bad, value = failure  # type: ignore[misc]
            # a fold of the workspace (two modes merge) or a crossing: is qa reachable at all?
            q_end = q.copy()
            q_end[idx_qa] = qa
            q_end = solve_closure(chain, q_end, idx_u, chain.tol)  # NotConverged: outside
            if kind == "not closed":
                kind, q_bad = "leaves", q_end
            sig_bad = signature(chain, chain._evaluate(q_bad, data)[1])
            raise ModeChange(kind, q, q_bad, sig, sig_bad, _condition(chain, P),
                             value if kind == "jump" else float("nan"))


def _condition(chain, P: np.ndarray) -> float:
    """The 2-norm condition number of Phi_u from Phi (nc, nv)."""
    s = np.linalg.svd(P[:, chain.idx_u], compute_uv=False)
    return float(s[0] / s[-1]) if s.size and s[-1] > 0.0 else float("inf")
