"""psp3_pin.optimisation: least-force point-to-point motions with exact gradients.

Measured (seed robot, tilts -10/5 deg to 12/-8 deg, heave 0.45 -> 0.55 m, 0.25 s, 61 samples,
6 bumps per joint): the gradients equal central differences to about 4e-9 relative (cost) and
7e-10 (constraints); the energy objective saves 8.9 % unconstrained and 5.9 % with
|F| <= 15 N and |da| <= 0.9 m/s (both active), the peak objective 28.4 % and 26.7 %.
"""

import math

import numpy as np
import pytest

import noc
from psp3_pin import InvalidParameter, Psp3, Psp3Params, WorkspaceError
from psp3_pin.optimisation import (
    REJECTED,
    MotionProblem,
    SplineMotion,
    actuators_at,
    bumps,
    optimise,
)

PARAMS = Psp3Params()
START = actuators_at(PARAMS, 0.45, math.radians(-10), math.radians(5))
GOAL = actuators_at(PARAMS, 0.55, math.radians(12), math.radians(-8))
T = 0.25


def fd_gradient(f, x, h=1e-7):
    e = np.eye(x.size)
    return np.array([(f(x + h * e[i]) - f(x - h * e[i])) / (2 * h) for i in range(x.size)]).T


def test_the_bumps_keep_the_boundary_conditions_and_their_derivatives_are_exact():
    t = np.linspace(0.0, T, 41)
    b, db, ddb = bumps(5, T, t)
    assert np.all(b[[0, -1]] == 0) and np.all(db[[0, -1]] == 0) and np.all(ddb[[0, -1]] == 0)
    assert b[20, 0] == pytest.approx(1.0, rel=1e-14)
    h = 1e-6
    for k in (3, 17, 33):
        p, m = bumps(5, T, t[k:k + 1] + h), bumps(5, T, t[k:k + 1] - h)
        assert np.abs((p[0] - m[0]) / (2 * h) - db[k]).max() < 1e-7 * np.abs(db).max()
        assert np.abs((p[1] - m[1]) / (2 * h) - ddb[k]).max() < 1e-7 * np.abs(ddb).max()
    # near the ends the values, slopes and curvatures vanish as s^3, s^2, s
    near = bumps(5, T, np.array([1e-6 * T]))
    assert np.abs(near[0]).max() < 1e-14 and np.abs(near[2]).max() < 1e-2
    motion = SplineMotion(START, GOAL, T, np.full((3, 5), 0.01))
    tr = motion.evaluate(np.array([-1.0, 0.0, T, T + 1.0]))
    assert np.abs(tr.a[:2] - START).max() == 0 and np.abs(tr.a[2:] - GOAL).max() < 1e-15
    assert np.abs(tr.da).max() == 0 and np.abs(tr.dda).max() == 0


@pytest.mark.parametrize("objective", ["energy", "peak"])
def test_gradients_equal_finite_differences(objective):
    problem = MotionProblem(START, GOAL, T, objective=objective, basis=4, samples=31,
                            force_limit=15.0)
    rng = np.random.default_rng(5)
    x = problem.x0() + np.r_[rng.normal(0, 0.004, 12), [0.05] * (objective == "peak")]
    g = problem.cost_gradient(x)
    ref = fd_gradient(problem.cost, x)
    assert np.abs(g - ref).max() / np.abs(ref).max() < 1e-6
    jac = problem.constraints_jacobian(x)
    ref = fd_gradient(problem.constraints, x)
    assert jac.shape == ref.shape == (problem.constraint_groups().size, problem.size)
    assert np.abs(jac - ref).max() / np.abs(ref).max() < 1e-6
    # a planted fault: the gradient without the velocity terms of the forces fails the check
    if objective == "energy":
        saved = problem.dB
        problem.dB = 0.0 * saved
        problem._cache = None
        bad = problem.cost_gradient(x)
        problem.dB = saved
        problem._cache = None
        assert np.abs(bad - fd_gradient(problem.cost, x)).max() / np.abs(ref).max() > 1e-6


@pytest.mark.parametrize("objective, limits, active", [
    ("energy", {}, ()),
    ("energy", {"force_limit": 15.0, "velocity_limit": 0.9}, ("velocity_limit", "force_limit")),
    ("peak", {}, ()),
    ("peak", {"velocity_limit": 0.9}, ("velocity_limit",)),
])
def test_the_optimum_is_feasible_better_and_its_forces_are_the_noc_forces(objective, limits,
                                                                          active):
    res = optimise(START, GOAL, T, objective=objective, **limits)
    assert res.success, res.message
    assert res.active == active
    assert res.cost < res.baseline_cost and res.saving > 5.0
    # the constraints hold at the samples; between them (8 x finer) by a small overshoot
    assert all(v == 0.0 for v in res.violation(1).values()), res.violation(1)
    fine = res.violation(8)
    assert fine["workspace"] == 0 and fine["a_limits"] == 0 and fine["b_limits"] == 0
    assert fine["velocity_limit"] < 1e-3 and fine["force_limit"] < 0.05
    g = res.problem.constraints(np.r_[res.motion.coefficients.ravel(),
                                      [res.cost / res.baseline_cost] * (objective == "peak")])
    assert g.min() > -1e-9
    # the forces of the returned trajectory are the generic NOC forces
    tr = res.motion.evaluate(res.t)
    ref = noc.inverse_dynamics(Psp3().chain(), tr.a, tr.da, tr.dda)
    assert np.abs(res.tau - ref).max() / np.abs(ref).max() < 1e-10
    base = res.problem.baseline.evaluate(res.t)
    ref = noc.inverse_dynamics(Psp3().chain(), base.a, base.da, base.dda)
    assert np.abs(res.tau_baseline - ref).max() / np.abs(ref).max() < 1e-10
    # the reported cost is the objective of the returned forces
    if objective == "energy":
        assert res.cost == pytest.approx(float(res.problem.weights @ (res.tau**2).sum(1)),
                                         rel=1e-14)
    else:
        assert res.cost == np.abs(res.tau).max()
    assert tr.a[0] == pytest.approx(START, abs=1e-15) and tr.a[-1] == pytest.approx(GOAL,
                                                                                    abs=1e-15)
    assert "saving" in res.summary()


def test_a_trial_point_outside_the_workspace_is_rejected():
    problem = MotionProblem(START, GOAL, T, basis=3, samples=21)
    x = problem.x0()
    x[0] = 40.0  # a1 far beyond its limits in mid-motion
    assert problem.cost(x) == REJECTED
    assert np.all(problem.constraints(x) == -1.0)
    assert np.all(problem.cost_gradient(x) == 0.0)


@pytest.mark.parametrize("kwargs, error", [
    ({"objective": "time"}, InvalidParameter),
    ({"basis": 0}, InvalidParameter),
    ({"basis": 17}, InvalidParameter),
    ({"samples": 60}, InvalidParameter),
    ({"samples": 3}, InvalidParameter),
    ({"force_limit": -1.0}, InvalidParameter),
    ({"velocity_limit": math.nan}, InvalidParameter),
    ({"margin": 0.5}, InvalidParameter),
    ({"maxiter": 0}, InvalidParameter),
    ({"tol": 2.0}, InvalidParameter),
    ({"duration": 0.0}, InvalidParameter),
    ({"goal": (0.5, 1.5, -0.5)}, WorkspaceError),
    ({"start": (0.5, 0.5)}, InvalidParameter),
])
def test_bad_input_is_refused(kwargs, error):
    args = {"start": START, "goal": GOAL, "duration": T} | kwargs
    with pytest.raises(error):
        optimise(args.pop("start"), args.pop("goal"), args.pop("duration"), **args)
