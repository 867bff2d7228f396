"""The right-hand side of :func:`noc.simulate.simulate` (private): eq. 33 as an ODE.

The state is the actuated coordinates with the work and dissipation; the completion continues
from one evaluation to the next; failed evaluations are recorded, and an integration that
cannot go on is stopped (instead of letting the integrator loop forever).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable

import numpy as np

from .dynamics.forward import forward_dynamics
from .dynamics.friction import Friction
from .errors import NocError, ShapeError, SimulationError
from .model.chain import ClosedChain
from .sample.complement import complement

__all__ = ["MAX_FAILED_EVALUATIONS", "Forces"]

#: Actuator forces as a function of time and state: (t [s], qa (na,), dqa (na,)) -> tau_a (na,).
Forces = Callable[[float, np.ndarray, np.ndarray], np.ndarray]



#: The largest number of consecutive right-hand-side evaluations that may fail (a trial stage
#: outside the workspace, a singular inertia, non-finite accelerations) before the simulation
#: stops with :class:`SimulationError`. Rejected steps near the edge of the workspace fail a few
#: dozen times in a row while the step shrinks; a few hundred means the integrator is stuck.
MAX_FAILED_EVALUATIONS = 500


class _Abort(Exception):
    """Raised by the right-hand side to stop :func:`solve_ivp` (private).

    :func:`simulate` re-raises it as :class:`SimulationError`; it never reaches the user.

    Attributes:
        message: what happened, naming the time.
        t: the time of the evaluation that stopped the integration [s].
        cause: the error of the last failed evaluation, or ``None``.
        t_reached: the last time at which the right-hand side could be evaluated [s], <= t.
    """

    def __init__(self, message: str, t: float, cause: BaseException | None, t_reached: float):
        self.message, self.t, self.cause, self.t_reached = message, t, cause, t_reached
        super().__init__(message)


def _as_result(raw: object, what: str, t: float, na: int) -> np.ndarray:
    """The return value of a user callable as a float array of shape (na,).

    Raises:
        ShapeError: not a real numeric array of shape (na,); the name holds ``what`` and t.
    """
    try:
        arr = np.asarray(raw)
        ok_kind = arr.dtype.kind in "iuf"
    except Exception:  # ragged lists and the like
        ok_kind = False
    if not ok_kind:
        raise ShapeError(f"{what}(t = {t:.9g} s)", f"a real array of shape ({na},)",
                         type(raw).__name__)
    if arr.shape != (na,):
        raise ShapeError(f"{what}(t = {t:.9g} s)", f"of shape ({na},)", arr.shape)
    return arr.astype(float)


class _System:
    """The right-hand side of the ODE, with the completion continuation and failure record.

    A failed evaluation (a :class:`~noc.errors.NocError` of the completion or the dynamics, or
    non-finite accelerations) is answered with NaN so that the integrator rejects the step and
    shrinks it, and is recorded in ``failure``. The integration is stopped by raising
    :class:`_Abort` when the evaluation at the initial state fails (no step can be taken), when
    the integrator asks for a non-finite time (its step size became NaN), or after
    :data:`MAX_FAILED_EVALUATIONS` consecutive failures.
    """

    def __init__(self, chain: ClosedChain, forces: Forces, friction: Friction | None,
                 q0: np.ndarray, continuation: bool, progress: Callable[[float], None] | None,
                 t0: float, t1: float, dynamics: Callable | None = None,
                 y0: np.ndarray | None = None):
        self.chain, self.forces, self.friction = chain, forces, friction
        self.dynamics = dynamics
        if dynamics is not None:
            continuation = False  # the compiled dynamics completes the state itself
        self.na = chain.na
        self.continuation = continuation
        self.q_last = q0
        self.progress = progress
        self.t0 = t0
        self.y0 = None if y0 is None else np.array(y0[:2 * chain.na], dtype=float)
        self.t_shown, self.t_step = t0, 1e-3 * (t1 - t0)
        self.nfev = 0
        self.failure: tuple[float, NocError] | None = None  # the latest failed evaluation
        # the latest failed evaluations (time [s], error), for the error report
        self.failures: deque[tuple[float, NocError]] = deque(maxlen=MAX_FAILED_EVALUATIONS)
        self.failed_in_a_row = 0  # consecutive failed evaluations
        self.t_ok = t0  # the time of the last successful evaluation [s]
        # completed configurations seen along the way (continuation only): output guesses
        self.seen_t: list[float] = [t0]
        self.seen_q: list[np.ndarray] = [q0]

    def complete(self, qa: np.ndarray) -> np.ndarray:
        if not self.continuation:
            return self.chain.complete(qa)
        q = self.chain._complete_near(qa, self.q_last)  # one step from the last q, in its mode
        self.q_last = q
        return q

    def guess_near(self, t: float) -> np.ndarray:
        """The completed configuration of the evaluation closest in time to t."""
        if not isinstance(self.seen_t, np.ndarray):
            self.seen_t = np.asarray(self.seen_t)
        return self.seen_q[int(np.argmin(np.abs(self.seen_t - t)))]

    def tau(self, t: float, qa: np.ndarray, dqa: np.ndarray) -> np.ndarray:
        """``forces(t, qa, dqa)`` validated, shape (na,) [N or N m]; errors name the time.

        Raises:
            SimulationError: the callable raised (its error is the ``cause``).
            ShapeError: it returned something other than a finite real array of shape (na,).
        """
        try:
            raw = self.forces(t, qa.copy(), dqa.copy())
        except NocError as exc:
            raise SimulationError(f"the forces callable failed at t = {t:.9g} s: {exc}", t,
                                  exc) from exc
        except Exception as exc:  # a bug in the callable: name the time, keep the error
            raise SimulationError(f"the forces callable failed at t = {t:.9g} s: "
                                  f"{type(exc).__name__}: {exc}", t, exc) from exc
        tau = _as_result(raw, "forces", t, self.na)
        if not np.all(np.isfinite(tau)):
            raise ShapeError(f"forces(t = {t:.9g} s)", f"of shape ({self.na},) with finite "
                             "entries", tau.tolist())
        return tau

    def _accelerations(self, t: float, qa: np.ndarray, dqa: np.ndarray, tau: np.ndarray,
                       q: np.ndarray | None) -> object:
        """The accelerations ddqa, (na,) [m/s^2 or rad/s^2] (``dynamics``'s: unvalidated).

        From ``dynamics`` if given, else :func:`noc.forward_dynamics` of the chain.

        Raises:
            NocError: the state is outside the workspace or singular (a failed stage).
            SimulationError: ``dynamics`` raised an error that is not a noc error.
        """
        if self.dynamics is None:
            return forward_dynamics(self.chain, qa, dqa, tau, friction=self.friction,
                                    q_guess=q if self.continuation else None)
        try:
            return self.dynamics(qa.copy(), dqa.copy(), tau.copy())
        except NocError:
            raise
        except Exception as exc:  # a bug in the callable: name the time, keep the error
            raise SimulationError(f"the dynamics callable failed at t = {t:.9g} s: "
                                  f"{type(exc).__name__}: {exc}", t, exc) from exc

    def _failed(self, t: float, y: np.ndarray, exc: NocError | None) -> np.ndarray:
        """Record a failed evaluation and answer NaN, or stop the integration (:class:`_Abort`)."""
        if exc is not None:
            self.failure = (t, exc)
            self.failures.append(self.failure)
        self.failed_in_a_row += 1
        cause = self.failure[1] if self.failure is not None else None
        why = f": {cause}" if cause is not None else ""
        if t == self.t0 and self.y0 is not None and np.array_equal(y[:2 * self.na], self.y0):
            raise _Abort(f"the dynamics cannot be evaluated at the initial state, t = {t:.9g} s"
                         f"{why}", t, cause, self.t0)
        if self.failed_in_a_row >= MAX_FAILED_EVALUATIONS:
            raise _Abort(f"the integrator is stuck at t = {t:.9g} s: {self.failed_in_a_row} "
                         f"consecutive evaluations of the dynamics failed{why}", t, cause,
                         min(self.t_ok, t))
        return np.full_like(y, np.nan)

    def __call__(self, t: float, y: np.ndarray) -> np.ndarray:
        self.nfev += 1
        na = self.na
        t = float(t)
        if not math.isfinite(t):  # the step size became NaN: scipy would loop forever
            cause = self.failure[1] if self.failure is not None else None
            t_last = self.failure[0] if self.failure is not None else self.t_ok
            why = f": {cause}" if cause is not None else ""
            raise _Abort(f"the integrator's step size became non-finite after t = {t_last:.9g} s"
                         f"{why}", t_last, cause, min(self.t_ok, t_last))
        if self.progress is not None and t >= self.t_shown + self.t_step:
            self.t_shown = t
            try:
                self.progress(t)
            except Exception as exc:  # not to be mistaken for a failure of the integrator
                raise SimulationError(f"the progress callback failed at t = {t:.9g} s: "
                                      f"{type(exc).__name__}: {exc}", t, exc) from exc
        if not np.all(np.isfinite(y)):
            return self._failed(t, y, None)
        qa, dqa = y[:na], y[na:2 * na]
        need_q = self.continuation or self.friction is not None
        try:
            q = self.complete(qa) if need_q else None
        except NocError as exc:
            return self._failed(t, y, exc)
        tau = self.tau(t, qa, dqa)
        try:
            raw = self._accelerations(t, qa, dqa, tau, q)
        except SimulationError:
            raise
        except NocError as exc:
            return self._failed(t, y, exc)
        # a wrong shape or type is a bug of the callable (ShapeError now); NaN a failed stage
        ddqa = _as_result(raw, "dynamics", t, na)
        if not np.all(np.isfinite(ddqa)):
            return self._failed(t, y, ShapeError(
                f"dynamics(t = {t:.9g} s)", f"of shape ({na},) with finite entries",
                ddqa.tolist()))
        out = np.empty_like(y)
        out[:na], out[na:2 * na] = dqa, ddqa
        out[2 * na] = float(tau @ dqa)
        if self.friction is None:
            out[2 * na + 1] = 0.0
        else:
            dq = complement(self.chain, q).L @ dqa
            out[2 * na + 1] = float(self.friction.torques(self.chain, dq) @ dq)
        if not np.all(np.isfinite(out)):  # e.g. the work tau . dqa overflowed
            return self._failed(t, y, None)
        self.failed_in_a_row = 0
        self.t_ok = max(self.t_ok, t)
        if self.continuation:
            self.seen_t.append(t)
            self.seen_q.append(q)
        return out


def _failed_run(system: _System, message: str, t_reached: float | None,
                earliest: bool = False) -> SimulationError:
    """The error of an integration that stopped early.

    Args:
        system: the right-hand side, with its record of failed evaluations.
        message: what the integrator said.
        t_reached: the last time the integrator accepted [s], or ``None`` if unknown.
        earliest: name the earliest failure after ``t_reached`` (a solver that stepped on
            through failures) instead of the latest (the step shrank onto the failing time).

    Returns:
        a :class:`SimulationError` naming the failed evaluation and its error as the cause
        when one happened after ``t_reached`` (the motion left the workspace), else naming the
        integrator's message with no cause.
    """
    t_from = system.t0 if t_reached is None else t_reached
    failures = [f for f in system.failures if f[0] >= t_from]
    if failures:
        t_fail, cause = min(failures, key=lambda f: f[0]) if earliest else failures[-1]
        return SimulationError(
            f"the motion left the workspace or met a singularity at t = {t_fail:.9g} s: "
            f"{cause}", t_fail, cause, t_fail if t_reached is None else min(t_reached, t_fail))
    t_end = system.t_ok if t_reached is None else t_reached
    return SimulationError(f"the integrator failed at t = {t_end:.9g} s: {message}", t_end,
                           None, t_end)
