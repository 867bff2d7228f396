"""noc.regressor, noc.parameters, noc.parameter_names, noc.with_parameters."""

import numpy as np
import pinocchio as pin
import pytest
from id_chains import CASES, friction_for, rel

import noc

N = 12


@pytest.fixture(scope="module", params=list(CASES))
def case(request):
    return CASES[request.param]()


def test_regressor_times_parameters_is_inverse_dynamics(case):
    chain = case.chain
    qa, dqa, ddqa = case.sample(N)
    dqa[3] = 0.0  # sign(0) = 0 in both
    fric = friction_for(chain)
    for friction in (None, fric):
        theta = noc.parameters(chain, friction=friction)
        Y = noc.regressor(chain, qa, dqa, ddqa, friction=friction is not None,
                          q_guess=case.guess)
        assert Y.shape == (N, chain.na, theta.size)
        tau = noc.inverse_dynamics(chain, qa, dqa, ddqa, friction=friction, q_guess=case.guess)
        assert rel(Y @ theta, tau) < 1e-12
        # single samples: the same rows
        for k in (0, 3, N - 1):
            guess = None if case.guess is None else noc.inverse_dynamics_result(
                chain, qa[: k + 1], dqa[: k + 1], ddqa[: k + 1], q_guess=case.guess).q[-1]
            Yk = noc.regressor(chain, qa[k], dqa[k], ddqa[k],
                               friction=friction is not None, q_guess=guess)
            assert Yk.shape == (chain.na, theta.size)
            assert rel(Yk @ theta, tau[k]) < 1e-12


def test_the_regressor_is_L_transpose_times_pinocchios_tree_regressor(case):
    # an independent route: Pinocchio's regressor at the completed state, projected by noc.L
    chain = case.chain
    qa, dqa, ddqa = case.sample(4)
    res = noc.inverse_dynamics_result(chain, qa, dqa, ddqa, q_guess=case.guess)
    Y = noc.regressor(chain, qa, dqa, ddqa, q_guess=case.guess)
    data = chain.model.createData()
    for k in range(4):
        Yt = pin.computeJointTorqueRegressor(chain.model, data, res.q[k], res.dq[k],
                                             res.ddq[k])
        assert Yt.shape == (chain.nv, 10 * (chain.model.njoints - 1))
        assert rel(Y[k], noc.L(chain, res.q[k]).T @ Yt) < 1e-12


def test_floating_cut_has_nq_different_from_nv():
    chain = CASES["psp3-floating"]().chain
    assert chain.nq != chain.nv
    chain = CASES["floating-rod"]().chain
    assert chain.nq != chain.nv


def test_names_follow_pinocchios_order(case):
    chain = case.chain
    names = noc.parameter_names(chain)
    bodies = list(chain.model.names)[1:]
    assert len(names) == 10 * len(bodies)
    assert names[:10] == [f"{bodies[0]}.{p}" for p in
                          ("m", "mx", "my", "mz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")]
    with_f = noc.parameter_names(chain, friction=True)
    assert with_f[: len(names)] == names
    a0 = chain.actuated[0]
    assert with_f[len(names):len(names) + 2] == [f"{a0}.fv", f"{a0}.fc"]
    assert len(with_f) == len(names) + 2 * chain.na


def test_parameters_are_pinocchios_dynamic_parameters():
    chain = CASES["psp3-spherical"]().chain
    theta = noc.parameters(chain)
    names = noc.parameter_names(chain)
    m = chain.model
    for j in range(1, m.njoints):
        inertia = m.inertias[j]
        block = theta[10 * (j - 1):10 * j]
        assert block[0] == inertia.mass
        assert np.allclose(block[1:4], inertia.mass * inertia.lever, rtol=0, atol=1e-15)
        # the inertia about the body frame's origin: I_c + m (|c|^2 1 - c c^T)
        c = inertia.lever
        I_o = inertia.inertia + inertia.mass * (c @ c * np.eye(3) - np.outer(c, c))
        assert np.allclose(block[[4, 6, 9]], np.diag(I_o), rtol=0, atol=1e-15)
        assert np.allclose(block[[5, 7, 8]], I_o[[0, 0, 1], [1, 2, 2]], rtol=0, atol=1e-15)
    assert theta[names.index("b1.m")] == 1.0  # the platform, on b1 in the spherical cut
    assert theta[names.index("a2.m")] == 0.5  # a slider
    assert theta[names.index("theta1.m")] == 0.0  # a massless spherical-joint link


def test_friction_entries_and_passive_friction_refused():
    chain = CASES["psp3-spherical"]().chain
    fric = noc.Friction(viscous={"a2": 3.0}, coulomb={"a3": 0.5})
    theta = noc.parameters(chain, friction=fric)
    p = 10 * (chain.model.njoints - 1)
    assert theta[p:].tolist() == [0.0, 0.0, 3.0, 0.0, 0.0, 0.5]
    assert noc.parameters(chain, friction=noc.Friction()).tolist()[p:] == [0.0] * 6
    with pytest.raises(noc.InvalidChain, match="passive joint.*b2"):
        noc.parameters(chain, friction=noc.Friction(viscous={"b2": 1.0}))
    with pytest.raises(noc.ShapeError, match="noc.Friction"):
        noc.parameters(chain, friction={"a1": 1.0})
    with pytest.raises(noc.UnknownName):
        noc.parameters(chain, friction=noc.Friction(viscous={"nope": 1.0}))


def test_friction_columns_are_velocity_and_its_sign():
    case = CASES["fivebar-weld"]()
    chain = case.chain
    qa, dqa, ddqa = case.sample(5)
    dqa[1, 0] = 0.0
    Y = noc.regressor(chain, qa, dqa, ddqa, friction=True, q_guess=case.guess)
    F = Y[:, :, -4:]
    assert np.array_equal(F[:, 0, 0], dqa[:, 0]) and np.array_equal(F[:, 1, 2], dqa[:, 1])
    assert np.array_equal(F[:, 0, 1], np.sign(dqa[:, 0])) and F[1, 0, 1] == 0.0
    assert np.array_equal(F[:, 1, 3], np.sign(dqa[:, 1]))
    assert not F[:, 0, 2:].any() and not F[:, 1, :2].any()


def test_with_parameters_changes_forces_as_the_regressor_says(case):
    chain = case.chain
    qa, dqa, ddqa = case.sample(6)
    theta = noc.parameters(chain)
    before = [chain.model.inertias[j].copy() for j in range(1, chain.model.njoints)]
    rng = np.random.default_rng(5)
    # a change of every parameter that keeps massless bodies massless (m = 0 -> m c = 0)
    delta = rng.normal(size=theta.size) * np.maximum(np.abs(theta), 0.05)
    for j in range(chain.model.njoints - 1):
        if theta[10 * j] == 0.0:
            delta[10 * j:10 * j + 4] = 0.0
    new = noc.with_parameters(chain, theta + delta)
    assert new is not chain
    assert np.allclose(noc.parameters(new), theta + delta, rtol=1e-13, atol=1e-15)
    Y = noc.regressor(chain, qa, dqa, ddqa, q_guess=case.guess)
    tau = noc.inverse_dynamics(chain, qa, dqa, ddqa, q_guess=case.guess)
    tau_new = noc.inverse_dynamics(new, qa, dqa, ddqa, q_guess=case.guess)
    assert rel(tau_new - tau, Y @ delta) < 1e-10
    # the paper's literal form reads the centre-of-mass frames: they follow the new inertias
    tau_lit = noc.inverse_dynamics(new, qa, dqa, ddqa, q_guess=case.guess, method="noc")
    assert rel(tau_lit, tau_new) < 1e-10
    # the chain given is untouched
    assert np.array_equal(noc.parameters(chain), theta)
    after = [chain.model.inertias[j] for j in range(1, chain.model.njoints)]
    assert all(a == b for a, b in zip(before, after, strict=True))
    assert rel(noc.inverse_dynamics(chain, qa, dqa, ddqa, q_guess=case.guess), tau) == 0.0


def test_with_parameters_ignores_friction_and_refuses_bad_theta():
    chain = CASES["psp3-spherical"]().chain
    fric = noc.Friction(viscous={"a1": 2.0})
    theta = noc.parameters(chain, friction=fric)
    new = noc.with_parameters(chain, theta)
    assert np.array_equal(noc.parameters(new), noc.parameters(chain))
    with pytest.raises(noc.ShapeError, match=r"theta must be of shape \(90,\) or \(96,\)"):
        noc.with_parameters(chain, theta[:-1])
    bad = theta.copy()
    bad[3] = np.nan
    with pytest.raises(noc.ShapeError, match="a1.mz"):
        noc.with_parameters(chain, bad)
    bad = noc.parameters(chain)
    names = noc.parameter_names(chain)
    bad[names.index("theta1.mx")] = 0.1  # a first moment on a massless body
    with pytest.raises(noc.ShapeError, match="theta1"):
        noc.with_parameters(chain, bad)
    with pytest.raises(noc.InvalidChain):
        noc.with_parameters("chain", theta)


def test_regressor_errors_name_the_sample():
    case = CASES["psp3-spherical"]()
    qa, dqa, ddqa = case.sample(5)
    qa[2, 1] = np.nan
    with pytest.raises(noc.ShapeError, match="sample 2"):
        noc.regressor(case.chain, qa, dqa, ddqa)
    with pytest.raises(noc.ShapeError, match=r"\(3,\) or \(N, 3\)"):
        noc.regressor(case.chain, qa[:, :2], dqa, ddqa)
    with pytest.raises(noc.ShapeError):
        noc.regressor(case.chain, case.sample(5)[0], dqa[:4], ddqa[:4])


def test_overflowing_inputs_are_refused_and_named():
    case = CASES["psp3-spherical"]()
    qa, dqa, ddqa = case.sample(4)
    dqa[2] = 1e200  # finite, but its square overflows
    with pytest.raises(noc.ShapeError, match="sample 2: .*overflow") as info:
        noc.regressor(case.chain, qa, dqa, ddqa)
    assert info.value.sample == 2
    with pytest.raises(noc.ShapeError, match="overflow"):
        noc.regressor(case.chain, qa[2], dqa[2], ddqa[2])
