"""Forward dynamics simulation of a closed chain in its independent coordinates.

The joint-space model of the closed chain (eq. 33),

    I(qa) ddqa + C(qa, dqa) dqa - tau_g(qa) = tau_a (- L^T tau_f with friction),

is integrated with :func:`scipy.integrate.solve_ivp` in the independent (actuated) coordinates
alone: the state is y = [qa, dqa, W, D] with W the actuator work and D the energy dissipated by
joint friction, both integrated as extra states (dW/dt = tau_a . dqa, dD/dt = tau_f . dq), so
they are exact to the integrator's tolerance. ddqa comes from :func:`noc.forward_dynamics`.

Coordinate partitioning: the dependent coordinates are never integrated. At every evaluation
they are recomputed from qa by the chain's completion (:meth:`noc.ClosedChain.complete`: its
closed form, or Newton's method), so the loops stay closed to the completion's tolerance for
any length of simulation: there is no constraint drift to stabilise. With a Newton completion
(no closed form, or a ``q_guess`` given), each completion starts from the configuration of the
previous evaluation (continuation), which keeps the assembly mode.

The actuator forces are a callable ``forces(t, qa, dqa) -> tau_a``, so an open-loop history
(``lambda t, qa, dqa: tau_of(t)``) and a feedback controller are both possible. It must be a
function of its arguments only (no internal state): the integrator calls it at trial stages,
also of steps it rejects, and the result calls it again at the output times.

A trial stage that leaves the workspace (the completion fails, or the generalized inertia is
singular) is answered with NaN, so the integrator rejects the step and shrinks it. If the true
motion leaves the workspace, the step size collapses, the integration fails, and
:class:`SimulationError` reports the time at which the completion failed, with the original
error as ``cause``.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from .chain import ClosedChain
from .complement import complement
from .dynamics import Friction, forward_dynamics
from .errors import InvalidChain, NocError, ShapeError
from .validation import as_float_array, as_vector
from .verify import energy

__all__ = ["MAX_FAILED_EVALUATIONS", "METHODS", "Forces", "SimulationError", "SimulationResult",
           "simulate"]

#: Actuator forces as a function of time and state: (t [s], qa (na,), dqa (na,)) -> tau_a (na,).
Forces = Callable[[float, np.ndarray, np.ndarray], np.ndarray]

#: Integration methods of :func:`scipy.integrate.solve_ivp` that :func:`simulate` accepts.
METHODS = ("DOP853", "RK45", "RK23", "Radau", "BDF", "LSODA")


class SimulationError(NocError, RuntimeError):
    """The simulation could not continue: the state left the workspace or the solver failed.

    Attributes:
        t: the time at which it happened [s] (the last time the integrator tried).
        cause: the original error (e.g. :class:`~noc.errors.NotConverged`,
            :class:`~noc.errors.SingularConfiguration`, or a robot's workspace error), or
            ``None`` if the integrator itself gave up.
        t_reached: the last time the integrator accepted [s].
    """

    def __init__(self, message: str, t: float, cause: BaseException | None = None,
                 t_reached: float | None = None):
        self.t = float(t)
        self.cause = cause
        self.t_reached = float(t if t_reached is None else t_reached)
        super().__init__(message)


@dataclass(frozen=True)
class SimulationResult:
    """A simulated motion of a closed chain, at the output times.

    Attributes:
        t: output times, (N,) [s].
        qa: actuated positions, (N, na) [m or rad].
        dqa: actuated velocities, (N, na).
        ddqa: actuated accelerations from eq. 33 at the output states, (N, na).
        q: full configurations completed from qa, (N, nq).
        dq: full velocities L dqa (eq. 10), (N, nv).
        tau_a: the actuator forces ``forces(t, qa, dqa)``, (N, na) [N or N m].
        kinetic: kinetic energy (Pinocchio), (N,) [J].
        potential: potential energy -sum m_i g . c_i (Pinocchio), (N,) [J].
        total: kinetic + potential, (N,) [J].
        work: actuator work from t[0], the integral of tau_a . dqa, (N,) [J].
        dissipated: energy taken by joint friction from t[0], the integral of tau_f . dq,
            (N,) [J] (zero without friction).
        max_closure_residual: largest norm of the closure residual phi(q) over the outputs,
            evaluated by Pinocchio [m, rad].
        nfev: number of right-hand-side evaluations (each calls ``forces`` once; the outputs
            call it once more per output time).
        status: ``solve_ivp``'s status (0: the end of t_span was reached).
        message: ``solve_ivp``'s message.
        chain: the chain simulated.
    """

    t: np.ndarray
    qa: np.ndarray
    dqa: np.ndarray
    ddqa: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    tau_a: np.ndarray
    kinetic: np.ndarray
    potential: np.ndarray
    total: np.ndarray
    work: np.ndarray
    dissipated: np.ndarray
    max_closure_residual: float
    nfev: int
    status: int
    message: str
    chain: ClosedChain = field(repr=False, compare=False)

    @property
    def energy_balance(self) -> np.ndarray:
        """The balance W - D - (E - E[0]), (N,) [J]: zero up to the integration error."""
        return self.work - self.dissipated - (self.total - self.total[0])


# ------------------------------------------------------------------------------ validation


def _check_span(t_span: object) -> tuple[float, float]:
    arr = as_float_array(t_span, "t_span")
    if arr.shape != (2,) or not np.all(np.isfinite(arr)) or not arr[1] > arr[0]:
        raise ShapeError("t_span", "(t0, t1), two finite times [s] with t1 > t0",
                         arr.tolist() if arr.size <= 4 else arr.shape)
    return float(arr[0]), float(arr[1])


def _check_eval(t_eval: object, t0: float, t1: float) -> np.ndarray | None:
    if t_eval is None:
        return None
    arr = as_float_array(t_eval, "t_eval")
    if arr.ndim != 1 or arr.shape[0] == 0:
        raise ShapeError("t_eval", "a non-empty array of shape (N,)", arr.shape)
    if not np.all(np.isfinite(arr)):
        raise ShapeError("t_eval", "finite times", "NaN or inf",
                         row=int(np.argwhere(~np.isfinite(arr))[0][0]))
    bad = np.flatnonzero(~(np.diff(arr) > 0.0))
    if bad.size:
        k = int(bad[0]) + 1
        raise ShapeError("t_eval", "strictly increasing", f"t_eval[{k}] <= t_eval[{k - 1}]",
                         row=k)
    if arr[0] < t0 or arr[-1] > t1:
        raise ShapeError("t_eval", f"within t_span [{t0:g}, {t1:g}]",
                         f"[{arr[0]:g}, {arr[-1]:g}]")
    return arr


def _check_tolerance(value: object, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
            or not math.isfinite(value) or value <= 0.0:
        raise ShapeError(name, "a finite number > 0", value)
    return float(value)


# ------------------------------------------------------------------------------ the ODE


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
        q = self.chain.complete(qa, self.q_last)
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


# ------------------------------------------------------------------------------ public


def simulate(chain: ClosedChain, qa0: np.ndarray, dqa0: np.ndarray, t_span: tuple[float, float],
             forces: Forces, *, t_eval: np.ndarray | None = None, rtol: float = 1e-10,
             atol: float = 1e-12, method: str = "DOP853", friction: Friction | None = None,
             q_guess: np.ndarray | None = None,
             progress: Callable[[float], None] | None = None,
             dynamics: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray] | None = None
             ) -> SimulationResult:
    """Simulate the closed chain under actuator forces (eq. 33 integrated in time).

    Args:
        chain: the closed chain.
        qa0: initial actuated positions, (na,) [m or rad].
        dqa0: initial actuated velocities, (na,) [m/s or rad/s].
        t_span: (t0, t1), start and end times [s], t1 > t0.
        forces: ``forces(t, qa, dqa) -> tau_a`` (na,) [N or N m], the generalized force of each
            actuated joint; a function of its arguments only (it receives copies).
        t_eval: output times (M,), strictly increasing within t_span; default the integrator's
            own steps.
        rtol, atol: relative and absolute tolerances of the integrator (on qa [m or rad], dqa,
            and the work and dissipation [J]).
        method: a ``solve_ivp`` method (:data:`METHODS`); DOP853 (explicit Runge-Kutta of
            order 8) suits the tight default tolerances.
        friction: optional joint friction (as :func:`noc.forward_dynamics`).
        q_guess: full configuration (nq,) near the assembly mode wanted: Newton's method then
            starts from it and continues from each completed configuration. Without it, the
            chain's closed form (if it has one) or Newton from ``chain.q_reference``, continued
            the same way.
        progress: optional callback ``progress(t)`` with the time reached [s], called now and
            then (at most about a thousand times) and once at the end, e.g. for a progress bar.
        dynamics: optional ``dynamics(qa, dqa, tau_a) -> ddqa`` that replaces
            :func:`noc.forward_dynamics` of the chain inside the integration, for a robot with
            an exact compiled forward dynamics of the same chain (e.g.
            ``psp3_pin.fast.FastDynamics(...).forward``). The outputs are still completed and
            checked on the chain. Not combinable with ``friction``.

    Returns:
        the :class:`SimulationResult` at the output times.

    Raises:
        ShapeError: qa0, dqa0 or q_guess of the wrong shape or not finite, a bad t_span or
            t_eval, tolerances that are not positive, ``forces`` not callable, or ``forces``
            returning the wrong shape or NaN (the error names the time).
        InvalidChain: an unknown ``method``.
        ShapeError: ``dynamics`` returning something other than a real array of shape
            (na,) (the error names the time).
        SimulationError: the initial state cannot be completed (outside the workspace, at
            t0), or its dynamics cannot be evaluated (e.g. an overflow of a huge velocity,
            ``dynamics`` raising a noc error or returning NaN at t0); the motion leaves the
            workspace or meets a singularity (at ``.t``, with the original error as
            ``.cause``); the ``forces``, ``dynamics`` or ``progress`` callable raised (its
            error is the ``.cause``); or the integrator failed: it returned a non-finite
            state, its step size became non-finite, or :data:`MAX_FAILED_EVALUATIONS`
            consecutive evaluations failed.

    A trial stage that fails (outside the workspace, a singular inertia, or non-finite
    accelerations from ``dynamics``) is answered with NaN: the integrator rejects the step and
    shrinks it, so an occasional excursion of a trial stage does no harm. The integration is
    stopped at once when the initial state itself fails, and after
    :data:`MAX_FAILED_EVALUATIONS` failures in a row, so a simulation always ends.
    """
    from .chain import check_chain  # here, not at the top: keeps this change local

    check_chain(chain)
    na = chain.na
    qa0 = as_vector(qa0, na, "qa0")
    dqa0 = as_vector(dqa0, na, "dqa0")
    t0, t1 = _check_span(t_span)
    times = _check_eval(t_eval, t0, t1)
    rtol, atol = _check_tolerance(rtol, "rtol"), _check_tolerance(atol, "atol")
    if method not in METHODS:
        raise InvalidChain(f"method must be one of {', '.join(METHODS)}; got {method!r}")
    if not callable(forces):
        raise ShapeError("forces", "a callable (t, qa, dqa) -> tau_a", type(forces).__name__)
    if progress is not None and not callable(progress):
        raise ShapeError("progress", "a callable progress(t) or None", type(progress).__name__)
    if friction is not None and not isinstance(friction, Friction):
        raise ShapeError("friction", "a noc.Friction or None", type(friction).__name__)
    if dynamics is not None and not callable(dynamics):
        raise ShapeError("dynamics", "a callable (qa, dqa, tau_a) -> ddqa or None",
                         type(dynamics).__name__)
    if dynamics is not None and friction is not None:
        raise InvalidChain("dynamics replaces noc.forward_dynamics, which holds the friction "
                           "model: give friction or dynamics, not both")
    guess = None if q_guess is None else as_vector(q_guess, chain.nq, "q_guess")
    continuation = guess is not None or chain.completion is None

    try:
        q0 = chain.complete(qa0, guess)
    except NocError as exc:
        raise SimulationError(f"the initial state cannot be completed at t = {t0:.9g} s: {exc}",
                              t0, exc) from exc
    y0 = np.concatenate([qa0, dqa0, [0.0, 0.0]])
    system = _System(chain, forces, friction, q0, continuation, progress, t0, t1, dynamics, y0)
    try:
        sol = solve_ivp(system, (t0, t1), y0, method=method, t_eval=times, rtol=rtol,
                        atol=atol)
    except _Abort as stop:  # stopped from inside: the first evaluation, NaN steps, stuck
        raise SimulationError(stop.message, stop.t, stop.cause, stop.t_reached) \
            from stop.cause
    except NocError:  # the callables' errors, already naming the time
        raise
    except (ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
        # an implicit method (Radau, BDF) factorising a Jacobian that holds the NaN answer
        # of a failed stage
        err = _failed_run(system, f"{type(exc).__name__}: {exc}", None)
        raise err from (err.cause or exc)
    if sol.status != 0:
        err = _failed_run(system, str(sol.message), float(sol.t[-1]) if sol.t.size else t0)
        raise err from err.cause
    finite = np.all(np.isfinite(sol.y), axis=0)
    if not np.all(finite):  # a solver (LSODA) that accepted the NaN of a failed stage
        bad = int(np.flatnonzero(~finite)[0])
        err = _failed_run(system, f"a non-finite state at t = {float(sol.t[bad]):.9g} s",
                          float(sol.t[bad - 1]) if bad else t0, earliest=True)
        raise err from err.cause
    if progress is not None:
        progress(t1)
    return _outputs(system, sol)


def _outputs(system: _System, sol: object) -> SimulationResult:
    """Complete the state and evaluate forces, accelerations and energies at the outputs.

    Each output is one :class:`noc.State`, completed as the integration did (the closed
    form, or Newton from the nearest configuration of the integration, not polished if that
    already closes the loops); its accelerations come from the caller's ``dynamics`` when
    given (the path the integration used), else from the same state's eq. 33 (one crba and
    one rnea, no second completion); dq and the closure residual come from the same state.
    """
    from .state import State  # here, not at the top: keeps this change local

    chain, na = system.chain, system.na
    t = np.asarray(sol.t, dtype=float)
    y = np.asarray(sol.y, dtype=float).T
    n = t.shape[0]
    qa, dqa = y[:, :na].copy(), y[:, na:2 * na].copy()
    Q, V = np.empty((n, chain.nq)), np.empty((n, chain.nv))
    tau, ddqa = np.empty((n, na)), np.empty((n, na))
    kin, pot, res = np.empty(n), np.empty(n), np.empty(n)
    friction = None if system.friction is None else system.friction.coefficients(chain)
    for k in range(n):
        try:
            guess = system.guess_near(t[k]) if system.continuation else None
            s = State._complete(chain, qa[k], dqa[k], None, guess)
            tau[k] = system.tau(float(t[k]), qa[k], dqa[k])
            if system.dynamics is not None:
                ddqa[k] = as_vector(system.dynamics(qa[k].copy(), dqa[k].copy(), tau[k]), na,
                                    f"dynamics(t = {t[k]:.9g} s)")
            else:
                tau_f = None if friction is None else (
                    friction[0] * s.dq + friction[1] * np.sign(s.dq))
                ddqa[k] = s.forward_dynamics(tau[k], tau_f)
        except SimulationError:
            raise
        except NocError as exc:
            raise SimulationError(f"the output state at t = {t[k]:.9g} s cannot be completed: "
                                  f"{exc}", float(t[k]), exc) from exc
        Q[k], V[k] = s.q, s.dq
        kin[k], pot[k] = energy(chain, s.q, s.dq)
        res[k] = s.closure_residual
    return SimulationResult(
        t=t, qa=qa, dqa=dqa, ddqa=ddqa, q=Q, dq=V, tau_a=tau, kinetic=kin, potential=pot,
        total=kin + pot, work=y[:, 2 * na] - y[0, 2 * na],
        dissipated=y[:, 2 * na + 1] - y[0, 2 * na + 1],
        max_closure_residual=float(res.max()), nfev=int(system.nfev), status=int(sol.status),
        message=str(sol.message), chain=chain)
