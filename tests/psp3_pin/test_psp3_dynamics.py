"""Dynamics of the 3-PSP through the noc layer, checked by independent routes.

Identities from the mechanism: the static home force, the vertical momentum balance (the rails
take no force along z), the work-energy balance, the two cuts agreeing, the paper's literal NOC
form against L^T rnea, and Pinocchio's constraintDynamics reproducing the motion.
"""

import numpy as np
import pytest
from common import rel
from scipy.integrate import cumulative_simpson

import noc
from psp3_pin.trajectories import aggressive, seed

G = 9.81


def test_static_home_force_is_a_third_of_the_weight_plus_the_slider(robot):
    a = np.array(robot.params.home_a)
    for cut in ("spherical", "platform"):
        for method in ("fast", "noc"):
            tau = noc.inverse_dynamics(robot.chain(cut), a, np.zeros(3), np.zeros(3),
                                       method=method)
            assert tau == pytest.approx(np.full(3, (0.5 + 1.0 / 3.0) * G), rel=1e-12)
            assert tau == pytest.approx(np.full(3, 8.175), rel=1e-12)


@pytest.mark.parametrize("which", ["robot", "nonsym"])
def test_cuts_and_methods_agree(which, robot, nonsym, motion):
    r = robot if which == "robot" else nonsym
    if which == "nonsym":
        # the same time law around the non-symmetric robot's own home
        motion = seed(r.params).sample(21)
    taus = {}
    for cut in ("spherical", "platform"):
        for method in ("fast", "noc"):
            taus[cut, method] = noc.inverse_dynamics(r.chain(cut), motion.a, motion.da,
                                                     motion.dda, method=method)
    ref = taus["spherical", "fast"]
    for key, tau in taus.items():
        assert rel(tau, ref) < 1e-10, key


def test_vertical_momentum_balance(robot, motion):
    p = robot.params
    tau = noc.inverse_dynamics(robot.chain("spherical"), motion.a, motion.da, motion.dda)
    pose = robot.direct_kinematics(motion.a)
    from psp3_pin.kinematics import rates_from_actuated

    zdd = rates_from_actuated(p, pose, motion.da, motion.dda).acceleration[:, 2]
    expected = ((3 * p.slider_mass + p.platform_mass) * G
                + p.slider_mass * motion.dda.sum(axis=1) + p.platform_mass * zdd)
    assert rel(tau.sum(axis=1), expected) < 1e-12


def test_work_equals_energy_change_on_the_aggressive_motion(robot):
    traj = aggressive(robot.params).sample(4001)
    chain = robot.chain("spherical")
    res = noc.inverse_dynamics_result(chain, traj.a, traj.da, traj.dda)
    power = np.einsum("ij,ij->i", res.tau_a, traj.da)
    energy = np.array([sum(noc.energy(chain, q, dq)) for q, dq in zip(res.q, res.dq, strict=True)])
    # at every sample, not only at the end: the motion is periodic over 2 s, so the total
    # work and the total energy change both vanish and would prove nothing
    work = cumulative_simpson(power, x=traj.t, initial=0.0)
    scale = np.abs(power).max() * traj.t[-1]
    assert np.abs(work - (energy - energy[0])).max() / scale < 1e-9
    assert np.abs(energy - energy[0]).max() / scale > 1e-2  # the energy does change
    # and the same at every instant, with dE/dt by a five-point stencil on the samples
    h = traj.t[1] - traj.t[0]
    dE = (energy[:-4] - 8 * energy[1:-3] + 8 * energy[3:-1] - energy[4:]) / (12 * h)
    assert np.abs(dE - power[2:-2]).max() / np.abs(power).max() < 1e-7


def test_constraint_dynamics_reproduces_the_motion(robot, motion):
    for cut in ("spherical", "platform"):
        check = noc.check_constraint_dynamics(robot.chain(cut), motion.a, motion.da, motion.dda)
        assert check.ok(1e-9), (cut, check.acceleration_error.max(), check.force_error.max())
        if cut == "platform":
            assert set(check.regularized) == {"theta2", "phi2", "lambda2", "b2", "theta3",
                                              "phi3", "lambda3", "b3"}
        else:  # the collars of legs 2 and 3 are massless leaves of the spherical cut's tree
            assert set(check.regularized) == {"b2", "b3"}


def test_closure_forces_agree_between_cuts_where_they_mean_the_same(robot, motion):
    """The spherical cut's point forces equal the force each collar takes from its slider."""
    sph = noc.inverse_dynamics_result(robot.chain("spherical"), motion.a, motion.da,
                                      motion.dda)
    # force on collar i (frame1, platform side) from slider i; the slider's own balance along
    # the rail: m_s (a_i'' + g) = F_i - lambda_z  (the rail carries x and y)
    for k, i in enumerate((1, 2)):
        lam = sph.closure_force(k)
        m_s = robot.params.slider_mass
        assert rel(-lam[:, 2], m_s * (motion.dda[:, i] + G) - sph.tau_a[:, i]) < 1e-10


def test_forward_dynamics_inverts_inverse_dynamics(robot, motion):
    for cut in ("spherical", "platform"):
        chain = robot.chain(cut)
        tau = noc.inverse_dynamics(chain, motion.a, motion.da, motion.dda)
        for method in ("fast", "noc"):
            dda = noc.forward_dynamics(chain, motion.a, motion.da, tau, method=method)
            assert rel(dda, motion.dda) < 1e-9


def test_joint_space_model(robot):
    traj = aggressive(robot.params).sample(11)
    for cut in ("spherical", "platform"):
        chain = robot.chain(cut)
        jsm = noc.joint_space_model(chain, traj.a, traj.da)
        tau = noc.inverse_dynamics(chain, traj.a, traj.da, traj.dda)
        assert rel(jsm.tau_a(traj.da, traj.dda), tau) < 1e-10
        assert np.all(np.linalg.eigvalsh(jsm.I) > 0)
        h = 1e-6
        for k in range(0, 11, 5):
            a, da = traj.a[k], traj.da[k]
            Ip = noc.joint_space_model(chain, a + h * da, da).I
            Im = noc.joint_space_model(chain, a - h * da, da).I
            S = (Ip - Im) / (2 * h) - 2 * jsm.C[k]
            assert np.abs(S + S.T).max() < 1e-7 * max(1.0, np.abs(jsm.C[k]).max())


def test_joint_space_models_agree_between_cuts(robot):
    traj = aggressive(robot.params).sample(7)
    a = noc.joint_space_model(robot.chain("spherical"), traj.a, traj.da)
    b = noc.joint_space_model(robot.chain("platform"), traj.a, traj.da)
    assert rel(a.I, b.I) < 1e-10
    assert rel(a.tau_g, b.tau_g) < 1e-10
    # C is not unique in general, but C dqa is
    assert rel(np.einsum("kij,kj->ki", a.C, traj.da), np.einsum("kij,kj->ki", b.C, traj.da)) \
        < 1e-10


def test_closed_form_state_equals_the_generic_complement(robot, nonsym, rng):
    for r in (robot, nonsym):
        traj = aggressive(r.params).sample(9) if r is robot else seed(r.params).sample(9)
        for cut in ("spherical", "platform"):
            chain = r.chain(cut)
            q, dq, ddq = r.state(traj.a, traj.da, traj.dda, cut)
            res = noc.inverse_dynamics_result(chain, traj.a, traj.da, traj.dda)
            assert np.abs(q - res.q).max() < 1e-12
            assert rel(dq, res.dq) < 1e-10
            assert rel(ddq, res.ddq) < 1e-9


def test_newton_completion_agrees_with_the_closed_form(robot):
    traj = aggressive(robot.params).sample(5)
    for cut in ("spherical", "platform"):
        chain = robot.chain(cut)
        for a in traj.a:
            q_closed = chain.complete(a)
            q_newton = chain.complete(a, chain.q_reference)
            assert np.abs(q_closed - q_newton).max() < 1e-11
