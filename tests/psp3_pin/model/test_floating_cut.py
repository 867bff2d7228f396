"""The floating cut of the 3-PSP: the platform as a free body (nq = 13, nv = 12).

The three spherical joints are cut, the platform hangs on a free-flyer, three point closures join
collar i to slider i. Checked: the model, the closed-form completion (q on the Lie group, the
free-flyer's local velocity and its derivative, by finite differences with pin.difference),
agreement with the generic complement and with Newton, and the dynamics against the spherical and
platform cuts and Pinocchio's constraintDynamics.
"""

import numpy as np
import pinocchio as pin
import pytest
from common import rel

import noc
from psp3_pin.model._urdf import committed_urdf_path
from psp3_pin.robot import FREE_FLYER
from psp3_pin.trajectories import aggressive, seed

CUT = "floating"


def ff_slices(model):
    joint = model.joints[model.getJointId(FREE_FLYER)]
    return slice(joint.idx_q, joint.idx_q + 7), slice(joint.idx_v, joint.idx_v + 6)


# ----------------------------------------------------------------------------- the model


def test_model_sizes_joints_and_closures(robot):
    model = robot.model(CUT)
    assert (model.nq, model.nv, model.njoints) == (13, 12, 8)
    assert set(model.names[1:]) == {"a1", "a2", "a3", FREE_FLYER, "b1", "b2", "b3"}
    ff = model.joints[model.getJointId(FREE_FLYER)]
    assert ff.shortname() == "JointModelFreeFlyer" and (ff.nq, ff.nv) == (7, 6)
    assert model.parents[model.getJointId(FREE_FLYER)] == 0
    assert model.jointPlacements[model.getJointId(FREE_FLYER)].isIdentity()
    for i in (1, 2, 3):
        assert model.parents[model.getJointId(f"b{i}")] == model.getJointId(FREE_FLYER)
    closures = robot.closures(CUT)
    assert [(c.frame1, c.frame2, c.kind) for c in closures] == [
        (f"loop_{i}_point_1", f"loop_{i}_point_2", "point") for i in (1, 2, 3)]
    chain = robot.chain(CUT)
    assert (chain.nq, chain.nv, chain.nc, chain.na) == (13, 12, 9, 3)
    assert chain.actuated == ("a1", "a2", "a3")
    b1 = chain.model.joints[chain.model.getJointId("b1")]
    assert b1.idx_q == b1.idx_v + 1  # q and v indices differ after the flyer
    assert chain.velocity_names[3:9] == [f"{FREE_FLYER}[{k}]" for k in range(6)]


def test_pinocchio_reads_the_committed_floating_joint_as_a_free_flyer():
    path = str(committed_urdf_path(CUT))
    model = pin.buildModelFromUrdf(path)
    assert (model.nq, model.nv) == (13, 12)
    assert model.joints[model.getJointId(FREE_FLYER)].shortname() == "JointModelFreeFlyer"
    visual = pin.buildGeomFromUrdf(model, path, pin.GeometryType.VISUAL)
    on_platform = [g for g in visual.geometryObjects if g.name.startswith("platform_")]
    assert len(on_platform) == 4  # hub and three arms move with the free-flyer
    assert {model.names[g.parentJoint] for g in on_platform} == {FREE_FLYER}


def test_masses_and_geometry(robot):
    built = robot.built(CUT)
    model = built.model
    platform = model.inertias[model.getJointId(FREE_FLYER)]
    assert platform.mass == robot.params.platform_mass
    np.testing.assert_array_equal(platform.lever, np.zeros(3))
    np.testing.assert_allclose(platform.inertia, robot.params.inertia_matrix, atol=1e-15)
    for i in (1, 2, 3):
        assert model.inertias[model.getJointId(f"a{i}")].mass == robot.params.slider_mass
        assert model.inertias[model.getJointId(f"b{i}")].mass == 0.0  # massless collars
    assert pin.computeTotalMass(model) == pytest.approx(2.5, abs=1e-15)
    for geometry in (built.visual_model, built.collision_model):
        assert geometry.ngeoms == 17  # like the other cuts: plate, rails, sliders, balls, ...
        on = {model.names[g.parentJoint] for g in geometry.geometryObjects}
        assert on == {"universe", "a1", "a2", "a3", FREE_FLYER, "b1", "b2", "b3"}


# ---------------------------------------------------------------- closed-form completion


@pytest.mark.parametrize("which", ["robot", "nonsym"])
def test_configuration_closes_the_loops_in_pinocchio(which, robot, nonsym, rng):
    r = robot if which == "robot" else nonsym
    z = 0.5 + rng.uniform(-0.05, 0.05, 25)
    theta, phi = np.radians(rng.uniform(-20, 20, (2, 25)))
    pose = r.inverse_kinematics(z, theta, phi)
    q = r.configuration(pose.a, CUT)
    model = r.model(CUT)
    assert q.shape == (25, 13)
    sq, _ = ff_slices(model)
    data = model.createData()
    for k, qk in enumerate(q):
        assert pin.isNormalized(model, qk, 1e-14)
        assert qk[sq][6] >= 0.0  # w >= 0
        pin.framesForwardKinematics(model, data, qk)
        for closure in r.closures(CUT):
            f1, f2 = closure.frame_ids(model)
            assert np.linalg.norm(data.oMf[f1].translation - data.oMf[f2].translation) < 1e-12
        platform = data.oMf[model.getFrameId("platform")]
        np.testing.assert_allclose(platform.translation, pose.position[k], atol=1e-15)
        np.testing.assert_allclose(platform.rotation, pose.rotation[k], atol=1e-15)
    assert np.all(r.closure_residual(q, CUT) < 1e-12)
    single = r.configuration(pose.a[0], CUT)
    assert single.shape == (13,) and np.array_equal(single, q[0])
    values = r.joint_values(r.direct_kinematics(pose.a))  # every cut's joints, the flyer too
    assert values[FREE_FLYER].shape == (25, 7) and values["theta2"].shape == (25,)
    np.testing.assert_array_equal(values[FREE_FLYER], q[:, sq])


def test_state_matches_the_generic_complement(robot, nonsym):
    for r in (robot, nonsym):
        traj = aggressive(r.params).sample(9) if r is robot else seed(r.params).sample(9)
        chain = r.chain(CUT)
        q, dq, ddq = r.state(traj.a, traj.da, traj.dda, CUT)
        assert (q.shape, dq.shape, ddq.shape) == ((9, 13), (9, 12), (9, 12))
        res = noc.inverse_dynamics_result(chain, traj.a, traj.da, traj.dda)
        assert np.abs(q - res.q).max() < 1e-12
        assert rel(dq, res.dq) < 1e-10
        assert rel(ddq, res.ddq) < 1e-9
        for k in range(9):  # dq = L dqa, and the acceleration closes the loops
            comp = noc.complement(chain, q[k])
            assert rel(dq[k], comp.L @ traj.da[k]) < 1e-10
            lhs = comp.Phi @ ddq[k] + noc.drift(chain, q[k], dq[k])
            assert np.abs(lhs).max() < 1e-10
        q1, dq1, ddq1 = r.state(traj.a[3], traj.da[3], traj.dda[3], CUT)
        assert np.array_equal(q1, q[3]) and np.array_equal(dq1, dq[3])
        assert np.array_equal(ddq1, ddq[3])
        assert np.array_equal(r.velocity(traj.a, traj.da, CUT), dq)
        assert np.array_equal(r.acceleration(traj.a, traj.da, traj.dda, CUT), ddq)


def test_free_flyer_velocity_is_the_local_twist(robot):
    """dq of the flyer is [R^T dP; R^T omega]: Pinocchio's frame velocities confirm it."""
    traj = aggressive(robot.params).sample(7)
    model = robot.model(CUT)
    data = model.createData()
    q, dq, ddq = robot.state(traj.a, traj.da, traj.dda, CUT)
    pose = robot.direct_kinematics(traj.a)
    from psp3_pin.kinematics import rates_from_actuated

    rates = rates_from_actuated(robot.params, pose, traj.da, traj.dda)
    fid = model.getFrameId("platform")
    for k in range(7):
        pin.forwardKinematics(model, data, q[k], dq[k], ddq[k])
        v = pin.getFrameVelocity(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        a = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        np.testing.assert_allclose(v.linear, rates.velocity[k], atol=1e-13)
        np.testing.assert_allclose(v.angular, rates.angular_velocity[k], atol=1e-13)
        np.testing.assert_allclose(a.linear, rates.acceleration[k], atol=1e-12)
        np.testing.assert_allclose(a.angular, rates.angular_acceleration[k], atol=1e-12)


def test_free_flyer_rates_match_finite_differences_on_the_lie_group(robot):
    """dq from pin.difference of q(t); ddq = d/dt of the local twist (not R^T ddP)."""
    law = aggressive(robot.params)
    model = robot.model(CUT)
    sq, sv = ff_slices(model)
    h = 1e-4
    for t0 in (0.37, 1.21):
        traj = law.evaluate(t0 + h * np.arange(-2.0, 3.0))
        q, dq, ddq = robot.state(traj.a, traj.da, traj.dda, CUT)

        def d(i, j, q=q):
            return pin.difference(model, q[i], q[j])

        dq_fd = (8 * (d(2, 3) - d(2, 1)) - (d(2, 4) - d(2, 0))) / (12 * h)
        assert np.abs(dq_fd - dq[2]).max() < 1e-9
        # the tangent vector's own time derivative (five-point stencil on the closed form)
        ddq_fd = (8 * (dq[3] - dq[1]) - (dq[4] - dq[0])) / (12 * h)
        assert np.abs(ddq_fd - ddq[2]).max() < 1e-8
        # and the second difference on the group: log(q0^-1 q(t)) = t v + t^2/2 dv/dt + ...
        ddq_2 = (d(2, 3) + d(2, 1)) / h**2
        assert np.abs(ddq_2 - ddq[2]).max() < 1e-5
        # the classical acceleration alone would be wrong by omega_l x v_l
        R = pin.Quaternion(q[2][sq][3:]).matrix()
        pose = robot.direct_kinematics(traj.a[2])
        from psp3_pin.kinematics import rates_from_actuated

        rates = rates_from_actuated(robot.params, pose, traj.da[2], traj.dda[2])
        classical = R.T @ rates.acceleration
        v_l, w_l = dq[2][sv][:3], dq[2][sv][3:]
        np.testing.assert_allclose(ddq[2][sv][:3], classical - np.cross(w_l, v_l), atol=1e-13)
        assert np.abs(classical - ddq_fd[sv][:3]).max() > 1e-2


def test_newton_completion_agrees_with_the_closed_form(robot):
    chain = robot.chain(CUT)
    for law in (seed(robot.params), aggressive(robot.params)):
        for a in law.sample(6).a:
            q_closed = chain.complete(a)
            q_newton = chain.complete(a, chain.q_reference)
            assert np.abs(q_closed - q_newton).max() < 1e-11
            assert np.linalg.norm(pin.difference(chain.model, q_closed, q_newton)) < 1e-11
            assert np.linalg.norm(chain.residual(q_newton)) < 1e-12


def test_newton_normalizes_the_guess(robot):
    chain = robot.chain(CUT)
    sq, _ = ff_slices(chain.model)
    a = aggressive(robot.params).sample(5).a[2]
    guess = chain.q_reference.copy()
    guess[sq.start + 3:sq.stop] *= 2.5  # a quaternion of norm 2.5: the same rotation
    q = chain.complete(a, guess)
    assert np.abs(q - chain.complete(a)).max() < 1e-11
    guess[sq.start + 3:sq.stop] = 0.0
    with pytest.raises(noc.ShapeError, match="non-zero"):
        chain.complete(a, guess)


def test_home_reference_and_static_force(robot):
    chain = robot.chain(CUT)
    sq, _ = ff_slices(chain.model)
    np.testing.assert_allclose(chain.q_reference[sq], [0, 0, 0.5, 0, 0, 0, 1], atol=1e-15)
    a = np.array(robot.params.home_a)
    for method in ("fast", "noc"):
        tau = noc.inverse_dynamics(chain, a, np.zeros(3), np.zeros(3), method=method)
        assert tau == pytest.approx(np.full(3, 8.175), rel=1e-12)


# ------------------------------------------------------------------------------ dynamics


def test_actuator_forces_agree_with_the_other_cuts(robot, motion):
    ref = noc.inverse_dynamics(robot.chain("spherical"), motion.a, motion.da, motion.dda)
    other = noc.inverse_dynamics(robot.chain("platform"), motion.a, motion.da, motion.dda)
    for method in ("fast", "noc"):
        tau = noc.inverse_dynamics(robot.chain(CUT), motion.a, motion.da, motion.dda,
                                   method=method)
        assert rel(tau, ref) < 1e-9 and rel(tau, other) < 1e-9, method


def test_nonsymmetric_robot_agrees_too(nonsym):
    traj = aggressive(nonsym.params).sample(15)
    ref = noc.inverse_dynamics(nonsym.chain("spherical"), traj.a, traj.da, traj.dda)
    tau = noc.inverse_dynamics(nonsym.chain(CUT), traj.a, traj.da, traj.dda, method="noc")
    assert rel(tau, ref) < 1e-9


def test_forward_dynamics_agrees_and_inverts(robot, motion):
    chain = robot.chain(CUT)
    tau = noc.inverse_dynamics(chain, motion.a, motion.da, motion.dda)
    for method in ("fast", "noc"):
        dda = noc.forward_dynamics(chain, motion.a, motion.da, tau, method=method)
        assert rel(dda, motion.dda) < 1e-9
    # the same forces through the other cuts give the same accelerations
    for cut in ("spherical", "platform"):
        dda = noc.forward_dynamics(robot.chain(cut), motion.a, motion.da, tau)
        assert rel(dda, motion.dda) < 1e-9, cut


def test_joint_space_model_agrees_with_the_other_cuts(robot, motion):
    f = noc.joint_space_model(robot.chain(CUT), motion.a, motion.da)
    assert np.all(np.linalg.eigvalsh(f.I) > 0)
    tau = noc.inverse_dynamics(robot.chain(CUT), motion.a, motion.da, motion.dda)
    assert rel(f.tau_a(motion.da, motion.dda), tau) < 1e-9
    for cut in ("spherical", "platform"):
        o = noc.joint_space_model(robot.chain(cut), motion.a, motion.da)
        assert rel(f.I, o.I) < 1e-9, cut
        assert rel(f.tau_g, o.tau_g) < 1e-9, cut
        assert rel(np.einsum("kij,kj->ki", f.C, motion.da),
                   np.einsum("kij,kj->ki", o.C, motion.da)) < 1e-9, cut


def test_constraint_dynamics_reproduces_the_motion(robot, motion):
    check = noc.check_constraint_dynamics(robot.chain(CUT), motion.a, motion.da, motion.dda)
    assert check.ok(1e-9), (check.acceleration_error.max(), check.force_error.max())
    assert set(check.regularized) == {"b1", "b2", "b3"}  # the massless collars
    assert check.ddq_pinocchio.shape == (41, 12)


def test_closure_forces_match_the_spherical_cut(robot, motion):
    """Collar i's point force from slider i is one physical force in both cuts (i = 2, 3)."""
    sph = noc.inverse_dynamics_result(robot.chain("spherical"), motion.a, motion.da,
                                      motion.dda)
    flo = noc.inverse_dynamics_result(robot.chain(CUT), motion.a, motion.da, motion.dda)
    for k_sph, k_flo in ((0, 1), (1, 2)):
        assert rel(flo.closure_force(k_flo), sph.closure_force(k_sph)) < 1e-9
    assert flo.constraint_residual().max() < 1e-10


def test_matrices_normalize_the_free_flyer_quaternion(robot):
    chain = robot.chain(CUT)
    q = robot.configuration(np.array([0.52, 0.47, 0.5]), CUT)
    bad = q.copy()
    quaternion = slice(ff_slices(chain.model)[0].start + 3, ff_slices(chain.model)[0].stop)
    bad[quaternion] *= 2.0  # a quaternion that is not unit length
    for fn in (noc.L, noc.T, noc.K, noc.M, noc.Phi):
        assert np.abs(fn(chain, bad) - fn(chain, q)).max() < 1e-12
