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
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from ._ode import MAX_FAILED_EVALUATIONS, Forces, _Abort, _failed_run, _System  # noqa: F401
from .dynamics.friction import Friction
from .errors import InvalidChain, NocError, ShapeError, SimulationError, shown
from .model.chain import ClosedChain, check_chain
from .sample.state import State
from .validation import as_float_array, as_vector
from .verify import energy

__all__ = ["MAX_FAILED_EVALUATIONS", "METHODS", "Forces", "SimulationError", "SimulationResult",
           "simulate"]

#: Integration methods of :func:`scipy.integrate.solve_ivp` that :func:`simulate` accepts.
METHODS = ("DOP853", "RK45", "RK23", "Radau", "BDF", "LSODA")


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
        friction: optional joint friction (as :func:`noc.forward_dynamics`). With Coulomb
            friction, give it a ``coulomb_velocity`` (:class:`noc.Friction`): the exact
            sign(dq) is discontinuous at each velocity reversal, where the integrator crawls.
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
    check_chain(chain)
    na = chain.na
    qa0 = as_vector(qa0, na, "qa0")
    dqa0 = as_vector(dqa0, na, "dqa0")
    t0, t1 = _check_span(t_span)
    times = _check_eval(t_eval, t0, t1)
    rtol, atol = _check_tolerance(rtol, "rtol"), _check_tolerance(atol, "atol")
    if method not in METHODS:
        raise InvalidChain(f"method must be one of {', '.join(METHODS)}; got {shown(method)}")
    if not callable(forces):
        raise ShapeError("forces", "a callable (t, qa, dqa) -> tau_a", type(forces).__name__)
    if progress is not None and not callable(progress):
        raise ShapeError("progress", "a callable progress(t) or None", type(progress).__name__)
    if friction is not None and not isinstance(friction, Friction):
        raise ShapeError("friction", "a noc.Friction or None", type(friction).__name__)
    if dynamics is not None and not callable(dynamics):
        raise ShapeError("dynamics", "a callable (qa, dqa, tau_a) -> ddqa or None",
                         type(dynamics).__name__)
    if friction is not None and friction.coulomb_velocity == 0.0 and any(
            v > 0 for v in friction.coulomb.values()):
        raise ShapeError("friction", "a noc.Friction with coulomb_velocity > 0 when it has "
                         "Coulomb friction, e.g. coulomb_velocity=1e-4 [m/s or rad/s] for "
                         "c_c tanh(dq / v_c): the exact sign(dq) is discontinuous at every "
                         "velocity reversal, where the integrator stalls", "coulomb_velocity=0")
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
    chain, na = system.chain, system.na
    t = np.asarray(sol.t, dtype=float)
    y = np.asarray(sol.y, dtype=float).T
    n = t.shape[0]
    qa, dqa = y[:, :na].copy(), y[:, na:2 * na].copy()
    Q, V = np.empty((n, chain.nq)), np.empty((n, chain.nv))
    tau, ddqa = np.empty((n, na)), np.empty((n, na))
    kin, pot, res = np.empty(n), np.empty(n), np.empty(n)
    friction = None if system.friction is None else system.friction.law(chain)
    for k in range(n):
        try:
            near = system.guess_near(t[k]) if system.continuation else None
            s = State._complete(chain, qa[k], dqa[k], None, None, near)
            tau[k] = system.tau(float(t[k]), qa[k], dqa[k])
            if system.dynamics is not None:
                ddqa[k] = as_vector(system.dynamics(qa[k].copy(), dqa[k].copy(), tau[k]), na,
                                    f"dynamics(t = {t[k]:.9g} s)")
            else:
                tau_f = None if friction is None else friction(s.dq)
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
