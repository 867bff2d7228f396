"""The independent reference of ``_reference.py`` itself: it passes a right result and fails
every planted fault (a force off by 1e-6 relative, a wrong acceleration, an open loop, a
velocity that breaks the closure, a wrong prescribed acceleration), its second judge (the
equations of motion by Pinocchio's M, h and J, the closures' accelerations) too, and refuses
what it cannot judge."""

from __future__ import annotations

import dataclasses

import fivebar
import numpy as np
import pinocchio as pin
import pytest
from _files import MECHANISMS, independent, smooth_motion
from _reference import (
    ReferenceUnavailable,
    check_inverse_dynamics,
    check_result,
    constraint_jacobian,
    constraints,
    kkt_inverse_dynamics,
)

import noc

QA5 = np.array([1.7, 1.3])  # a pose of the five-bar away from its singularities


@pytest.fixture(scope="module", params=["weld", "point"])
def solved(request):
    m = fivebar.model(request.param)
    chain = noc.ClosedChain(m, noc.find_closures(m), fivebar.ACTUATED,
                            q_reference=fivebar.configuration(m, QA5))
    qa, dqa, ddqa = smooth_motion(QA5, n=8, amplitude=0.1)
    return noc.inverse_dynamics_result(chain, qa, dqa, ddqa), ddqa


def test_a_right_result_passes(solved):
    res, ddqa = solved
    check = check_result(res, ddqa)
    assert check.failures() == []
    assert check.max_error() < 1e-12
    assert np.max(check.position_residual) < 1e-12
    assert np.max(check.velocity_residual) < 1e-12


def test_a_force_off_by_1e_6_relative_fails(solved):
    res, ddqa = solved
    bad = dataclasses.replace(res, tau_a=res.tau_a * (1 + 1e-6))
    failures = check_result(bad, ddqa).failures()
    assert [f.split(":")[0] for f in failures] == [
        "acceleration error vs constraintDynamics", "equations of motion by Pinocchio's M, h and J"]


def test_one_wrong_passive_acceleration_fails(solved):
    res, ddqa = solved
    ddq = res.ddq.copy()
    passive = [j for j in range(res.chain.nv) if j not in res.chain.idx_a][0]
    ddq[3, passive] += 1e-7 * max(1.0, np.linalg.norm(ddq[3]))
    failures = check_result(dataclasses.replace(res, ddq=ddq), ddqa).failures()
    assert failures[0].startswith("acceleration error")
    assert failures and all("(sample 3)" in f for f in failures)


def test_a_wrong_prescribed_acceleration_fails(solved):
    res, ddqa = solved
    failures = check_result(res, ddqa + 1e-6).failures()
    assert failures and failures[0].startswith("prescribed ddqa")


def test_an_open_loop_and_a_breaking_velocity_fail(solved):
    res, ddqa = solved
    m = res.chain.model
    q = res.q.copy()
    q[:, m.joints[m.getJointId("elbow1")].idx_q] += 1e-6
    assert any(f.startswith("closure residual of q")
               for f in check_result(dataclasses.replace(res, q=q), ddqa).failures())
    dq = res.dq.copy()
    dq[:, m.joints[m.getJointId("elbow1")].idx_v] += 1e-6
    assert any(f.startswith("closure residual of dq")
               for f in check_result(dataclasses.replace(res, dq=dq), ddqa).failures())


def test_pinocchios_equations_alone_see_a_force_and_a_spin_with_inertia():
    """The second judge, without constraintDynamics: on the knee (a rod with two ball ends, its
    spin with inertia), a force off by 1e-6 relative and a spin acceleration off by 1e-2
    rad/s^2 (the rod's inertia about its line is about 1e-6 of the forces' scale: this judge
    weighs an acceleration by its inertia, constraintDynamics's comparison sees 1e-7) fail
    the equations of motion by Pinocchio's M, h and J; the spin keeps the closures (their
    relative accelerations stay zero), a wrong passive acceleration does not."""
    chain = noc.chain_from_urdf(MECHANISMS / "knee" / "robot.urdf",
                                closures=MECHANISMS / "knee" / "robot.yaml")
    qa, dqa, ddqa = smooth_motion(chain.qa_of(chain.q_reference), n=6, amplitude=0.05)
    res = noc.inverse_dynamics_result(chain, qa, dqa, ddqa)
    model, closures, motors = independent(MECHANISMS / "knee")

    def judged(ddq, tau_a):
        return check_inverse_dynamics(model, closures, motors, res.q, res.dq, ddq, tau_a, ddqa)

    good = judged(res.ddq, res.tau_a)
    assert good.failures() == [] and np.max(good.dynamics_residual) < 1e-12
    assert np.max(good.acceleration_residual) < 1e-12
    assert np.min(judged(res.ddq, res.tau_a * (1 + 1e-6)).dynamics_residual) > 1e-9
    _, cms, cds = constraints(model, closures)
    S = np.zeros((len(motors), model.nv))
    for r, m in enumerate(motors):
        S[r, model.joints[model.getJointId(m)].idx_v] = 1.0
    spins = np.empty_like(res.ddq)  # the spin at each sample: null([J; S]), by Pinocchio
    for k, q in enumerate(res.q):
        J = constraint_jacobian(model, model.createData(), q, cms, cds)
        spins[k] = np.linalg.svd(np.vstack([J, S]))[2][-1]
    bad = judged(res.ddq + 1e-2 * spins, res.tau_a)
    assert np.min(bad.dynamics_residual) > 1e-9 and np.max(bad.acceleration_residual) < 1e-12
    passive = res.ddq.copy()
    passive[:, chain.idx_u[0]] += 1e-6
    assert np.min(judged(passive, res.tau_a).acceleration_residual) > 1e-9


def test_an_unsettled_reference_fails(solved):
    res, ddqa = solved
    check = dataclasses.replace(check_result(res, ddqa), settling=np.array([0.0, 1e-9]))
    assert check.failures() == ["the reference's own precision (constraintDynamics at two "
                                "proximal mu): 1.000e-09 > 5e-10 (sample 1)"]


def test_a_motion_without_inertia_is_left_out_of_the_comparison_and_only_it():
    """The knee of tests/noc/fixtures/mechanisms with a rod of no inertia about its own axis:
    its spin (the idle motion) has no acceleration law. The reference compares modulo it (any
    spin acceleration passes), and still sees a force off by 1e-6."""
    model, closures, motors = independent(MECHANISMS / "knee")
    rod = model.getJointId("ball_top_z")
    inertia = model.inertias[rod]
    model.inertias[rod] = pin.Inertia(inertia.mass, inertia.lever,
                                      np.diag([*np.diag(inertia.inertia)[:2], 0.0]))
    q = pin.neutral(model)
    _, cms, cds = constraints(model, closures)
    J = constraint_jacobian(model, model.createData(), q, cms, cds)
    _, s, vt = np.linalg.svd(J)
    dq = vt[np.sum(s > 1e-10 * s[0]):].T @ np.array([0.3, -0.2, 0.0])
    ddq, tau_a = kkt_inverse_dynamics(model, closures, motors, q, dq, np.array([1.0, -0.5]))
    check = check_inverse_dynamics(model, closures, motors, q, dq, ddq, tau_a)
    assert check.undetermined.tolist() == [1] and check.failures() == []
    spin = np.zeros(model.nv)
    spin[model.joints[rod].idx_v] = 1.0  # the idle motion: the rod about its axis, ...
    spin[model.joints[model.getJointId("ball_bottom_z")].idx_v] = -1.0  # ... the cup still
    assert np.linalg.norm(J @ spin) < 1e-12
    assert check_inverse_dynamics(model, closures, motors, q, dq, ddq + 5.0 * spin,
                                  tau_a).failures() == []
    assert check_inverse_dynamics(model, closures, motors, q, dq, ddq,
                                  tau_a * (1 + 1e-6)).failures() != []


def test_nan_fails():
    nan = np.array([np.nan])
    check = dataclasses.replace(check_inverse_dynamics(
        pin.buildSampleModelManipulator(), [], [], pin.neutral(pin.buildSampleModelManipulator()),
        np.zeros(6), np.zeros(6), np.zeros(0)), position_residual=nan)
    assert not check.ok()


def test_it_refuses_what_it_cannot_judge(solved):
    res, _ = solved
    m = res.chain.model
    with pytest.raises(ReferenceUnavailable, match="point and weld"):
        check_inverse_dynamics(m, [("a", "b", "revolute")], [], res.q, res.dq, res.ddq,
                               res.tau_a)
    with pytest.raises(ReferenceUnavailable, match="point and weld"):
        check_inverse_dynamics(m, [noc.JointCoupling("elbow1", "elbow2")], [], res.q, res.dq,
                               res.ddq, res.tau_a)
    with pytest.raises(ReferenceUnavailable, match="not in the model"):
        check_inverse_dynamics(m, [], ["nope"], res.q, res.dq, res.ddq, res.tau_a)
    massless = pin.Model(m)
    for j in range(1, massless.njoints):
        massless.inertias[j] = pin.Inertia.Zero()
    with pytest.raises(ReferenceUnavailable, match="degenerate|NaN"):
        check_inverse_dynamics(massless, res.chain.closures, res.chain.actuated, res.q, res.dq,
                               res.ddq, res.tau_a)
