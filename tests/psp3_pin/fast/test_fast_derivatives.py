"""FastDynamics.inverse_derivatives: the exact derivatives of the compiled inverse dynamics.

Checked against central finite differences of :meth:`FastDynamics.inverse` (Richardson
extrapolated), and the inertia against ``noc.joint_space_model``. Measured on both robots,
along the aggressive motion and at random states: the largest relative difference to the
differences is at most 1.4e-11 (a, da) and 1.4e-12 (dda); to the joint-space inertia 3.2e-16.
"""

import numpy as np
import pytest
from common import NONSYM, rel

import noc
from psp3_pin import Psp3, ShapeError, WorkspaceError
from psp3_pin.fast import FastDynamics
from psp3_pin.fast import layout as L
from psp3_pin.trajectories import aggressive

FD_TOL = 1e-7  # the brief's bound; measured at most 1.4e-11
STEPS = (1e-4, 1e-3, 1e-2)  # [m], [m/s], [m/s^2]


@pytest.fixture(scope="module", params=["seed", "nonsym"])
def robot(request):
    return Psp3() if request.param == "seed" else Psp3(NONSYM)


@pytest.fixture(scope="module")
def fast(robot):
    return FastDynamics(robot)


def finite_differences(fast, a, da, dda):
    """Central differences of fast.inverse in a, da, dda, Richardson-extrapolated (O(h^4))."""
    out = []
    for m, h in enumerate(STEPS):
        jac = np.empty((3, 3))
        for j in range(3):
            def diff(step, j=j, m=m):
                x = [np.array(a, float), np.array(da, float), np.array(dda, float)]
                y = [v.copy() for v in x]
                x[m][j] += step
                y[m][j] -= step
                return (fast.inverse(*x) - fast.inverse(*y)) / (2 * step)
            jac[:, j] = (4 * diff(h / 2) - diff(h)) / 3
        out.append(jac)
    return out


def fd_error(fast, a, da, dda, derivatives=None):
    """Largest difference of each derivative to the finite differences, relative to the
    largest reference entry (at least 1: dtau/dda vanishes at rest)."""
    got = derivatives if derivatives is not None else fast.inverse_derivatives(a, da, dda)
    ref = finite_differences(fast, a, da, dda)
    return [rel(g, r) for g, r in zip(got, ref, strict=True)]


def random_states(robot, n, seed):
    rng = np.random.default_rng(seed)
    pts = robot.params.home_a + rng.uniform(-0.06, 0.06, (4 * n, 3))
    ok = []
    for a in pts:
        try:
            robot.direct_kinematics(a)
        except WorkspaceError:
            continue
        ok.append(a)
    a = np.array(ok[:n])
    return a, rng.normal(0, 0.5, a.shape), rng.normal(0, 10.0, a.shape)


def test_equal_finite_differences_along_the_aggressive_motion(robot, fast):
    traj = aggressive(robot.params).sample(25)
    worst = np.zeros(3)
    for k in range(len(traj.t)):
        worst = np.maximum(worst, fd_error(fast, traj.a[k], traj.da[k], traj.dda[k]))
    assert worst.max() < FD_TOL, worst


def test_equal_finite_differences_at_random_states(robot, fast):
    a, da, dda = random_states(robot, 20, seed=7)
    assert len(a) == 20
    for k in range(len(a)):
        assert max(fd_error(fast, a[k], da[k], dda[k])) < FD_TOL, k


def test_inertia_equals_the_joint_space_model(robot, fast):
    chain = robot.chain()
    traj = aggressive(robot.params).sample(9)
    _, _, inertia = fast.inverse_derivatives(traj.a, traj.da, traj.dda)
    for k in range(len(traj.t)):
        ref = noc.joint_space_model(chain, traj.a[k], traj.da[k]).I
        assert np.abs(inertia[k] - ref).max() / np.abs(ref).max() < 1e-12
    assert np.abs(inertia - inertia.transpose(0, 2, 1)).max() < 1e-15


def test_batches_equal_single_samples(fast, robot):
    traj = aggressive(robot.params).sample(13)
    batch = fast.inverse_derivatives(traj.a, traj.da, traj.dda)
    assert all(b.shape == (13, 3, 3) for b in batch)
    for k in (0, 5, 12):
        one = fast.inverse_derivatives(np.ascontiguousarray(traj.a[k]), traj.da[k].copy(),
                                       traj.dda[k].copy())
        listed = fast.inverse_derivatives(list(traj.a[k]), list(traj.da[k]), list(traj.dda[k]))
        for b, o, s in zip(batch, one, listed, strict=True):
            assert o.shape == (3, 3) and s.shape == (3, 3)
            assert np.abs(b[k] - o).max() == 0.0 and np.abs(s - o).max() == 0.0
    # the forces are untouched: the derivatives share the work buffer
    tau = fast.inverse(traj.a, traj.da, traj.dda)
    fast.inverse_derivatives(traj.a, traj.da, traj.dda)
    assert np.abs(fast.inverse(traj.a, traj.da, traj.dda) - tau).max() == 0.0


def test_a_planted_fault_fails_the_check():
    fast = FastDynamics()
    traj = aggressive().sample(7)
    a, da, dda = traj.a[3], traj.da[3], traj.dda[3]
    good = fast.inverse_derivatives(a, da, dda)
    assert max(fd_error(fast, a, da, dda, good)) < FD_TOL
    for m in range(3):  # one entry wrong by 1e-6 of the largest
        bad = [g.copy() for g in good]
        bad[m][1, 2] += 1e-6 * np.abs(bad[m]).max()
        assert fd_error(fast, a, da, dda, bad)[m] > FD_TOL
    # a wrong platform inertia in the derivative kernel's parameters: every derivative breaks
    faulty = FastDynamics()
    faulty.inverse_derivatives(a, da, dda)
    kernels, pars, *rest = faulty._d
    pars = pars.copy()
    pars[:, L.IP0:L.IP0 + 9] *= 1.001
    faulty._d = (kernels, pars, *rest)
    assert min(fd_error(faulty, a, da, dda)) > FD_TOL


def _error(call):
    try:
        call()
    except Exception as exc:  # noqa: BLE001 - compared below
        return type(exc), str(exc)
    return None


@pytest.mark.parametrize("a, da, dda", [
    (np.full(3, 0.5), np.array([0.0, np.nan, 0.0]), np.zeros(3)),
    (np.full(3, 0.5), np.zeros(3), np.array([np.inf, 0.0, 0.0])),
    ([[0.5] * 3, [0.5] * 3], [[0, 0, 0], [1e200, 0, 0]], np.zeros((2, 3))),
    (np.full(4, 0.5), np.zeros(4), np.zeros(4)),
    (np.full((2, 3), 0.5), np.zeros((3, 3)), np.zeros((2, 3))),
    (np.array([0.5, 1.5, -0.5]), np.zeros(3), np.zeros(3)),
    (np.array([[0.5] * 3, [0.3, 0.7, 0.3]]), np.zeros((2, 3)), np.zeros((2, 3))),
    ("x", np.zeros(3), np.zeros(3)),
    (np.full(3, 0.5), None, np.zeros(3)),
])
def test_bad_input_gives_the_errors_of_inverse(a, da, dda):
    fast = FastDynamics()
    expected = _error(lambda: fast.inverse(a, da, dda))
    assert expected is not None and issubclass(expected[0], (ShapeError, WorkspaceError))
    assert _error(lambda: fast.inverse_derivatives(a, da, dda)) == expected
