"""noc.State: one sample's kinematics, read by every quantity at that sample."""

import fourbar
import numpy as np
import pinocchio as pin
import pytest

import noc
from noc._linalg import GUARD, PassiveFactor
from psp3_pin.trajectories import aggressive


def rel(a, b):
    return float(np.abs(np.asarray(a) - np.asarray(b)).max() / max(np.abs(b).max(), 1.0))


@pytest.fixture(scope="module", params=["spherical", "platform", "floating"])
def chain(request, robot):
    return robot.chain(request.param)


@pytest.fixture(scope="module")
def sample(robot):
    traj = aggressive(robot.params).sample(21)
    return traj.a[7], traj.da[7], traj.dda[7]


def test_every_quantity_equals_the_public_function(chain, sample):
    a, da, dda = sample
    s = noc.State.from_actuated(chain, a, da, dda)
    res = noc.inverse_dynamics_result(chain, a, da, dda)
    assert rel(s.q, res.q) < 1e-14 and rel(s.dq, res.dq) < 1e-14 and rel(s.ddq, res.ddq) < 1e-14
    assert rel(s.inverse_dynamics(), res.tau_a) < 1e-14
    assert rel(s.closure_forces(), res.closure_forces) < 1e-14
    assert rel(s.inverse_dynamics(method="noc"), res.tau_a) < 1e-12
    q, dq = res.q, res.dq
    for name, mine, public in (
            ("L", s.L, noc.L(chain, q)), ("Phi", s.Phi, noc.Phi(chain, q)),
            ("K", s.K(), noc.K(chain, q)), ("T", s.T(), noc.T(chain, q)),
            ("M", s.M(), noc.M(chain, q)), ("Omega", s.Omega(), noc.Omega(chain, q, dq)),
            ("w_g", s.w_g(), noc.w_g(chain)), ("drift", s.drift(), noc.drift(chain, q, dq)),
            ("L_dot", s.L_dot(), noc.L_dot(chain, q, dq)),
            ("K_dot", s.K_dot(), noc.K_dot(chain, q, dq)),
            ("twist_rates", s.twist_rates(), noc.twist_rates(chain, q, dq, res.ddq))):
        assert rel(mine, public) < 1e-14, name
    jsm = noc.joint_space_model(chain, a, da)
    for mine, public in zip(s.joint_space_model(), (jsm.I, jsm.C, jsm.tau_g), strict=True):
        assert rel(mine, public) < 1e-14
    assert rel(s.forward_dynamics(res.tau_a), dda) < 1e-12
    assert s.closure_residual < 1e-14
    assert abs(s.closure_residual - np.linalg.norm(chain.residual(q))) < 1e-15


def test_the_body_sums_equal_the_joint_space_route(chain, sample):
    # I = T^T M T = L^T crba L, and the literal T^T (M t_dot + Omega M t - w_g) = L^T rnea
    a, da, dda = sample
    s = noc.State.from_actuated(chain, a, da, dda)
    Mq = pin.crba(chain.model, chain.model.createData(), s.q)
    assert rel(s.joint_space_model()[0], s.L.T @ Mq @ s.L) < 1e-12
    assert rel(s.generalized_inertia(), s.L.T @ Mq @ s.L) < 1e-13
    tau = s.inverse_dynamics(method="noc")
    assert rel(tau, s.L.T @ pin.rnea(chain.model, chain.model.createData(), s.q, s.dq, s.ddq)
               ) < 1e-12


def test_a_later_state_does_not_spoil_an_earlier_one(chain, robot):
    traj = aggressive(robot.params).sample(21)
    s1 = noc.State.from_actuated(chain, traj.a[3], traj.da[3], traj.dda[3])
    s2 = noc.State.from_actuated(chain, traj.a[15], traj.da[15], traj.dda[15])
    # s2 now holds the cache; every quantity asked of s1 is still s1's
    assert rel(s1.K(), noc.K(chain, s1.q)) < 1e-14
    assert rel(s1.Phi, noc.Phi(chain, s1.q)) < 1e-14
    assert rel(s1.closure_forces(), noc.inverse_dynamics_result(
        chain, traj.a[3], traj.da[3], traj.dda[3]).closure_forces) < 1e-14
    assert rel(s2.K(), noc.K(chain, s2.q)) < 1e-14
    # and the user's cache chain.data is not the state's
    pin.forwardKinematics(chain.model, chain.data, pin.neutral(chain.model))
    assert rel(s2.twist_rates(), noc.twist_rates(chain, s2.q, s2.dq, s2.ddq)) < 1e-14


def test_an_earlier_state_does_not_spoil_a_later_one(chain, robot):
    # the earlier state's rnea and crba run on the shared cache: they must take it over, not
    # leave the later state believing its kinematics are still there
    traj = aggressive(robot.params).sample(21)
    s1 = noc.State.from_actuated(chain, traj.a[3], traj.da[3], traj.dda[3])
    s2 = noc.State.from_actuated(chain, traj.a[15], traj.da[15], traj.dda[15])
    tau1 = s1.inverse_dynamics()
    inertia1 = s1.generalized_inertia()
    assert rel(s2.K(), noc.K(chain, s2.q)) < 1e-14
    assert rel(s2.twist_rates(), noc.twist_rates(chain, s2.q, s2.dq, s2.ddq)) < 1e-14
    assert rel(s2.Phi, noc.Phi(chain, s2.q)) < 1e-14
    ref = noc.inverse_dynamics_result(chain, traj.a[3], traj.da[3], traj.dda[3])
    assert rel(tau1, ref.tau_a) < 1e-14
    assert rel(inertia1, noc.joint_space_model(chain, traj.a[3], traj.da[3]).I) < 1e-12


def test_a_state_from_q_alone(chain, sample):
    q = chain.complete(sample[0])
    s = noc.State(chain, q)
    assert rel(s.L, noc.L(chain, q)) < 1e-15
    assert s.dq is None and s.ddq is None
    with pytest.raises(noc.ShapeError, match="dq"):
        s.twists()
    with pytest.raises(noc.ShapeError, match="ddq"):
        s.inverse_dynamics()


def test_state_arguments_are_validated(chain, sample):
    a, da, dda = sample
    with pytest.raises(noc.ShapeError):
        noc.State(chain, np.zeros(chain.nq + 1))
    with pytest.raises(noc.ShapeError):
        noc.State(chain, chain.complete(a), dq=np.full(chain.nv, np.nan))
    with pytest.raises(noc.ShapeError):
        noc.State.from_actuated(chain, a[:2])
    with pytest.raises(noc.ShapeError):
        noc.State.from_actuated(chain, a, None, dda)  # ddqa needs dqa
    with pytest.raises(noc.ShapeError):
        noc.State.from_actuated(chain, a, da, dda, q_guess=np.zeros(2))


# ------------------------------------------------------------------ conditioning


def test_the_svd_decides_where_the_cheap_estimate_is_poor(robot, sample):
    a, da, dda = sample
    base = robot.chain("spherical")
    s = noc.State.from_actuated(base, a, da, dda)
    cond = s.condition_number
    assert s.factor.kind == "lu"
    # a threshold above the 2-norm condition number but within GUARD of the 1-norm estimate:
    # the cheap test fails, the SVD accepts, and the numbers are the same
    chain = noc.ClosedChain(base.model, base.closures, base.actuated,
                            completion=base.completion, singular_threshold=3 * cond)
    assert s.factor.condition_estimate * GUARD > 3 * cond
    s2 = noc.State.from_actuated(chain, a, da, dda)
    assert s2.factor.kind == "svd"
    assert rel(s2.inverse_dynamics(), s.inverse_dynamics()) < 1e-13
    # below the condition number: refused, with the exact (SVD) condition number
    low = noc.ClosedChain(base.model, base.closures, base.actuated,
                          completion=base.completion, singular_threshold=0.5 * cond)
    with pytest.raises(noc.SingularConfiguration) as info:
        noc.inverse_dynamics(low, a, da, dda)
    assert info.value.condition_number == pytest.approx(cond, rel=1e-12)
    assert info.value.threshold == 0.5 * cond


def test_a_singular_state_still_gives_phi_and_k():
    m = fourbar.model()
    c = noc.ClosedChain(m, noc.find_closures(m), ["rocker"])
    q = np.array([0.0, 0.0, np.pi])  # crank and coupler stretched: Phi_u of rank 1
    s = noc.State(c, q)
    assert s.Phi.shape == (3, 3) and s.K().shape == (18, 3)
    with pytest.raises(noc.SingularConfiguration) as info:
        _ = s.L
    assert info.value.condition_number > c.singular_threshold


def test_the_redundant_four_bar_equals_the_pseudo_inverse():
    m = fourbar.model()
    c = noc.ClosedChain(m, noc.find_closures(m), ["crank"])
    s = noc.State.from_actuated(c, [0.3], [2.0], [-3.0], q_guess=fourbar.guess(0.3))
    assert s.factor.kind == "normal"  # 3 x 2 with a zero row, well conditioned
    Pu = s.Phi_u
    assert rel(s.L[c.idx_u], -np.linalg.pinv(Pu) @ s.Phi_a) < 1e-14


@pytest.mark.parametrize("cond", [1.0, 30.0, 3e3, 1e6])
def test_tall_factorisations_equal_the_pseudo_inverse(cond, rng):
    # normal equations while well conditioned, then QR, then the SVD near the threshold
    U, _ = np.linalg.qr(rng.standard_normal((7, 4)))
    V, _ = np.linalg.qr(rng.standard_normal((4, 4)))
    A = U @ np.diag(np.geomspace(1.0, 1.0 / cond, 4)) @ V.T
    A[2] = 0.0 if cond < 10 else A[2]  # a redundant row too
    f = PassiveFactor(A, None, 1e8)
    expected = {1.0: "normal", 30.0: "qr", 3e3: "qr", 1e6: "svd"}[cond]
    assert f.kind == expected
    P = np.linalg.pinv(A)
    b, c = rng.standard_normal(7), rng.standard_normal(4)
    assert np.abs(f.solve(b) - P @ b).max() < 1e-15 * cond * max(1.0, np.abs(P @ b).max()) * 50
    assert np.abs(f.solve_transpose(c) - P.T @ c).max() < 1e-15 * cond * 50 * max(
        1.0, np.abs(P.T @ c).max())
    with pytest.raises(noc.SingularConfiguration):
        PassiveFactor(A, None, cond / 10)


# ------------------------------------------------------------------ Newton


def _count_evaluations(chain, monkeypatch):
    calls = []
    original = chain._evaluate

    def counted(q, data=None):
        calls.append(1)
        return original(q, data)

    monkeypatch.setattr(chain, "_evaluate", counted)
    return calls


def test_newton_does_not_polish_a_guess_that_closes(monkeypatch):
    m = fourbar.model()
    c = noc.ClosedChain(m, noc.find_closures(m), ["crank"])
    q = c.complete(np.array([0.3]), fourbar.guess(0.3))
    calls = _count_evaluations(c, monkeypatch)
    again = c.newton(np.array([0.3]), q)
    assert len(calls) == 1  # the residual, found below tolerance: no step
    assert np.array_equal(again, q)


def test_newton_evaluates_once_per_iteration(monkeypatch):
    m = fourbar.model()
    c = noc.ClosedChain(m, noc.find_closures(m), ["crank"])
    calls = _count_evaluations(c, monkeypatch)
    iterations = []
    from noc.model import newton
    original_ls = newton.least_squares

    def counted_ls(A, b):
        iterations.append(1)
        return original_ls(A, b)

    monkeypatch.setattr(newton, "least_squares", counted_ls)
    q = c.newton(np.array([0.3]), fourbar.guess(0.3))
    assert np.linalg.norm(c.residual(q)) < 1e-15
    # one evaluation at the start and one per step (no halving needed from this guess)
    assert len(calls) == 1 + len(iterations)
