"""Property-based tests: the mechanism's identities over random valid states and robots, and
only documented errors (never NaN, never another exception) for random invalid input."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import noc
from psp3_pin import InvalidParameter, Psp3, Psp3Params, ShapeError, WorkspaceError
from psp3_pin.kinematics import rates_from_actuated

SETTINGS = settings(max_examples=25, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])
SEED_ROBOT = Psp3()
G_NORM = 9.81


@st.composite
def task_states(draw, tilt_deg=20.0):
    z = draw(st.floats(0.44, 0.56))
    theta = math.radians(draw(st.floats(-tilt_deg, tilt_deg)))
    phi = math.radians(draw(st.floats(-tilt_deg, tilt_deg)))
    da = np.array(draw(st.lists(st.floats(-0.3, 0.3), min_size=3, max_size=3)))
    dda = np.array(draw(st.lists(st.floats(-10.0, 10.0), min_size=3, max_size=3)))
    return z, theta, phi, da, dda


@st.composite
def robots(draw):
    radii = tuple(draw(st.floats(0.15, 0.22)) for _ in range(3))
    rail = tuple(k * 2 * math.pi / 3 + math.radians(draw(st.floats(-12, 12))) for k in range(3))
    arms = tuple(k * 2 * math.pi / 3 + math.radians(draw(st.floats(-8, 8))) for k in range(3))
    moments = sorted(draw(st.floats(1e-3, 1e-2)) for _ in range(2))
    i3 = draw(st.floats(moments[1], moments[0] + moments[1]))
    angle = draw(st.floats(-math.pi, math.pi))
    c, s = math.cos(angle), math.sin(angle)
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]]) @ np.array(
        [[1, 0, 0], [0, math.cos(0.3), -math.sin(0.3)], [0, math.sin(0.3), math.cos(0.3)]])
    inertia = R @ np.diag([moments[0], moments[1], i3]) @ R.T
    params = Psp3Params(rail_radii=radii, rail_angles=rail, arm_angles=arms,
                        slider_mass=draw(st.floats(0.1, 2.0)),
                        platform_mass=draw(st.floats(0.2, 3.0)),
                        platform_inertia=tuple(map(tuple, inertia)))
    return Psp3(params)


def rel(a, b):
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1.0))


def check_identities(robot, z, theta, phi, da, dda):
    a = robot.inverse_kinematics(z, theta, phi).a
    p = robot.params
    taus = {cut: noc.inverse_dynamics(robot.chain(cut), a, da, dda)
            for cut in ("spherical", "platform")}
    tau = taus["spherical"]
    assert np.all(np.isfinite(tau))
    assert rel(taus["platform"], tau) < 1e-9
    assert rel(noc.inverse_dynamics(robot.chain(), a, da, dda, method="noc"), tau) < 1e-9
    zdd = rates_from_actuated(p, robot.direct_kinematics(a), da, dda).acceleration[2]
    g = -p.gravity[2]
    vertical = (3 * p.slider_mass + p.platform_mass) * g + p.slider_mass * dda.sum() \
        + p.platform_mass * zdd
    assert abs(tau.sum() - vertical) < 1e-9 * max(1.0, abs(vertical))
    assert rel(noc.forward_dynamics(robot.chain(), a, da, tau), dda) < 1e-9
    assert noc.check_constraint_dynamics(robot.chain(), a, da, dda).ok(1e-9)


@SETTINGS
@given(task_states())
def test_identities_on_the_seed_robot(state):
    check_identities(SEED_ROBOT, *state)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(robots(), task_states(tilt_deg=12.0))
def test_identities_on_random_non_symmetric_robots(robot, state):
    z, theta, phi, da, dda = state
    z = z - 0.5 + robot.home.position[2]
    check_identities(robot, z, theta, phi, da, dda)


@SETTINGS
@given(task_states())
def test_kinematics_round_trips(state):
    z, theta, phi, _, _ = state
    pose = SEED_ROBOT.inverse_kinematics(z, theta, phi)
    back = SEED_ROBOT.direct_kinematics(pose.a)
    assert np.abs(back.position - pose.position).max() < 1e-12
    assert np.abs(back.angles - pose.angles).max() < 1e-12
    assert SEED_ROBOT.closure_residual(SEED_ROBOT.configuration(pose.a)) < 1e-12


# ------------------------------------------------------------------------ fuzzing bad input

DOCUMENTED = (ShapeError, WorkspaceError, InvalidParameter, noc.SingularConfiguration,
              noc.NotConverged)

bad_arrays = st.one_of(
    hnp.arrays(np.float64, st.sampled_from([(3,), (2, 3), (1, 3)]),
               elements=st.floats(allow_nan=True, allow_infinity=True, width=64)),
    hnp.arrays(np.float64, st.sampled_from([(0,), (2,), (4,), (3, 2), (0, 3), (2, 2, 3)]),
               elements=st.floats(-1, 1)),
    st.just("0.5, 0.5, 0.5"), st.just([0.5, "x", 0.5]), st.just(None), st.just([[0.5], [0.5]]),
    hnp.arrays(np.float64, (3,), elements=st.floats(-5, 5)),
)


@settings(max_examples=150, deadline=None)
@given(bad_arrays)
def test_random_actuator_input_gives_an_answer_or_a_documented_error(a):
    try:
        pose = SEED_ROBOT.direct_kinematics(a)
    except DOCUMENTED:
        return
    assert np.all(np.isfinite(pose.position)) and np.all(np.isfinite(pose.rotation))
    assert SEED_ROBOT.closure_residual(SEED_ROBOT.configuration(pose.a)).max() < 1e-12


def _each_path():
    """Each path in turn, NOC_KERNEL set (and restored after): Python's, and the kernel's
    where it is built."""
    import os

    from noc.compiled import loader

    paths = ("python",) if loader._load()[0] is None else ("python", "compiled")
    kept = os.environ.get("NOC_KERNEL")
    try:
        for path in paths:
            os.environ["NOC_KERNEL"] = path
            loader.reset_path()
            yield path
    finally:
        if kept is None:
            os.environ.pop("NOC_KERNEL", None)
        else:
            os.environ["NOC_KERNEL"] = kept
        loader.reset_path()


@settings(max_examples=100, deadline=None)
@given(bad_arrays, bad_arrays)
def test_random_dynamics_input_gives_an_answer_or_a_documented_error(da, dda):
    """On each path apart, not in the suite's compare mode: its 1e-10 of the result is no
    promise where the result is the small difference of far larger terms, as at the
    velocities of 1e12 m/s drawn here (the two paths' rounding then differ by more)."""
    a = np.array([0.5, 0.51, 0.49])
    for path in _each_path():
        try:
            tau = noc.inverse_dynamics(SEED_ROBOT.chain(), a, da, dda)
        except DOCUMENTED:
            continue
        assert np.all(np.isfinite(tau)), path


def test_huge_velocities_are_computed_by_each_path():
    """The example that showed the compare mode's limit: a pure translation of the platform
    at 2.2e12 m/s (no velocity term in exact arithmetic). Each path gives the forces at rest
    to 1e-9 of them (the kernel to rounding, the Python path about 1e-10 off), further apart
    than the compare mode's 1e-10 of the result."""
    a, still = np.array([0.5, 0.51, 0.49]), np.zeros(3)
    fast = np.full(3, 2.19848536e12)
    for path in _each_path():
        at_rest = noc.inverse_dynamics(SEED_ROBOT.chain(), a, still, still)
        moving = noc.inverse_dynamics(SEED_ROBOT.chain(), a, fast, still)
        assert np.abs(moving - at_rest).max() <= 1e-9 * np.abs(at_rest).max(), path


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(["slider_mass", "platform_mass", "rail_radii", "angle_limit",
                        "platform_inertia", "rail_angles", "a_limits", "gravity"]),
       st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=3),
                 st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=4),
                 st.none()))
def test_random_parameters_are_valid_or_refused_with_invalid_parameter(name, value):
    try:
        params = Psp3Params(**{name: value})
    except InvalidParameter:
        return
    # accepted: it must then make a working robot (or refuse its home pose explicitly)
    try:
        robot = Psp3(params)
    except InvalidParameter:
        return
    tau = noc.inverse_dynamics(robot.chain(), robot.params.home_a, np.zeros(3), np.zeros(3))
    assert np.all(np.isfinite(tau))


def test_a_bad_row_in_a_batch_is_named():
    a = np.full((5, 3), 0.5)
    a[3, 1] = np.inf
    with pytest.raises(ShapeError) as info:
        noc.inverse_dynamics(SEED_ROBOT.chain(), a, np.zeros((5, 3)), np.zeros((5, 3)))
    assert info.value.row == 3
    a[3, 1] = 0.95  # outside the actuator limits
    with pytest.raises(WorkspaceError) as info:
        noc.inverse_dynamics(SEED_ROBOT.chain(), a, np.zeros((5, 3)), np.zeros((5, 3)))
    assert info.value.sample == 3
    assert "sample 3" in str(info.value)
