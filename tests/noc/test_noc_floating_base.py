"""The noc layer on a floating-base chain that is not the 3-PSP (nq = 13 != nv = 11).

The rod positioner of ``floatingrod.py``: a free-flyer rod, an unbounded revolute (nq 2, nv 1),
a point closure and a weld. Newton steps on the Lie group, Phi, L, drift and ddq against finite
differences taken with pin.integrate / pin.difference, both inverse-dynamics methods, the
forward/inverse round trip, the joint-space model and Pinocchio's constraintDynamics.
"""

import floatingrod as fr
import numpy as np
import pinocchio as pin
import pytest

import noc

QA, DQA, DDQA = np.array([0.4, 0.6]), np.array([0.7, -1.1]), np.array([-3.0, 5.0])


@pytest.fixture(scope="module")
def model():
    return fr.model()


@pytest.fixture(scope="module")
def chain(model):
    """Newton only (no closed form), starting from the assembly at QA."""
    return noc.ClosedChain(model, noc.find_closures(model), fr.ACTUATED,
                           q_reference=fr.closed_form(model, QA))


@pytest.fixture(scope="module")
def closed(model):
    """The same chain with the closed-form completion."""
    return noc.ClosedChain(model, noc.find_closures(model), fr.ACTUATED,
                           completion=lambda s: fr.closed_form(model, s))


def motion(t):
    """qa(t) = QA + t DQA + t^2/2 DDQA."""
    return QA + t * DQA + 0.5 * t**2 * DDQA


def test_sizes_and_labels(chain):
    assert (chain.nq, chain.nv, chain.nc, chain.na) == (13, 11, 9, 2)
    names = chain.velocity_names
    assert names.count("u_y") == 1 and [n for n in names if n.startswith("rod_free")] == [
        f"rod_free[{k}]" for k in range(6)]
    m = chain.model
    assert m.joints[m.getJointId("u_y")].nq == 2 and m.joints[m.getJointId("u_y")].nv == 1
    assert chain.qa_of(fr.closed_form(m, QA)) == pytest.approx(QA)


def test_newton_on_the_lie_group_matches_the_closed_form(chain, closed, rng):
    for k in range(5):
        qa = QA + rng.uniform(-0.1, 0.1, 2)
        exact = closed.complete(qa)
        assert np.linalg.norm(closed.residual(exact)) < 1e-14
        q = chain.complete(qa)  # Newton from q_reference
        assert pin.isNormalized(chain.model, q, 1e-12)
        assert np.linalg.norm(pin.difference(chain.model, exact, q)) < 1e-12
        assert np.linalg.norm(chain.residual(q)) < 1e-13
        # a perturbed start, off the manifold: quaternion and (cos, sin) not of norm 1
        guess = pin.integrate(chain.model, exact, 0.05 * rng.standard_normal(chain.nv))
        guess[3:7] *= 1.7
        ju = chain.model.joints[chain.model.getJointId("u_y")]
        guess[ju.idx_q:ju.idx_q + 2] *= 0.6
        q = chain.complete(qa, guess)
        assert np.linalg.norm(pin.difference(chain.model, exact, q)) < 1e-12, k


def test_bad_configurations_are_refused(chain, model):
    guess = fr.closed_form(model, QA)
    guess[3:7] = 0.0
    with pytest.raises(noc.ShapeError):
        chain.complete(QA, guess)
    with pytest.raises(noc.ShapeError):
        noc.ClosedChain(model, noc.find_closures(model), fr.ACTUATED, q_reference=guess)
    with pytest.raises(noc.ShapeError):
        chain.complete(QA, np.zeros(chain.nv))  # a tangent-sized vector is not a q

    def scaled(s):
        q = fr.closed_form(model, s)
        q[3:7] *= 2.0
        return q

    bad = noc.ClosedChain(model, noc.find_closures(model), fr.ACTUATED, completion=scaled)
    with pytest.raises(noc.InvalidChain, match="manifold"):
        bad.complete(QA)


def test_phi_matches_finite_differences_of_the_residual(closed, rng):
    q = closed.complete(QA)
    P = noc.Phi(closed, q)
    assert P.shape == (9, 11) and np.linalg.matrix_rank(P) == 9
    for _ in range(3):
        dv = rng.standard_normal(closed.nv)
        h = 1e-6
        fd = (closed.residual(pin.integrate(closed.model, q, h * dv))
              - closed.residual(pin.integrate(closed.model, q, -h * dv))) / (2 * h)
        assert np.abs(fd - P @ dv).max() < 1e-8


def test_complement_is_well_conditioned_and_orthogonal(closed):
    c = noc.complement(closed, closed.complete(QA))
    assert c.condition_number < 100  # the weld removes the rod's spin about its axis
    assert np.abs(c.Phi @ c.L).max() < 1e-14
    assert c.L[closed.idx_a] == pytest.approx(np.eye(2))


def test_velocity_and_acceleration_match_finite_differences(closed):
    res = noc.inverse_dynamics_result(closed, QA, DQA, DDQA)
    h = 1e-4
    qs = [closed.complete(motion(t)) for t in (-2 * h, -h, 0.0, h, 2 * h)]
    m = closed.model

    def d(i, j):
        return pin.difference(m, qs[i], qs[j])

    dq_fd = (8 * (d(2, 3) - d(2, 1)) - (d(2, 4) - d(2, 0))) / (12 * h)
    ddq_fd = (d(2, 3) + d(2, 1)) / h**2
    assert np.abs(dq_fd - res.dq).max() < 1e-9
    assert np.abs(ddq_fd - res.ddq).max() < 1e-5  # second difference, h^2 truncation
    # the tangent velocity's own derivative along the motion, five-point stencil
    vs = [noc.L(closed, qs[i]) @ (DQA + t * DDQA)
          for i, t in enumerate((-2 * h, -h, 0.0, h, 2 * h))]
    ddq_v = (8 * (vs[3] - vs[1]) - (vs[4] - vs[0])) / (12 * h)
    assert np.abs(ddq_v - res.ddq).max() < 1e-8
    assert res.constraint_residual().max() < 1e-12


def test_L_dot_and_drift_match_finite_differences(closed):
    q = closed.complete(QA)
    dq = noc.L(closed, q) @ DQA
    h = 1e-6
    Lp = noc.L(closed, closed.complete(motion(h) - 0.5 * h**2 * DDQA))
    Lm = noc.L(closed, closed.complete(motion(-h) - 0.5 * h**2 * DDQA))
    assert np.abs((Lp - Lm) / (2 * h) - noc.L_dot(closed, q, dq)).max() < 1e-7
    Pp = noc.Phi(closed, pin.integrate(closed.model, q, h * dq))
    Pm = noc.Phi(closed, pin.integrate(closed.model, q, -h * dq))
    fd = (Pp - Pm) / (2 * h)
    assert np.abs(fd - noc.Phi_dot(closed, q, dq)).max() < 1e-7
    assert np.abs(fd @ dq - noc.drift(closed, q, dq)).max() < 1e-7


def test_fast_and_noc_agree_and_round_trip(closed, chain):
    tau_fast = noc.inverse_dynamics(closed, QA, DQA, DDQA)
    tau_noc = noc.inverse_dynamics(closed, QA, DQA, DDQA, method="noc")
    assert tau_noc == pytest.approx(tau_fast, rel=1e-12)
    assert noc.inverse_dynamics(chain, QA, DQA, DDQA) == pytest.approx(tau_fast, rel=1e-12)
    for method in ("fast", "noc"):
        ddqa = noc.forward_dynamics(closed, QA, DQA, tau_fast, method=method)
        assert ddqa == pytest.approx(DDQA, rel=1e-12)


def test_batches_continue_along_the_motion(chain, closed):
    t = np.linspace(-0.05, 0.05, 11)
    qa = np.array([motion(tk) for tk in t])
    dqa = np.array([DQA + tk * DDQA for tk in t])
    ddqa = np.tile(DDQA, (11, 1))
    res = noc.inverse_dynamics_result(chain, qa, dqa, ddqa, q_guess=chain.q_reference)
    ref = noc.inverse_dynamics_result(closed, qa, dqa, ddqa)
    assert res.q.shape == (11, 13) and res.dq.shape == (11, 11)
    assert np.abs(res.q - ref.q).max() < 1e-11
    assert res.tau_a == pytest.approx(ref.tau_a, rel=1e-11)


def test_work_equals_energy_change(closed):
    """Power tau_a . dqa = dE/dt along the motion (five-point stencil on E)."""
    h = 1e-3
    ts = h * np.arange(-2.0, 3.0)
    energies = []
    for tk in ts:
        res = noc.inverse_dynamics_result(closed, motion(tk), DQA + tk * DDQA, DDQA)
        energies.append(sum(noc.energy(closed, res.q, res.dq)))
        if tk == 0.0:
            power = float(res.tau_a @ DQA)
    e = np.array(energies)
    dE = (8 * (e[3] - e[1]) - (e[4] - e[0])) / (12 * h)
    assert dE == pytest.approx(power, rel=1e-9)


def test_joint_space_model_identities(closed):
    jsm = noc.joint_space_model(closed, QA, DQA)
    tau = noc.inverse_dynamics(closed, QA, DQA, DDQA)
    assert jsm.tau_a(DQA, DDQA) == pytest.approx(tau, rel=1e-12)
    assert np.all(np.linalg.eigvalsh(jsm.I) > 0)
    h = 1e-6
    Ip = noc.joint_space_model(closed, QA + h * DQA, DQA).I
    Im = noc.joint_space_model(closed, QA - h * DQA, DQA).I
    S = (Ip - Im) / (2 * h) - 2 * jsm.C
    assert np.abs(S + S.T).max() < 1e-7


def test_constraint_dynamics_reproduces_the_motion(closed):
    qa = np.array([motion(t) for t in np.linspace(-0.1, 0.1, 5)])
    dqa = np.tile(DQA, (5, 1))
    ddqa = np.tile(DDQA, (5, 1))
    check = noc.check_constraint_dynamics(closed, qa, dqa, ddqa)
    assert check.regularized == ()  # no massless leaf
    assert check.ok(1e-12), (check.acceleration_error, check.force_error)
    fr_ = noc.Friction(viscous={"slide": 0.4, "u_y": 0.05}, coulomb={"u_z": 0.2})
    check = noc.check_constraint_dynamics(closed, qa, dqa, ddqa, friction=fr_)
    assert check.ok(1e-12)


def test_closure_forces_balance_the_tree(closed):
    res = noc.inverse_dynamics_result(closed, QA, DQA, DDQA)
    P = noc.Phi(closed, res.q)
    lhs = pin.rnea(closed.model, closed.model.createData(), res.q, res.dq, res.ddq)
    rhs = np.zeros(closed.nv)
    rhs[closed.idx_a] = res.tau_a
    rhs += P.T @ res.closure_forces
    assert np.abs(lhs - rhs).max() < 1e-12
    assert res.closure_force(0).shape == (3,) and res.closure_force(1).shape == (6,)


def test_friction_on_the_free_flyer_is_refused(closed):
    with pytest.raises(noc.InvalidChain):
        noc.inverse_dynamics(closed, QA, DQA, DDQA,
                             friction=noc.Friction(viscous={"rod_free": 1.0}))


def test_the_free_flyer_cannot_be_actuated(model):
    with pytest.raises(noc.InvalidChain, match="one-dof"):
        noc.ClosedChain(model, noc.find_closures(model), ["rod_free", "s1"])
