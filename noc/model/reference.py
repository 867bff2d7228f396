"""The reference pose: the closed configuration closest to a given pose, every joint free.

A robot file gives a pose (a URDF's zero pose, an MJCF file's keyframe or ``qpos0``) that need
not close the loops: the published example-parallel-robots legs do not close with their
motors at zero. The reference pose of the chain, which picks its default assembly mode, is
then the closed configuration (phi(q) = 0, the paper's eq. 2) closest to the given pose, with
every joint free, the actuated ones included. :func:`closest_closed_pose` finds it by damped
least squares (:func:`noc.model.closing.solve_closure`, Levenberg-Marquardt on the
configuration manifold) from several starts, and keeps the closed one closest to the given
pose in the tangent norm ``|pin.difference(model, q_given, q)|`` [m, rad]:

1. the given pose itself;
2. :data:`STARTS` - 1 deterministic perturbations of it, ``pin.integrate(model, q_given, dv)``
   with dv drawn from a normal distribution of standard deviation :data:`PERTURBATION`
   [m or rad per coordinate] by ``numpy.random.default_rng(SEED)``, the same for every call.

From each start that closes the loops, projected Gauss-Newton steps (within the null space
of Phi, the loops closed again after each) bring it to the nearest closed pose, where the
gradient of the distance has no component along the closure (:func:`stationarity`, at most
:data:`STATIONARY`). Every start is tried, so that the result does not depend on which start
converged first: damped least squares from the given pose itself often ends farther than
from a perturbation of it. If none closes the loops, :class:`LoopsLeftOpen` names each
closure left open (residual above :data:`OPEN`) with its residual [m, rad] at the start that
came closest to closing.

Every loader (:mod:`noc.loaders`) and the start of the one completion routine
(:func:`noc.model.tracking.start_of`) use this routine; the projection of a per-sample guess
stops at the first start that closes the loops (``exhaustive=False``), unrefined. A loader
reads the closures before a chain exists (a chain needs its reference pose to count its
degrees of freedom), so the routine reads a :class:`~noc.model.closing.Closable`: a
:class:`noc.ClosedChain`, or the :class:`ClosureProbe` of a model and its closures.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import NotConverged, bounded
from .closing import RCOND, Closable, residual_and_jacobian, solve_closure
from .closures import Closure
from .equations import ClosureEquations

__all__ = ["OPEN", "PERTURBATION", "REFINE_STEPS", "SEED", "STARTS", "STATIONARY",
           "ClosureProbe", "LoopsLeftOpen", "ReferencePose", "closest_closed_pose",
           "stationarity"]

#: Starts of the search: the given pose, then ``STARTS - 1`` perturbations of it.
STARTS = 8

#: Seed of the perturbations (``numpy.random.default_rng``): every call draws the same ones.
SEED = 20261224

#: Standard deviation of each tangent coordinate of a perturbation [m or rad].
PERTURBATION = 0.3

#: Projected gradient of the distance, relative to max(distance, 1), at which the search for
#: the nearest closed pose stops [m, rad].
STATIONARY = 1e-12

#: Most steps of that search from each closed start.
REFINE_STEPS = 50

#: Halvings of a step of that search that does not bring the pose nearer.
HALVINGS = 8

#: A closure whose residual norm at the best start is above this (and the tolerance) is named
#: open by :class:`LoopsLeftOpen` [m, rad]; if none is, those above the tolerance are.
OPEN = 1e-6


class LoopsLeftOpen(NotConverged):
    """No start of :func:`closest_closed_pose` closed the loops.

    A :class:`~noc.errors.NotConverged` (its ``residual``, ``iterations`` and ``q`` are those
    of the start that came closest), which also names the closures left open.

    Attributes:
        open_closures: ``(label, residual)`` of each closure whose residual norm is above
            :data:`OPEN` at the best start, in the chain's order; the label is
            ``'<kind> closure "<frame1>" -- "<frame2>"'`` and the residual the norm of its
            rows [m, rad].
        starts: the number of starts tried.
    """

    def __init__(self, residual: float, iterations: int, q: np.ndarray, tol: float,
                 open_closures: Sequence[tuple[str, float]], starts: int):
        super().__init__(residual, iterations, q, tol)
        self.open_closures = [(str(label), float(value)) for label, value in open_closures]
        self.starts = int(starts)
        listed = "; ".join(f"{label}: residual {value:.3g}"
                           for label, value in self.open_closures)
        self.args = (f"the loop closures did not converge: no pose closes them from "
                     f"{self.starts} starts (the given pose and {self.starts - 1} perturbations "
                     "of it, every joint free); the best leaves "
                     f"{len(self.open_closures)} closure(s) open [m, rad]: {listed}; check the "
                     "closure frames and kinds, or give a reference pose that closes them",)


@dataclass(frozen=True)
class ReferencePose:
    """The closed configuration closest to a given pose.

    Attributes:
        q: the closed configuration (nq,), ``|phi(q)| <= tol`` [m, rad].
        moved: its distance to the given pose, ``|pin.difference(model, q_given, q)|``
            [m, rad] (0.0 if the given pose closes the loops).
        start: the start it came from (0 the given pose, k >= 1 the k-th perturbation).
    """

    q: np.ndarray
    moved: float
    start: int = 0


class ClosureProbe(ClosureEquations):
    """The closure equations of a model and its closures, without a chain (a ``Closable``).

    What a loader searches a reference pose with before it makes the chain.

    Args:
        model: the open tree (not copied, not changed).
        closures: its closures (their frames in ``model``).
        q_reference: the pose the closures are defined at, where a kind needs one (the
            given pose of the search); default ``pin.neutral(model)``.

    Raises:
        UnknownName: a closure frame is not in the model.
        InvalidChain: a closure kind that the equations do not compute.
    """

    def __init__(self, model: pin.Model, closures: Sequence[Closure],
                 q_reference: np.ndarray | None = None):
        self.model = model
        self.data = model.createData()
        self.closures = tuple(closures)
        self.q_reference = pin.neutral(model) if q_reference is None else q_reference
        self._state_owner = None
        self._index_closures()


def _label(closure: object) -> str:
    """``'<kind> closure "<frame1>" -- "<frame2>"'`` (or the coupling's joints)."""
    first = getattr(closure, "frame1", None) or getattr(closure, "joint1", "?")
    second = getattr(closure, "frame2", None) or getattr(closure, "joint2", None) or "-"
    return f'{closure.kind} closure "{bounded(first)}" -- "{bounded(second)}"'


def _starts(model: pin.Model, q: np.ndarray, count: int, seed: int, scale: float):
    """The given pose, then ``count - 1`` seeded perturbations of it (nq,) each."""
    yield q
    rng = np.random.default_rng(seed)
    for _ in range(count - 1):
        yield pin.integrate(model, q, scale * rng.standard_normal(model.nv))


def stationarity(chain: Closable, q_given: np.ndarray, q: np.ndarray) -> float:
    """How far a closed q (nq,) is from being the closed pose nearest to q_given, [m, rad].

    The norm of the gradient of ``|pin.difference(model, q_given, q)|^2 / 2`` projected onto
    the motions that keep the loops closed (the null space of Phi at q): zero at a nearest
    closed pose (a local one), whatever the distance.
    """
    N = _null_space(residual_and_jacobian(chain, q)[1])
    e = pin.difference(chain.model, q_given, q)
    J = pin.dDifference(chain.model, q_given, q, pin.ArgumentPosition.ARG1)
    return float(np.linalg.norm(N.T @ (J.T @ e)))


def _null_space(P: np.ndarray) -> np.ndarray:
    """An orthonormal basis (nv, k) of the null space of Phi (nc, nv), redundant rows allowed."""
    _, s, Vt = np.linalg.svd(P)
    rank = int(np.sum(s > RCOND * s[0])) if s.size and s[0] > 0.0 else 0
    return Vt[rank:].T


def _nearest(chain: Closable, q_given: np.ndarray, q: np.ndarray, tol: float) -> np.ndarray:
    """From a closed q, the closed pose nearest to q_given: projected Gauss-Newton steps.

    Each step moves q within the tangent space of the closure (the null space N of Phi) by
    the Gauss-Newton step of ``|pin.difference(q_given, q)|^2 / 2``, then closes the loops
    again (:func:`~noc.model.closing.solve_closure`); a step is kept only if it brings q
    nearer. It stops when the projected gradient is at most :data:`STATIONARY` relative to
    the distance, or after :data:`REFINE_STEPS` steps.
    """
    model = chain.model
    free = np.arange(chain.nv)
    dist = float(np.linalg.norm(pin.difference(model, q_given, q)))
    grad = math.inf
    for _ in range(REFINE_STEPS):
        N = _null_space(residual_and_jacobian(chain, q)[1])
        if N.shape[1] == 0 or dist == 0.0:
            return q
        e = pin.difference(model, q_given, q)
        JN = pin.dDifference(model, q_given, q, pin.ArgumentPosition.ARG1) @ N
        g = float(np.linalg.norm(JN.T @ e))
        if g <= STATIONARY * max(dist, 1.0) or not g < grad:
            return q
        grad = g
        step = N @ np.linalg.lstsq(JN, -e, rcond=None)[0]
        for _ in range(HALVINGS):  # the curvature of the closure may make the step too long
            try:
                q_new = solve_closure(chain, pin.integrate(model, q, step), free, tol,
                                      restarts=0)
            except NotConverged:
                q_new = None
            if q_new is not None:
                dist_new = float(np.linalg.norm(pin.difference(model, q_given, q_new)))
                if dist_new <= dist * (1.0 + 1e-14):  # nearer, or as near within round-off
                    break
            step = 0.5 * step
        else:
            return q
        q, dist = q_new, dist_new
    return q


def _polish(chain: Closable, q: np.ndarray, steps: int = 3) -> np.ndarray:
    """Gauss-Newton steps (minimum norm) on a closed q while they shrink the residual."""
    r, P = residual_and_jacobian(chain, q)
    norm = float(np.linalg.norm(r))
    for _ in range(steps):
        if norm == 0.0:
            break
        q_new = pin.integrate(chain.model, q, -np.linalg.lstsq(P, r, rcond=RCOND)[0])
        r_new, P_new = residual_and_jacobian(chain, q_new)
        norm_new = float(np.linalg.norm(r_new))
        if not norm_new < norm:
            break
        q, r, P, norm = q_new, r_new, P_new, norm_new
    return q


def closest_closed_pose(chain: Closable, q: np.ndarray, tol: float = 1e-12, *,
                        starts: int = STARTS, seed: int = SEED,
                        perturbation: float = PERTURBATION,
                        exhaustive: bool = True) -> ReferencePose:
    """The closed configuration closest to q, every joint free (see the module notes).

    Args:
        chain: the closures to close (a :class:`noc.ClosedChain` or a :class:`ClosureProbe`).
        q: the given pose, normalized (nq,).
        tol: the residual norm accepted, ``|phi|`` [m, rad] (a chain's ``tol``).
        starts: the number of starts (the given pose and ``starts - 1`` perturbations).
        seed: the seed of the perturbations.
        perturbation: their standard deviation per tangent coordinate [m or rad].
        exhaustive: try every start, bring each closed one to the nearest closed pose
            (projected Gauss-Newton steps) and keep the nearest (True); or keep the first
            closed pose that damped least squares reaches, not refined (False: the cheap
            projection of a guess, near it but not the nearest).

    Returns:
        the closed pose closest to q among those the starts reach (:class:`ReferencePose`).

    Raises:
        LoopsLeftOpen: no start closes the loops; names each closure left open with its
            residual at the best start.
    """
    model = chain.model
    if chain.nc == 0:
        return ReferencePose(q.copy(), 0.0)
    r, _ = residual_and_jacobian(chain, q)
    if math.sqrt(float(r @ r)) <= tol:
        return ReferencePose(q.copy(), 0.0)
    free = np.arange(chain.nv)
    best: ReferencePose | None = None
    failed: NotConverged | None = None
    for k, start in enumerate(_starts(model, q, max(int(starts), 1), seed, perturbation)):
        try:  # the given pose may restart from perturbed iterates; the others are restarts
            closed = solve_closure(chain, start, free, tol, restarts=5 if k == 0 else 0)
        except NotConverged as exc:
            if failed is None or exc.residual < failed.residual:
                failed = exc
            continue
        if exhaustive:
            closed = _polish(chain, _nearest(chain, q, closed, tol))
        moved = float(np.linalg.norm(pin.difference(model, q, closed)))
        if best is None or moved < best.moved:
            best = ReferencePose(closed, moved, k)
        if not exhaustive:
            break
    if best is not None or failed is None:  # (failed is None only if a start closed)
        return best  # type: ignore[return-value]
    r, _ = residual_and_jacobian(chain, failed.q)
    left = [(_label(c), float(np.linalg.norm(r[rows])))
            for c, rows in zip(chain.closures, chain.closure_rows, strict=True)]
    open_ = ([item for item in left if item[1] > max(tol, OPEN)]
             or [item for item in left if item[1] > tol] or left)
    raise LoopsLeftOpen(failed.residual, failed.iterations, failed.q, tol, open_,
                        max(int(starts), 1))
