"""noc.inverse_dynamics_derivatives and noc.forward_dynamics_derivatives (issue 16).

Every derivative is checked against central differences taken through the closed chain (q
completed at qa +- h, dqa and ddqa held), on the three cuts of the 3-PSP, the four-bar, the
five-bar and the Delta of ``robots/`` and the floating rod; d tau / d ddqa against the
joint-space inertia; the forward derivatives against the implicit-function identity; and
planted faults (a missing term, a perturbed derivative) must fail the finite-difference check.
"""

from pathlib import Path

import floatingrod
import fourbar
import numpy as np
import pytest

import noc
from noc import derivatives
from psp3_pin import Psp3
from psp3_pin.trajectories import aggressive

ROBOTS = Path(__file__).resolve().parents[2] / "robots"
FD_TOL = 1e-7  # central differences through the closed chain, relative
H_QA = 1e-5  # truncation error about 2e-9 relative on these chains
H_RATE = 1e-4  # tau is quadratic in dqa and linear in ddqa: exact up to rounding


def _chain_cases():
    traj = aggressive().sample(201)
    robot = Psp3()
    for cut in ("spherical", "platform", "floating"):
        for k in (37, 120):
            yield (f"{cut}-{k}", lambda cut=cut: robot.chain(cut), traj.a[k], traj.da[k],
                   traj.dda[k], False)
    yield ("fourbar", lambda: noc.ClosedChain(fourbar.model(),
                                              noc.find_closures(fourbar.model()), ["crank"]),
           np.array([0.3]), np.array([2.0]), np.array([-3.0]), "fourbar")
    rng = np.random.default_rng(16)
    for name in ("fivebar", "delta"):
        folder = ROBOTS / name
        na = 2 if name == "fivebar" else 3
        yield (name, lambda folder=folder, name=name: noc.chain_from_urdf(
            folder / f"{name}.urdf", closures=folder / f"{name}.yaml"),
            0.2 * rng.standard_normal(na), 3.0 * rng.standard_normal(na),
            30.0 * rng.standard_normal(na), "reference")

    def rod():
        m = floatingrod.model()
        return noc.ClosedChain(m, noc.find_closures(m), floatingrod.ACTUATED,
                               q_reference=floatingrod.closed_form(m, np.array([0.4, 0.6])))
    yield ("floating rod", rod, np.array([0.41, 0.59]), np.array([0.7, -1.1]),
           np.array([-3.0, 5.0]), False)


CASES = list(_chain_cases())


@pytest.fixture(scope="module", params=CASES, ids=[c[0] for c in CASES])
def case(request):
    name, make, qa, dqa, ddqa, guess_kind = request.param
    chain = make()
    guess = None
    if guess_kind == "fourbar":
        guess = chain.complete(qa, fourbar.guess(float(qa[0])))
    elif guess_kind == "reference":
        guess = chain.complete(qa, chain.q_reference)
    return chain, qa, dqa, ddqa, guess


def central(f, x, h):
    """Central differences of f at x, (m, n): column j is d f / d x[j]."""
    cols = []
    for j in range(len(x)):
        e = np.zeros(len(x))
        e[j] = h
        cols.append((f(x + e) - f(x - e)) / (2.0 * h))
    return np.array(cols).T


def rel(a, b):
    return float(np.abs(np.asarray(a) - np.asarray(b)).max() / np.abs(b).max())


def fd_inverse(chain, qa, dqa, ddqa, guess):
    """The three derivatives of noc.inverse_dynamics by central differences."""
    def tau(a, v, w):
        return noc.inverse_dynamics(chain, a, v, w, q_guess=guess)
    return (central(lambda x: tau(x, dqa, ddqa), qa, H_QA),
            central(lambda x: tau(qa, x, ddqa), dqa, H_RATE),
            central(lambda x: tau(qa, dqa, x), ddqa, H_RATE))


def test_inverse_derivatives_match_central_differences(case):
    chain, qa, dqa, ddqa, guess = case
    got = noc.inverse_dynamics_derivatives(chain, qa, dqa, ddqa, q_guess=guess)
    assert all(d.shape == (chain.na, chain.na) for d in got)
    for d, ref in zip(got, fd_inverse(chain, qa, dqa, ddqa, guess), strict=True):
        assert rel(d, ref) < FD_TOL


def test_dtau_dddqa_is_the_joint_space_inertia(case):
    chain, qa, dqa, ddqa, guess = case
    d = noc.inverse_dynamics_derivatives(chain, qa, dqa, ddqa, q_guess=guess)
    inertia = noc.joint_space_model(chain, qa, dqa, q_guess=guess).I
    assert rel(d.dtau_dddqa, inertia) < 1e-12


def test_forward_derivatives_are_the_implicit_function_identity(case):
    chain, qa, dqa, ddqa, guess = case
    tau = noc.inverse_dynamics(chain, qa, dqa, ddqa, q_guess=guess)
    fwd = noc.forward_dynamics_derivatives(chain, qa, dqa, tau, q_guess=guess)
    ddqa_f = noc.forward_dynamics(chain, qa, dqa, tau, q_guess=guess)
    inv = noc.inverse_dynamics_derivatives(chain, qa, dqa, ddqa_f, q_guess=guess)
    inertia_inv = np.linalg.inv(inv.dtau_dddqa)
    assert rel(fwd.dddqa_dtau, inertia_inv) < 1e-10
    assert rel(fwd.dddqa_dqa, -inertia_inv @ inv.dtau_dqa) < 1e-10
    assert rel(fwd.dddqa_ddqa, -inertia_inv @ inv.dtau_ddqa) < 1e-10


def test_forward_derivatives_match_central_differences(case):
    chain, qa, dqa, ddqa, guess = case
    tau = noc.inverse_dynamics(chain, qa, dqa, ddqa, q_guess=guess)
    fwd = noc.forward_dynamics_derivatives(chain, qa, dqa, tau, q_guess=guess)

    def f(a, v, t):
        return noc.forward_dynamics(chain, a, v, t, q_guess=guess)
    assert rel(fwd.dddqa_dqa, central(lambda x: f(x, dqa, tau), qa, H_QA)) < FD_TOL
    assert rel(fwd.dddqa_ddqa, central(lambda x: f(qa, x, tau), dqa, H_RATE)) < FD_TOL
    assert rel(fwd.dddqa_dtau, central(lambda x: f(qa, dqa, x), tau, H_RATE)) < FD_TOL


@pytest.mark.parametrize("cut", ["spherical", "platform", "floating"])
def test_jacobian_time_variation_route_gives_the_same(cut, monkeypatch):
    """The fallback (no kinematic Hessians) equals the Hessian route."""
    chain = Psp3().chain(cut)
    traj = aggressive().sample(201)
    args = traj.a[37], traj.da[37], traj.dda[37]
    ref = noc.inverse_dynamics_derivatives(chain, *args)
    plan = derivatives._plan(chain)
    assert plan.hessian in ("F", "C")
    monkeypatch.setattr(plan, "hessian", None)
    other = noc.inverse_dynamics_derivatives(chain, *args)
    for a, b in zip(other, ref, strict=True):
        assert rel(a, b) < 1e-13


# ------------------------------------------------------------------------ planted faults


@pytest.mark.parametrize("cut", ["spherical", "floating"])
def test_a_missing_term_fails_the_finite_difference_check(cut, monkeypatch):
    """Without d(L^T)/dqa applied to rnea (the closure forces' term), FD disagrees."""
    chain = Psp3().chain(cut)
    traj = aggressive().sample(201)
    args = traj.a[37], traj.da[37], traj.dda[37]
    ref = fd_inverse(chain, *args, None)[0]
    assert rel(noc.inverse_dynamics_derivatives(chain, *args).dtau_dqa, ref) < FD_TOL
    monkeypatch.setattr(derivatives, "_stiffness",
                        lambda chain, *a: np.zeros((chain.na, chain.na)))
    assert rel(noc.inverse_dynamics_derivatives(chain, *args).dtau_dqa, ref) > 1e3 * FD_TOL


def test_a_perturbed_derivative_fails_the_finite_difference_check():
    chain = Psp3().chain("spherical")
    traj = aggressive().sample(201)
    args = traj.a[37], traj.da[37], traj.dda[37]
    got = noc.inverse_dynamics_derivatives(chain, *args)
    for d, ref in zip(got, fd_inverse(chain, *args, None), strict=True):
        assert rel(d, ref) < FD_TOL
        bad = d.copy()
        bad[0, -1] += 1e-6 * np.abs(d).max()
        assert rel(bad, ref) > FD_TOL


def test_a_wrong_drift_derivative_fails(monkeypatch):
    """Dropping the velocity partial E_v of the drift breaks d tau / d dqa."""
    chain = Psp3().chain("platform")
    traj = aggressive().sample(201)
    args = traj.a[37], traj.da[37], traj.dda[37]
    ref = fd_inverse(chain, *args, None)[1]
    original = derivatives._closure_partials

    def without_ev(*a):
        C = original(*a)
        C[2] = 0.0
        return C
    monkeypatch.setattr(derivatives, "_closure_partials", without_ev)
    assert rel(noc.inverse_dynamics_derivatives(chain, *args).dtau_ddqa, ref) > 1e3 * FD_TOL


# ------------------------------------------------------------------------ batches, input


def test_batches_stack_the_samples():
    chain = Psp3().chain("spherical")
    traj = aggressive().sample(11)
    batch = noc.inverse_dynamics_derivatives(chain, traj.a, traj.da, traj.dda)
    assert all(d.shape == (11, 3, 3) for d in batch)
    tau = noc.inverse_dynamics(chain, traj.a, traj.da, traj.dda)
    fwd = noc.forward_dynamics_derivatives(chain, traj.a, traj.da, tau)
    assert all(d.shape == (11, 3, 3) for d in fwd)
    for k in (0, 5, 10):
        one = noc.inverse_dynamics_derivatives(chain, traj.a[k], traj.da[k], traj.dda[k])
        for a, b in zip(one, batch, strict=True):
            assert np.array_equal(a, b[k])
        onef = noc.forward_dynamics_derivatives(chain, traj.a[k], traj.da[k], tau[k])
        for a, b in zip(onef, fwd, strict=True):
            assert np.array_equal(a, b[k])


def test_bad_input_raises_the_documented_errors():
    chain = Psp3().chain("spherical")
    a, v, w = np.array([0.5, 0.5, 0.5]), np.zeros(3), np.zeros(3)
    with pytest.raises(noc.InvalidChain):
        noc.inverse_dynamics_derivatives(Psp3(), a, v, w)
    with pytest.raises(noc.ShapeError):
        noc.inverse_dynamics_derivatives(chain, a[:2], v, w)
    with pytest.raises(noc.ShapeError):
        noc.inverse_dynamics_derivatives(chain, a, v, np.array([0.0, np.nan, 0.0]))
    with pytest.raises(noc.ShapeError):
        noc.inverse_dynamics_derivatives(chain, np.tile(a, (2, 1)), np.zeros((3, 3)),
                                         np.zeros((2, 3)))
    with pytest.raises(noc.ShapeError) as err:
        noc.forward_dynamics_derivatives(chain, np.tile(a, (3, 1)), np.zeros((3, 3)),
                                         np.array([[0.0] * 3, [0.0] * 3, [np.inf] * 3]))
    assert err.value.sample == 2
    with pytest.raises(noc.ShapeError):
        noc.forward_dynamics_derivatives(chain, a, v, "tau")
    # a four-bar whose loop cannot close (ground pivot 3 m away, coupler + rocker = 2 m)
    import pinocchio as pin
    m = pin.buildModelFromXML(fourbar.URDF.replace(f'<origin xyz="{fourbar.GROUND} 0 0"/>',
                                                   '<origin xyz="3.0 0 0"/>'))
    apart = noc.ClosedChain(m, noc.find_closures(m), ["crank"], max_iter=1)
    with pytest.raises(noc.NotConverged):
        noc.inverse_dynamics_derivatives(apart, np.array([0.3]), np.zeros(1), np.zeros(1),
                                         q_guess=np.array([0.3, 2.0, -1.0]))


def test_an_open_chain_gives_pinocchios_rnea_derivatives():
    """No closure: L selects the joints, so the derivatives are Pinocchio's own."""
    import pinocchio as pin

    m = fourbar.model()
    chain = noc.ClosedChain(m, [], ["crank", "knee", "rocker"])
    qa, dqa, ddqa = np.array([0.3, 0.2, -0.1]), np.array([1.0, -2.0, 0.5]), np.array([3, 1, -2.0])
    got = noc.inverse_dynamics_derivatives(chain, qa, dqa, ddqa)
    data = m.createData()  # the returned arrays are views of it
    ref = [x.copy() for x in pin.computeRNEADerivatives(m, data, qa, dqa, ddqa)]
    for a, b in zip(got, ref, strict=True):
        assert rel(a, b) < 1e-15
