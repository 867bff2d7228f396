"""Redundant actuation (issue 24, item 3): more actuated joints than the motions they drive.

The planar five-bar of tests/fivebar.py (point closure) with a third actuator on ``elbow1``:
2 degrees of freedom, 3 actuators, 1 internal-force direction. The motion is made consistent
by the same five-bar with two actuators. The forces are checked against a direct
least-squares solve of (S B)^T tau_a = B^T (M ddq + h) (B from numpy's SVD of {B}'s Phi),
against Pinocchio's constraintDynamics, and the internal force by finite differences of the
forward dynamics (it changes no motion). Inconsistent inputs are refused by how much.
"""

import fivebar
import numpy as np
import pinocchio as pin
import pytest

import noc

TOL = 1e-9
QA = np.array([-1.2, -2.0])
T = np.linspace(0.0, 1.0, 9)
ACT = ["crank1", "crank2", "elbow1"]


def rel(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.abs(a - b).max(initial=0.0) / max(np.abs(b).max(initial=0.0), 1.0))


@pytest.fixture(scope="module")
def chains():
    m = fivebar.model("point")
    q = fivebar.configuration(m, QA)
    return (noc.ClosedChain(m, noc.find_closures(m), ACT, q_reference=q),
            noc.ClosedChain(m, noc.find_closures(m), fivebar.ACTUATED, q_reference=q))


@pytest.fixture(scope="module")
def motion(chains):
    """A consistent motion of the three actuators, from the two-actuator five-bar."""
    red, two = chains
    qa2 = QA + 0.3 * np.column_stack([np.sin(T), np.sin(2 * T)])
    dqa2 = 0.3 * np.column_stack([np.cos(T), 2 * np.cos(2 * T)])
    ddqa2 = -0.3 * np.column_stack([np.sin(T), 4 * np.sin(2 * T)])
    r = noc.inverse_dynamics_result(two, qa2, dqa2, ddqa2)
    j = two.model.joints[two.model.getJointId("elbow1")]
    return (np.column_stack([qa2, r.q[:, j.idx_q]]), np.column_stack([dqa2, r.dq[:, j.idx_v]]),
            np.column_stack([ddqa2, r.ddq[:, j.idx_v]]))


def direct(chain, q, dq, ddq, weights=None):
    """The least (weighted) norm tau_a of (S B)^T tau = B^T rnea, by numpy's lstsq."""
    Phi = noc.Phi(chain, q)
    _, s, Vt = np.linalg.svd(Phi)
    rank = int(np.count_nonzero(s > 1e-10 * s[0]))
    B = Vt[rank:].T
    w = pin.rnea(chain.model, chain.model.createData(), q, dq, ddq)
    D = np.ones(chain.na) if weights is None else 1.0 / np.sqrt(weights)
    t = np.linalg.lstsq(B[chain.idx_a].T * D, B.T @ w, rcond=1e-10)[0]
    return D * t


def test_the_chain_is_accepted_with_one_internal_force(chains):
    red, _ = chains
    assert (red.dof, red.idle, red.internal_forces) == (2, (), 1)


def test_the_forces_are_the_least_norm_solution(chains, motion):
    red, two = chains
    res = noc.inverse_dynamics_result(red, *motion)
    assert res.internal_forces.shape == (len(T), 3, 1)
    for k in range(len(T)):
        assert rel(res.tau_a[k], direct(red, res.q[k], res.dq[k], res.ddq[k])) < TOL
        # least norm: orthogonal to the internal-force direction
        assert abs(res.tau_a[k] @ res.internal_forces[k, :, 0]) < 1e-9 * np.abs(res.tau_a[k]).max()
    # the same motion as the two-actuator five-bar: the same power
    r2 = noc.inverse_dynamics_result(two, motion[0][:, :2], motion[1][:, :2], motion[2][:, :2])
    assert rel(np.einsum("ij,ij->i", res.tau_a, motion[1]),
               np.einsum("ij,ij->i", r2.tau_a, motion[1][:, :2])) < TOL
    assert noc.check_constraint_dynamics(red, *motion).ok()


def test_a_planted_force_fault_fails_the_check(chains, motion):
    red, _ = chains
    qa, dqa, ddqa = (x[2] for x in motion)
    tau = noc.inverse_dynamics(red, qa, dqa, ddqa)
    wrong = tau + np.array([0.0, 1e-3, 0.0])
    assert not noc.check_constraint_dynamics(red, qa, dqa, ddqa, tau_a=wrong).ok()
    assert noc.check_constraint_dynamics(red, qa, dqa, ddqa, tau_a=tau).ok()


def test_weights(chains, motion):
    red, _ = chains
    qa, dqa, ddqa = (x[3] for x in motion)
    w = np.array([1.0, 10.0, 0.1])
    res = noc.inverse_dynamics_result(red, qa, dqa, ddqa, actuator_weights=w)
    assert rel(res.tau_a, direct(red, res.q, res.dq, res.ddq, w)) < TOL
    plain = noc.inverse_dynamics(red, qa, dqa, ddqa)
    assert np.abs(res.tau_a - plain).max() > 1e-3
    # both produce the motion: they differ by an internal force
    E = res.internal_forces[:, 0]
    gap = res.tau_a - plain
    assert rel(gap - E * (E @ gap), np.zeros(3)) < 1e-9
    # (the closure forces differ from the unweighted ones: only the motion is compared)
    assert noc.check_constraint_dynamics(red, qa, dqa, ddqa,
                                         tau_a=res.tau_a).acceleration_error.max() < TOL
    for bad in ([1.0, -1.0, 1.0], [1.0, 1.0], [1.0, np.nan, 1.0]):
        with pytest.raises(noc.ShapeError, match="actuator_weights"):
            noc.inverse_dynamics(red, qa, dqa, ddqa, actuator_weights=bad)


def test_an_internal_force_changes_no_motion(chains, motion):
    red, _ = chains
    qa, dqa, ddqa = motion
    res = noc.inverse_dynamics_result(red, qa, dqa, ddqa)
    for c in (0.0, 7.0, -40.0):
        tau = res.tau_a + c * res.internal_forces[:, :, 0]
        assert rel(noc.forward_dynamics(red, qa, dqa, tau), ddqa) < TOL
    # planted fault: a force outside the internal direction does change the motion
    other = res.tau_a + 7.0 * np.array([1.0, 0.0, 0.0])
    assert rel(noc.forward_dynamics(red, qa, dqa, other), ddqa) > 1e-3



def test_finite_differences_of_the_motion_under_an_internal_force(chains):
    # the accelerations under tau_a + c E are the rates of the velocities of the motion
    red, two = chains
    h = 1e-5
    t = np.array([0.4 - h, 0.4, 0.4 + h])
    qa2 = QA + 0.3 * np.column_stack([np.sin(t), np.sin(2 * t)])
    dqa2 = 0.3 * np.column_stack([np.cos(t), 2 * np.cos(2 * t)])
    ddqa2 = -0.3 * np.column_stack([np.sin(t), 4 * np.sin(2 * t)])
    r = noc.inverse_dynamics_result(two, qa2, dqa2, ddqa2)
    j = two.model.joints[two.model.getJointId("elbow1")]
    qa = np.column_stack([qa2, r.q[:, j.idx_q]])
    dqa = np.column_stack([dqa2, r.dq[:, j.idx_v]])
    ddqa = np.column_stack([ddqa2, r.ddq[:, j.idx_v]])
    res = noc.inverse_dynamics_result(red, qa[1], dqa[1], ddqa[1])
    tau = res.tau_a + 12.0 * res.internal_forces[:, 0]
    fd = (dqa[2] - dqa[0]) / (2 * h)
    assert rel(noc.forward_dynamics(red, qa[1], dqa[1], tau), fd) < 1e-6


@pytest.mark.parametrize("what", ["qa", "dqa", "ddqa"])
def test_inconsistent_inputs_are_refused_by_how_much(chains, motion, what):
    red, _ = chains
    qa, dqa, ddqa = (x.copy() for x in motion)
    {"qa": qa, "dqa": dqa, "ddqa": ddqa}[what][5, 2] += 1e-3
    with pytest.raises(noc.InconsistentActuation) as info:
        noc.inverse_dynamics(red, qa, dqa, ddqa)
    err = info.value
    assert err.what == what and err.sample == 5 and err.gap > 1e-5
    assert str(err).startswith(f"sample 5: the redundantly actuated {what} do not keep")
    # a disagreement at round-off is accepted
    qa, dqa, ddqa = (x.copy() for x in motion)
    {"qa": qa, "dqa": dqa, "ddqa": ddqa}[what][5, 2] += 1e-13
    noc.inverse_dynamics(red, qa, dqa, ddqa)


def test_the_literal_method_and_the_joint_space_model_are_refused(chains, motion):
    red, _ = chains
    qa, dqa, ddqa = (x[0] for x in motion)
    with pytest.raises(noc.InvalidChain, match="method='fast'"):
        noc.inverse_dynamics(red, qa, dqa, ddqa, method="noc")
    with pytest.raises(noc.InvalidChain, match="joint-space model"):
        noc.joint_space_model(red, qa, dqa)
