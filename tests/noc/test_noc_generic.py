"""The noc layer on chains that are not the 3-PSP: a four-bar and the UR5 open chain."""

import fourbar
import numpy as np
import pinocchio as pin
import pytest

import noc

QA, DQA, DDQA = np.array([0.3]), np.array([2.0]), np.array([-3.0])


@pytest.fixture(scope="module")
def chain():
    m = fourbar.model()
    return noc.ClosedChain(m, noc.find_closures(m), ["crank"])


@pytest.fixture(scope="module")
def up():
    return fourbar.guess(0.3, elbow_up=True)


def closed_motion(chain, guess, qa, dqa, ddqa, t):
    """Completed q along qa(t) = qa + t dqa + t^2/2 ddqa, continuing from guess."""
    return chain.complete(qa + t * dqa + 0.5 * t**2 * ddqa, guess)


def test_both_assembly_modes_close_and_differ(chain):
    q_up = chain.complete(QA, fourbar.guess(0.3, True))
    q_down = chain.complete(QA, fourbar.guess(0.3, False))
    for q in (q_up, q_down):
        assert np.linalg.norm(chain.residual(q)) < 1e-14
        assert q[chain.idx_qa] == pytest.approx(QA)
    assert np.abs(q_up - q_down).max() > 0.5


def test_rank_deficient_phi_gives_a_valid_complement(chain, up):
    q = chain.complete(QA, up)
    c = noc.complement(chain, q)
    assert c.Phi.shape == (3, 3)
    assert np.linalg.matrix_rank(c.Phi) == 2
    assert np.abs(c.Phi[1]).max() == 0.0  # the out-of-plane row
    assert np.abs(c.Phi @ c.L).max() < 1e-14
    assert c.L[chain.idx_a] == pytest.approx(np.eye(1))


def test_phi_matches_finite_differences_of_the_residual(chain, up, rng):
    q = chain.complete(QA, up)
    P = noc.Phi(chain, q)
    for _ in range(3):
        dv = rng.standard_normal(chain.nv)
        h = 1e-6
        fd = (chain.residual(pin.integrate(chain.model, q, h * dv))
              - chain.residual(pin.integrate(chain.model, q, -h * dv))) / (2 * h)
        assert np.abs(fd - P @ dv).max() < 1e-8


def test_velocity_and_acceleration_match_finite_differences(chain, up):
    res = noc.inverse_dynamics_result(chain, QA, DQA, DDQA, q_guess=up)
    h = 1e-4
    qs = [closed_motion(chain, up, QA, DQA, DDQA, t) for t in (-2 * h, -h, 0.0, h, 2 * h)]
    m = chain.model
    dq_fd = (8 * (pin.difference(m, qs[2], qs[3]) - pin.difference(m, qs[2], qs[1]))
             - (pin.difference(m, qs[2], qs[4]) - pin.difference(m, qs[2], qs[0]))) / (12 * h)
    ddq_fd = (pin.difference(m, qs[2], qs[3]) + pin.difference(m, qs[2], qs[1])) / h**2
    assert np.abs(dq_fd - res.dq).max() < 1e-9
    assert np.abs(ddq_fd - res.ddq).max() < 1e-5  # second difference, h^2 truncation
    assert res.constraint_residual().max() < 1e-12


def test_drift_and_phi_dot_match_finite_differences(chain, up):
    q = chain.complete(QA, up)
    dq = noc.L(chain, q) @ DQA
    h = 1e-6
    Pp = noc.Phi(chain, pin.integrate(chain.model, q, h * dq))
    Pm = noc.Phi(chain, pin.integrate(chain.model, q, -h * dq))
    fd = (Pp - Pm) / (2 * h)
    assert np.abs(fd - noc.Phi_dot(chain, q, dq)).max() < 1e-8
    assert np.abs(fd @ dq - noc.drift(chain, q, dq)).max() < 1e-8


def test_L_dot_matches_finite_differences_along_the_loop(chain, up):
    q = chain.complete(QA, up)
    dq = noc.L(chain, q) @ DQA
    h = 1e-6
    Lp = noc.L(chain, closed_motion(chain, up, QA, DQA, 0 * DDQA, h))
    Lm = noc.L(chain, closed_motion(chain, up, QA, DQA, 0 * DDQA, -h))
    fd = (Lp - Lm) / (2 * h)
    assert np.abs(fd - noc.L_dot(chain, q, dq)).max() < 1e-7
    assert np.abs(noc.L_dot(chain, q, dq) @ DQA - noc.L_dot_dqa(chain, q, dq)).max() < 1e-12


def test_K_gives_com_velocities_and_angular_velocities(chain, up, rng):
    q = chain.complete(QA, up)
    dq = rng.standard_normal(chain.nv)
    t = (noc.K(chain, q) @ dq).reshape(-1, 6)
    assert np.abs(t - noc.twists(chain, q, dq)).max() < 1e-14
    h = 1e-6
    d = chain.model.createData()

    def coms(qq):
        pin.forwardKinematics(chain.model, d, qq)
        return np.array([d.oMi[j].act(chain.model.inertias[j].lever)
                         for j in range(1, chain.model.njoints)])

    fd = (coms(pin.integrate(chain.model, q, h * dq))
          - coms(pin.integrate(chain.model, q, -h * dq))) / (2 * h)
    assert np.abs(fd - t[:, 3:]).max() < 1e-8
    # planar: every angular velocity is about y
    assert np.abs(t[:, [0, 2]]).max() < 1e-14


def test_K_dot_gives_the_classical_twist_rates(chain, up, rng):
    q = chain.complete(QA, up)
    dq, ddq = rng.standard_normal(chain.nv), rng.standard_normal(chain.nv)
    lhs = noc.K(chain, q) @ ddq + noc.K_dot(chain, q, dq) @ dq
    assert np.abs(lhs - noc.twist_rates(chain, q, dq, ddq).reshape(-1)).max() < 1e-12


def test_noc_and_fast_agree_and_match_constraint_dynamics(chain, up):
    tau_fast = noc.inverse_dynamics(chain, QA, DQA, DDQA, q_guess=up)
    tau_noc = noc.inverse_dynamics(chain, QA, DQA, DDQA, method="noc", q_guess=up)
    assert tau_noc == pytest.approx(tau_fast, rel=1e-12)
    check = noc.check_constraint_dynamics(chain, QA, DQA, DDQA, q_guess=up)
    assert check.regularized == ()
    assert check.ok(1e-12), (check.acceleration_error, check.force_error)


def test_closure_forces_balance_the_tree(chain, up):
    res = noc.inverse_dynamics_result(chain, QA, DQA, DDQA, q_guess=up)
    q, dq, ddq = res.q, res.dq, res.ddq
    P = noc.Phi(chain, q)
    lhs = pin.rnea(chain.model, chain.model.createData(), q, dq, ddq)
    rhs = np.zeros(chain.nv)
    rhs[chain.idx_a] = res.tau_a
    rhs += P.T @ res.closure_forces
    assert np.abs(lhs - rhs).max() < 1e-12
    assert res.closure_force(0).shape == (3,)


def test_forward_inverse_round_trip_both_methods(chain, up):
    tau = noc.inverse_dynamics(chain, QA, DQA, DDQA, q_guess=up)
    for method in ("fast", "noc"):
        ddqa = noc.forward_dynamics(chain, QA, DQA, tau, method=method, q_guess=up)
        assert ddqa == pytest.approx(DDQA, rel=1e-12)


def test_joint_space_model_identities(chain, up):
    jsm = noc.joint_space_model(chain, QA, DQA, q_guess=up)
    tau = noc.inverse_dynamics(chain, QA, DQA, DDQA, q_guess=up)
    assert jsm.tau_a(DQA, DDQA) == pytest.approx(tau, rel=1e-12)
    assert np.all(np.linalg.eigvalsh(jsm.I) > 0)
    h = 1e-6
    Ip = noc.joint_space_model(chain, QA + h * DQA, DQA, q_guess=up).I
    Im = noc.joint_space_model(chain, QA - h * DQA, DQA, q_guess=up).I
    S = (Ip - Im) / (2 * h) - 2 * jsm.C
    assert np.abs(S + S.T).max() < 1e-8


def test_friction_adds_through_L_transpose(chain, up):
    fr = noc.Friction(viscous={"crank": 0.3, "knee": 0.2}, coulomb={"rocker": 0.5})
    res = noc.inverse_dynamics_result(chain, QA, DQA, DDQA, q_guess=up, friction=fr)
    base = noc.inverse_dynamics(chain, QA, DQA, DDQA, q_guess=up)
    tau_f = 0.3 * res.dq[0] * np.eye(3)[0] + 0.2 * res.dq[1] * np.eye(3)[1]
    tau_f = tau_f + 0.5 * np.sign(res.dq[2]) * np.eye(3)[2]
    L = noc.L(chain, res.q)
    assert res.tau_a == pytest.approx(base + L.T @ tau_f, rel=1e-12)
    tau_noc = noc.inverse_dynamics(chain, QA, DQA, DDQA, q_guess=up, friction=fr, method="noc")
    assert tau_noc == pytest.approx(res.tau_a, rel=1e-12)
    ddqa = noc.forward_dynamics(chain, QA, DQA, res.tau_a, q_guess=up, friction=fr)
    assert ddqa == pytest.approx(DDQA, rel=1e-12)
    check = noc.check_constraint_dynamics(chain, QA, DQA, DDQA, q_guess=up, friction=fr)
    assert check.ok(1e-12)


def test_batches_follow_the_assembly_mode(chain):
    t = np.linspace(0, 1, 21)
    qa = (0.3 + t)[:, None]
    dqa = np.ones_like(qa)
    ddqa = np.zeros_like(qa)
    runs = []
    for elbow in (True, False):
        res = noc.inverse_dynamics_result(chain, qa, dqa, ddqa,
                                          q_guess=fourbar.guess(0.3, elbow))
        single = [noc.inverse_dynamics(chain, qa[k], dqa[k], ddqa[k], q_guess=res.q[k])
                  for k in range(len(t))]
        assert res.tau_a == pytest.approx(np.array(single), rel=1e-12)
        assert np.abs(np.diff(res.q, axis=0)).max() < 0.1  # continuous: no jump between modes
        runs.append(res)
    assert np.all(np.abs(runs[0].q[:, 1] - runs[1].q[:, 1]) > 0.3)


def test_singular_configuration_is_reported(chain):
    # crank and coupler aligned with the rocker folded: choose the passive knee as actuated
    # at a stretched pose: here we force a singular Phi_u by a degenerate closure on purpose
    m = fourbar.model()
    c = noc.ClosedChain(m, noc.find_closures(m), ["rocker"])
    # rocker pointing straight at the crank pivot with crank+coupler stretched: Phi_u rank 1
    q = np.array([0.0, 0.0, np.pi])  # A at (0.4,0,0), B at (1.6,0,0) vs rocker tip (0.2,0,0)
    with pytest.raises(noc.SingularConfiguration) as info:
        noc.L(c, q)
    assert info.value.condition_number > c.singular_threshold


def test_a_far_guess_is_projected_then_continued_within_a_tiny_newton_budget():
    m = fourbar.model()
    c = noc.ClosedChain(m, noc.find_closures(m), ["crank"], max_iter=5)
    # a start far from closure: projected by least squares, then carried to qa by small
    # continuation steps, each of which Newton closes within its 5 iterations
    q = c.complete(np.array([0.3]), np.array([0.3, 3.0, -2.0]))
    assert q[0] == 0.3 and np.linalg.norm(c.residual(q)) <= c.tol
    with pytest.raises(noc.NotConverged):  # Newton alone from there, with 5 iterations
        c.newton(np.array([0.3]), np.array([0.3, 3.0, -2.0]))


def test_unreachable_closure_raises_not_converged():
    # ground pivot 3 m away: |AD| >= 2.6 m > coupler + rocker = 2 m, the loop cannot close
    urdf = fourbar.URDF.replace(f'<origin xyz="{fourbar.GROUND} 0 0"/>', '<origin xyz="3.0 0 0"/>')
    m = pin.buildModelFromXML(urdf)
    c = noc.ClosedChain(m, noc.find_closures(m), ["crank"])
    with pytest.raises(noc.NotConverged) as info:
        c.complete(np.array([0.3]), fourbar.guess(0.3))
    assert info.value.residual > 0.5
    assert "did not converge" in str(info.value)


# ------------------------------------------------------------------- bad input and names


def test_unknown_actuated_joint_lists_the_valid_ones():
    with pytest.raises(noc.UnknownName) as info:
        noc.ClosedChain(fourbar.model(), [], ["elbow"])
    assert "crank" in str(info.value) and info.value.name == "elbow"


def test_unknown_closure_frame():
    with pytest.raises(noc.UnknownName):
        noc.ClosedChain(fourbar.model(), [noc.Closure("tip", "loop_1_point_2")], ["crank"])


def test_bad_closure_kind_and_duplicates():
    with pytest.raises(noc.InvalidChain):
        noc.Closure("a", "b", "hinge")
    with pytest.raises(noc.InvalidChain):
        noc.Closure("a", "a")
    with pytest.raises(noc.InvalidChain):
        noc.ClosedChain(fourbar.model(), [], ["crank", "crank"])


def test_too_few_closures_for_the_actuators():
    with pytest.raises(noc.InvalidChain):
        noc.ClosedChain(fourbar.model(), [], ["crank"])


def test_shape_and_value_errors(chain, up):
    with pytest.raises(noc.ShapeError):
        noc.inverse_dynamics(chain, np.zeros(2), np.zeros(2), np.zeros(2))
    with pytest.raises(noc.ShapeError):
        noc.inverse_dynamics(chain, [np.nan], [0.0], [0.0])
    with pytest.raises(noc.ShapeError) as info:
        noc.inverse_dynamics(chain, [[0.3], [np.inf]], [[0], [0]], [[0], [0]], q_guess=up)
    assert info.value.row == 1
    with pytest.raises(noc.ShapeError):
        noc.inverse_dynamics(chain, [[0.3], [0.3]], [0.0], [0.0])
    with pytest.raises(noc.ShapeError):
        noc.inverse_dynamics(chain, np.zeros((0, 1)), np.zeros((0, 1)), np.zeros((0, 1)))
    with pytest.raises(noc.ShapeError):
        noc.inverse_dynamics(chain, ["a"], [0.0], [0.0])
    with pytest.raises(noc.InvalidChain):
        noc.inverse_dynamics(chain, QA, DQA, DDQA, method="lagrange")
    with pytest.raises(noc.ShapeError):
        noc.Friction(viscous={"crank": -1.0})
    with pytest.raises(noc.UnknownName):
        noc.inverse_dynamics(chain, QA, DQA, DDQA, q_guess=up,
                             friction=noc.Friction(viscous={"nope": 1.0}))


def test_find_closures_reports_incomplete_pairs():
    urdf = fourbar.URDF.replace("loop_1_point_2", "loop_1_frame_2")
    with pytest.raises(noc.InvalidChain):
        noc.find_closures(pin.buildModelFromXML(urdf))


def test_model_of_the_caller_is_not_changed():
    m = fourbar.model()
    before = m.nframes
    noc.ClosedChain(m, noc.find_closures(m), ["crank"])
    assert m.nframes == before


# ------------------------------------------------------------------- an open chain: UR5


@pytest.fixture(scope="module")
def ur5():
    # example-robot-data 6.0.0 ships only data files and no Python module; the loaders
    # package (which pins example-robot-data 5.0.0) provides `example_robot_data.load`.
    erd = pytest.importorskip("example_robot_data")
    return erd.load("ur5").model


def test_open_chain_equals_rnea(ur5, rng):
    names = list(ur5.names)[1:]
    chain = noc.ClosedChain(ur5, [], names)
    d = ur5.createData()
    for _ in range(3):
        q = pin.randomConfiguration(ur5)
        v, a = rng.standard_normal(ur5.nv), rng.standard_normal(ur5.nv)
        ref = pin.rnea(ur5, d, q, v, a)
        for method in ("fast", "noc"):
            tau = noc.inverse_dynamics(chain, q, v, a, method=method)
            assert np.abs(tau - ref).max() < 1e-12 * max(1.0, np.abs(ref).max())
        jsm = noc.joint_space_model(chain, q, v)
        assert np.abs(jsm.I - pin.crba(ur5, d, q)).max() < 1e-12
        assert np.abs(jsm.tau_g + pin.computeGeneralizedGravity(ur5, d, q)).max() < 1e-12
        assert noc.forward_dynamics(chain, q, v, ref) == pytest.approx(a, rel=1e-9, abs=1e-9)


def test_open_chain_with_some_joints_actuated_is_refused(ur5):
    with pytest.raises(noc.InvalidChain):
        noc.ClosedChain(ur5, [], ["shoulder_pan_joint"])


def test_overflowing_inputs_raise_instead_of_returning_nan(chain, up):
    for method in ("fast", "noc"):
        with pytest.raises(noc.ShapeError) as info:
            noc.inverse_dynamics(chain, QA, [1e200], DDQA, q_guess=up, method=method)
        assert "overflow" in str(info.value)
    with pytest.raises(noc.ShapeError) as info:
        noc.inverse_dynamics(chain, [[0.3], [0.3]], [[1.0], [1e300]], [[0.0], [0.0]], q_guess=up)
    assert info.value.row == 1
    with pytest.raises(noc.ShapeError):
        noc.forward_dynamics(chain, QA, [1e200], [0.0], q_guess=up)
    jsm = noc.joint_space_model(chain, QA, [1e200], q_guess=up)  # linear in dqa: finite
    assert np.all(np.isfinite(jsm.C)) and np.all(np.isfinite(jsm.I))


def test_public_matrix_functions_validate_and_normalize(chain, up):
    q = chain.complete(QA, up)
    dq = noc.L(chain, q) @ DQA
    for fn in (noc.L, noc.Phi, noc.K, noc.M, noc.T, noc.complement):
        with pytest.raises(noc.ShapeError):
            fn(chain, np.zeros(2))
        with pytest.raises(noc.ShapeError):
            fn(chain, q * np.nan)
    for fn in (noc.drift, noc.Phi_dot, noc.L_dot, noc.K_dot, noc.twists, noc.Omega,
               noc.L_dot_dqa):
        with pytest.raises(noc.ShapeError):
            fn(chain, q, np.zeros(5))
    with pytest.raises(noc.ShapeError):
        noc.twist_rates(chain, q, dq, np.zeros(1))
    with pytest.raises(noc.ShapeError):
        chain.residual(np.zeros(4))
