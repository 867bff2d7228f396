"""noc.simulate always ends: failures at the first step, NaN and foreign errors of callables.

A right-hand side that answers NaN makes scipy reject the step and shrink it; if the very first
evaluation fails, the step size itself becomes NaN and scipy's step loop never ends. Every case
here runs under a hard deadline (SIGALRM, with faulthandler as a backstop that ends the process
if even the alarm cannot interrupt), so a regression fails instead of hanging the suite.
"""

import contextlib
import faulthandler
import math
import signal

import numpy as np
import pytest

import noc
from noc.simulate import MAX_FAILED_EVALUATIONS, METHODS, SimulationError, _Abort, _System, simulate
from psp3_pin import WorkspaceError

G = 9.81
DEADLINE = 30.0  # [s]: every case takes well under a second


class Hung(BaseException):
    """The deadline passed (a BaseException, so that no ``except Exception`` swallows it)."""


@contextlib.contextmanager
def deadline(seconds=DEADLINE):
    def on_alarm(signum, frame):
        raise Hung(f"still running after {seconds} s: the simulation hangs")

    previous = signal.signal(signal.SIGALRM, on_alarm)
    faulthandler.dump_traceback_later(seconds + 60.0, exit=True)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)
        faulthandler.cancel_dump_traceback_later()


@pytest.fixture(scope="module")
def chain(robot):
    return robot.chain("spherical")


HOLD = np.full(3, 8.175)  # gravity's share per leg [N]: the robot stays at home


class Counted:
    """A callable that counts its calls."""

    def __init__(self, f):
        self.f, self.calls = f, 0

    def __call__(self, *args):
        self.calls += 1
        return self.f(*args)


def hold(t, qa, dqa):
    return HOLD


def free_fall(chain):
    """The generic forward dynamics, as a ``dynamics=`` callable."""
    return lambda qa, dqa, tau: noc.forward_dynamics(chain, qa, dqa, tau)


def assert_names_time(err, t):
    assert type(err) is SimulationError
    assert err.t == t
    assert f"t = {t:.9g} s" in str(err)
    assert err.t_reached <= err.t


# ------------------------------------------------------------------ failing at the first step


def test_a_huge_initial_velocity_raises_at_t0(chain):
    forces = Counted(hold)
    with deadline(), pytest.raises(SimulationError) as info:
        simulate(chain, np.full(3, 0.5), np.array([1e200, 0.0, 0.0]), (0.0, 1.0), forces)
    assert_names_time(info.value, 0.0)
    assert type(info.value.cause) is noc.ShapeError  # the overflow of forward_dynamics
    assert "initial state" in str(info.value)
    assert forces.calls == 1


def test_a_huge_initial_velocity_raises_at_t0_with_the_compiled_dynamics(chain):
    from psp3_pin.fast import FastDynamics

    fast = FastDynamics()
    with deadline(120.0), pytest.raises(SimulationError) as info:  # may compile the kernels
        simulate(chain, np.full(3, 0.5), np.array([0.0, 1e200, 0.0]), (0.25, 1.0), hold,
                 dynamics=fast.forward)
    assert_names_time(info.value, 0.25)
    assert type(info.value.cause) is noc.ShapeError


@pytest.mark.parametrize("method", METHODS)
def test_dynamics_returning_nan_at_the_start_raises(chain, method):
    dynamics = Counted(lambda qa, dqa, tau: np.full(3, np.nan))
    with deadline(), pytest.raises(SimulationError) as info:
        simulate(chain, np.full(3, 0.5), np.zeros(3), (0.5, 1.0), hold, dynamics=dynamics,
                 method=method)
    assert_names_time(info.value, 0.5)
    assert type(info.value.cause) is noc.ShapeError
    assert info.value.cause.name == "dynamics(t = 0.5 s)"
    assert dynamics.calls == 1


@pytest.mark.parametrize("method", METHODS)
def test_dynamics_raising_a_noc_error_at_the_start_raises_with_that_cause(chain, method):
    error = WorkspaceError("a1 = 0.9 m is outside a_limits [0.2, 0.8] m")

    def dynamics(qa, dqa, tau):
        raise error

    with deadline(), pytest.raises(SimulationError) as info:
        simulate(chain, np.full(3, 0.5), np.zeros(3), (0.0, 1.0), hold, dynamics=dynamics,
                 method=method)
    assert_names_time(info.value, 0.0)
    assert info.value.cause is error
    assert str(error) in str(info.value)


def test_forces_returning_nan_inside_the_run_raise_a_shape_error_naming_the_time(chain):
    # forces are validated before the dynamics: NaN forces are the callable's fault, reported
    # at once as the ShapeError that simulate() documents (never answered with NaN, so no hang)
    forces = Counted(lambda t, qa, dqa: HOLD if t < 0.05 else np.full(3, np.nan))
    with deadline(), pytest.raises(noc.ShapeError) as info:
        simulate(chain, np.full(3, 0.5), np.array([0.01, 0.0, 0.0]), (0.0, 0.2), forces)
    assert type(info.value) is noc.ShapeError
    t = float(info.value.name.split("t = ")[1].split(" s")[0])
    assert 0.05 <= t <= 0.2
    assert forces.calls < 100


# ------------------------------------------------------------------ failing later in the run


@pytest.mark.parametrize("method", METHODS)
def test_dynamics_returning_nan_from_some_time_on_raises_naming_it(chain, method):
    # a free fall (exact: a = 0.5 - g t^2 / 2) whose dynamics gives NaN from t = 0.05 s on
    exact = free_fall(chain)
    dynamics = Counted(lambda qa, dqa, tau: exact(qa, dqa, tau) if qa[0] > 0.5 - G * 0.05**2 / 2
                       else np.full(3, np.nan))
    with deadline(), pytest.raises(SimulationError) as info:
        simulate(chain, np.full(3, 0.5), np.zeros(3), (0.0, 0.2), lambda t, qa, dqa: np.zeros(3),
                 dynamics=dynamics, method=method)
    err = info.value
    assert type(err) is SimulationError
    assert f"t = {err.t:.9g} s" in str(err) and str(err.cause) in str(err)
    assert dynamics.calls < 3 * MAX_FAILED_EVALUATIONS
    if method in ("DOP853", "RK45", "RK23"):  # explicit: the stages stay on the motion
        assert type(err.cause) is noc.ShapeError and err.cause.name.startswith("dynamics(t = ")
        assert 0.05 - 1e-9 <= err.t <= 0.2
    else:  # implicit methods' Newton iterates may also leave the workspace first
        assert type(err.cause) in (noc.ShapeError, WorkspaceError)
        assert 0.0 < err.t <= 0.2


def test_failures_in_a_row_are_bounded(chain):
    # every evaluation after the first fails: from t0 = 0 the step could shrink by 5x per
    # rejection down to 10 ulp(0) = 5e-323 s, about 5000 evaluations; stopped after the bound
    exact = free_fall(chain)
    dynamics = Counted(lambda qa, dqa, tau: exact(qa, dqa, tau) if dynamics.calls == 1
                       else np.full(3, np.nan))
    with deadline(), pytest.raises(SimulationError) as info:
        simulate(chain, np.full(3, 0.5), np.zeros(3), (0.0, 0.2), lambda t, qa, dqa: np.zeros(3),
                 dynamics=dynamics)
    assert type(info.value.cause) is noc.ShapeError
    assert f"{MAX_FAILED_EVALUATIONS} consecutive evaluations" in str(info.value)
    assert 2 <= dynamics.calls <= MAX_FAILED_EVALUATIONS + 1  # stages after a NaN one: y NaN
    assert 0.0 < info.value.t <= 0.2 and info.value.t_reached == 0.0


def test_a_non_finite_time_stops_the_integration(chain):
    # scipy's step loop with a NaN step size asks for f(NaN, y) forever: refused at once
    y0 = np.concatenate([np.full(3, 0.5), np.zeros(3), [0.0, 0.0]])
    system = _System(chain, hold, None, chain.complete(np.full(3, 0.5)), False, None, 0.0, 1.0,
                     None, y0)
    with pytest.raises(_Abort) as info:
        system(math.nan, y0)
    assert "non-finite" in str(info.value)
    assert system(0.0, y0)[3:6] == pytest.approx(np.zeros(3), abs=1e-12)  # at rest at home


def test_occasional_failed_trial_stages_are_rejected_and_the_run_is_exact(chain):
    # the documented behaviour kept: a few failed stages (an error, then NaN) shrink the step;
    # the free fall is still exact
    exact = free_fall(chain)

    def dynamics(qa, dqa, tau):
        dynamics.calls += 1
        if dynamics.calls == 3:
            raise WorkspaceError("a trial stage outside the workspace")
        if dynamics.calls == 4:
            return np.full(3, np.nan)
        return exact(qa, dqa, tau)

    dynamics.calls = 0
    t = np.linspace(0.0, 0.2, 11)
    with deadline():
        res = simulate(chain, np.full(3, 0.5), np.zeros(3), (0.0, 0.2),
                       lambda t, qa, dqa: np.zeros(3), t_eval=t, dynamics=dynamics)
    assert res.status == 0 and dynamics.calls > 4
    drop = 0.5 * G * t**2
    assert np.abs(res.qa - (0.5 - drop)[:, None]).max() <= 1e-9 * 0.5


# ------------------------------------------------------------------ callables of the wrong kind


@pytest.mark.parametrize("bad, got", [(np.zeros(2), "(2,)"), (np.zeros((3, 3)), "(3, 3)"),
                                      (object(), "object"), ("abc", "str"),
                                      ([0.0, [1.0, 2.0], 0.0], "list"),
                                      (np.zeros(3, dtype=complex), "ndarray")])
def test_dynamics_of_the_wrong_shape_or_type_raise_a_shape_error(chain, bad, got):
    with deadline(), pytest.raises(noc.ShapeError) as info:
        simulate(chain, np.full(3, 0.5), np.zeros(3), (0.25, 1.0), hold,
                 dynamics=lambda qa, dqa, tau: bad)
    err = info.value
    assert type(err) is noc.ShapeError
    assert err.name == "dynamics(t = 0.25 s)"
    assert "(3,)" in err.expected
    assert str(err.got) == got


def test_dynamics_of_the_wrong_shape_later_names_that_time(chain):
    exact = free_fall(chain)

    def dynamics(qa, dqa, tau):
        return exact(qa, dqa, tau) if qa[0] > 0.5 - G * 0.05**2 / 2 else np.zeros(2)

    with deadline(), pytest.raises(noc.ShapeError) as info:
        simulate(chain, np.full(3, 0.5), np.zeros(3), (0.0, 0.2),
                 lambda t, qa, dqa: np.zeros(3), dynamics=dynamics)
    assert type(info.value) is noc.ShapeError
    t = float(info.value.name.split("t = ")[1].split(" s")[0])
    assert 0.05 - 1e-9 <= t <= 0.2


@pytest.mark.parametrize("error", [ValueError("bad input"), ZeroDivisionError("division by zero"),
                                   KeyError("a1")])
def test_foreign_errors_of_the_dynamics_become_simulation_errors(chain, error):
    def dynamics(qa, dqa, tau):
        raise error

    with deadline(), pytest.raises(SimulationError) as info:
        simulate(chain, np.full(3, 0.5), np.zeros(3), (0.0, 1.0), hold, dynamics=dynamics)
    assert_names_time(info.value, 0.0)
    assert info.value.cause is error
    assert f"dynamics callable failed at t = 0 s: {type(error).__name__}" in str(info.value)


def test_foreign_errors_of_the_forces_become_simulation_errors(chain):
    def forces(t, qa, dqa):
        if t > 0.1:
            return 1.0 / 0.0
        return HOLD

    with deadline(), pytest.raises(SimulationError) as info:
        simulate(chain, np.full(3, 0.5), np.zeros(3), (0.0, 0.3), forces)
    err = info.value
    assert type(err.cause) is ZeroDivisionError
    assert 0.1 < err.t <= 0.3 and f"forces callable failed at t = {err.t:.9g} s" in str(err)


def test_foreign_errors_of_the_progress_callback_become_simulation_errors(chain):
    def progress(t):
        if t > 0.0:
            raise RuntimeError("the progress bar is gone")

    with deadline(), pytest.raises(SimulationError) as info:
        simulate(chain, np.full(3, 0.5), np.array([0.01, 0.0, 0.0]), (0.0, 0.3), hold,
                 progress=progress)
    assert type(info.value.cause) is RuntimeError
    assert "progress callback failed" in str(info.value)


def test_the_dynamics_receives_copies(chain):
    exact = free_fall(chain)

    def dynamics(qa, dqa, tau):
        out = exact(qa, dqa, tau)
        tau[:] = 1e3  # must not change the work integrated by the simulation
        return out

    t = np.linspace(0.0, 0.1, 3)
    with deadline():
        res = simulate(chain, np.full(3, 0.5), np.zeros(3), (0.0, 0.1),
                       lambda t, qa, dqa: np.zeros(3), t_eval=t, dynamics=dynamics)
    assert np.all(res.work == 0.0)
