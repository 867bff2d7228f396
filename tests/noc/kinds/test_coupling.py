"""noc.JointCoupling: against Pinocchio's mimic joint (linear), energy (polynomial), FD."""

import numpy as np
import pinocchio as pin
import pytest

import noc
from noc.model import kinds

ACTUATED = ["drive", "wrist"]


def rel(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / max(np.max(np.abs(b)), 1.0))


def tree() -> pin.Model:
    """drive (y) -> wrist (x) -> follow (z): three revolutes, the last coupled to the first."""
    m = pin.Model()
    m.gravity = pin.Motion(np.array([0.0, 0.0, -9.81]), np.zeros(3))
    rng = np.random.default_rng(1)
    parent = 0
    for name, joint, offset in (("drive", pin.JointModelRY(), (0, 0, 0.3)),
                                ("wrist", pin.JointModelRX(), (0.4, 0, 0)),
                                ("follow", pin.JointModelRZ(), (0, 0.3, 0))):
        parent = m.addJoint(parent, joint, pin.SE3(np.eye(3), np.array(offset, float)), name)
        A = rng.standard_normal((3, 3))
        m.appendBodyToJoint(parent, pin.Inertia(rng.uniform(0.5, 2.0), rng.uniform(-0.1, 0.1, 3),
                                                0.02 * A @ A.T + 0.01 * np.eye(3)),
                            pin.SE3.Identity())
    return m


def motion(t):
    w = np.array([1.1, 0.7])
    return (np.array([0.3, -0.2]) + 0.4 * np.sin(w * t), 0.4 * w * np.cos(w * t),
            -0.4 * w * w * np.sin(w * t))


def chain(polycoef, offset1=0.0, offset2=0.0):
    coupling = noc.JointCoupling("follow", "drive", polycoef, offset1, offset2)
    return noc.ClosedChain(tree(), [coupling], ACTUATED)


def test_linear_coupling_equals_pinocchios_mimic_joint():
    scaling, offset = 0.7, 0.2
    ch = chain((offset, scaling))
    m = tree()
    mimic = pin.transformJointIntoMimic(m, m.getJointId("drive"), m.getJointId("follow"),
                                        scaling, offset)
    assert mimic.nv == 2
    data = mimic.createData()
    for t in np.linspace(0.0, 4.0, 5):
        qa, dqa, ddqa = motion(t)
        tau = noc.inverse_dynamics(ch, qa, dqa, ddqa)
        assert rel(tau, pin.rnea(mimic, data, qa, dqa, ddqa)) < 1e-9
        s = noc.State.from_actuated(ch, qa, dqa, ddqa)
        assert abs(s.q[2] - (offset + scaling * qa[0])) < 1e-12


def test_polynomial_coupling_balances_power():
    """tau_a . dqa = dE/dt along the exact coupled motion (E kinetic + potential, by Pinocchio)."""
    coef, off1, off2 = (0.1, 0.8, -0.5, 0.3), 0.05, 0.2
    ch = chain(coef, off1, off2)
    m = tree()
    data = m.createData()

    def q_of(t):
        qa = motion(t)[0]
        return np.array([qa[0], qa[1], off1 + np.polynomial.polynomial.polyval(qa[0] - off2, coef)])

    def energy(t, h=1e-5):
        q = q_of(t)
        dq = (q_of(t + h) - q_of(t - h)) / (2 * h)
        return pin.computeKineticEnergy(m, data, q, dq) + pin.computePotentialEnergy(m, data, q)

    for t in (0.3, 1.7, 2.9):
        qa, dqa, ddqa = motion(t)
        tau = noc.inverse_dynamics(ch, qa, dqa, ddqa)
        h = 1e-4
        power = (energy(t + h) - energy(t - h)) / (2 * h)
        assert abs(tau @ dqa - power) < 1e-6 * max(1.0, abs(power))
        s = noc.State.from_actuated(ch, qa, dqa, ddqa)
        assert np.linalg.norm(s.q - q_of(t)) < 1e-12
        assert np.abs(s.Phi @ s.ddq + s.drift()).max() < 1e-12


def test_coupling_rows_phi_drift_by_finite_differences():
    ch = chain((0.1, 0.8, -0.5, 0.3), 0.05, 0.2)
    rng = np.random.default_rng(2)
    q, dq, ddq = rng.standard_normal(3), rng.standard_normal(3), rng.standard_normal(3)
    h = 1e-6
    fd = np.column_stack([(ch.residual(q + h * e) - ch.residual(q - h * e)) / (2 * h)
                          for e in np.eye(3)])
    assert rel(noc.Phi(ch, q), fd) < 1e-8
    s = noc.State(ch, q, dq, ddq)

    def phi_dq(t):
        return noc.Phi(ch, q + t * dq + 0.5 * t * t * ddq) @ (dq + t * ddq)

    h = 1e-5
    assert rel(s.Phi @ ddq + s.drift(), (phi_dq(h) - phi_dq(-h)) / (2 * h)) < 1e-7
    assert rel(s.Phi_dot() @ dq, s.drift()) < 1e-12
    assert ch.closure_row_names == ["c0 coupling force"]
    c = ch.closures[0]
    assert (c.kind, c.size, c.frame1, c.frame2) == ("coupling", 1, "follow", "drive")
    assert noc.JointCoupling("follow").frame2 == "(none)"
    assert "coupling(follow, drive)" in repr(ch)


def test_a_planted_wrong_derivative_fails_the_mimic_comparison(monkeypatch):
    # the fault is planted in the Python rows: this checks the Python path on its own
    # (compare mode would report it as a KernelMismatch with the kernel's own rows)
    monkeypatch.setenv("NOC_KERNEL", "python")
    monkeypatch.setattr(kinds.CouplingRows, "jacobian",
                        lambda self, model, data, q: np.array([[1.0, 0.0, -0.71]]))
    ch = chain((0.2, 0.7))
    m = tree()
    mimic = pin.transformJointIntoMimic(m, 1, 3, 0.7, 0.2)
    qa, dqa, ddqa = motion(0.5)
    try:  # refused (Newton fails on the wrong Jacobian) or wrong
        tau = noc.inverse_dynamics(ch, qa, dqa, ddqa)
    except noc.NocError:
        return
    assert rel(tau, pin.rnea(mimic, mimic.createData(), qa, dqa, ddqa)) > 1e-6


def test_bad_couplings_are_refused():
    m = tree()
    with pytest.raises(noc.UnknownName):
        noc.ClosedChain(m, [noc.JointCoupling("nope", "drive")], ACTUATED)
    free = pin.Model(m)
    j = free.addJoint(3, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    free.appendBodyToJoint(j, pin.Inertia.Random(), pin.SE3.Identity())
    with pytest.raises(noc.InvalidChain, match="one-dof"):
        noc.ClosedChain(free, [noc.JointCoupling("ball", "drive")], ACTUATED)
    with pytest.raises(noc.InvalidChain, match="Closure or noc.JointCoupling"):
        noc.ClosedChain(m, ["follow"], ACTUATED)



def test_verify_checks_couplings_by_the_kkt_equations():
    ch = chain((0.1, 0.8, -0.5, 0.3), 0.05, 0.2)
    qa, dqa, ddqa = (np.array(x) for x in zip(*[motion(t) for t in (0.2, 1.4, 3.0)], strict=True))
    check = noc.check_constraint_dynamics(ch, qa, dqa, ddqa)
    assert check.ok(1e-9), check
    tau = noc.inverse_dynamics(ch, qa, dqa, ddqa)
    assert not noc.check_constraint_dynamics(ch, qa, dqa, ddqa, tau_a=tau * (1 + 1e-7)).ok()


def test_verify_catches_a_planted_wrong_coupling_drift(monkeypatch):
    # the fault is planted in the Python rows: this checks the Python path on its own
    # (compare mode would report it as a KernelMismatch with the kernel's own rows)
    monkeypatch.setenv("NOC_KERNEL", "python")
    acceleration = kinds.CouplingRows.acceleration
    monkeypatch.setattr(kinds.CouplingRows, "acceleration",
                        lambda self, *args: acceleration(self, *args) + 1e-4)
    ch = chain((0.1, 0.8, -0.5, 0.3), 0.05, 0.2)
    assert not noc.check_constraint_dynamics(ch, *motion(0.7)).ok(1e-9)


def test_verify_checks_a_kind_and_a_coupling_together():
    import mechanisms as mm

    a = mm.coupled("revolute")
    qa, dqa, ddqa = (np.array(x) for x in zip(*[mm.motion(t) for t in (0.0, 2.0)], strict=True))
    check = noc.check_constraint_dynamics(a, qa, dqa, ddqa)
    assert check.ok(1e-9), check
    tau = noc.inverse_dynamics(a, qa, dqa, ddqa)
    assert not noc.check_constraint_dynamics(a, qa, dqa, ddqa, tau_a=tau * (1 + 1e-7)).ok()


def test_coupling_derivatives_by_finite_differences():
    import mechanisms as mm

    for ch, (qa, dqa, ddqa) in ((chain((0.1, 0.8, -0.5, 0.3), 0.05, 0.2), motion(0.9)),
                                (mm.coupled("revolute"), mm.motion(0.9))):
        D = noc.inverse_dynamics_derivatives(ch, qa, dqa, ddqa)
        h = 1e-5
        for slot, exact in ((0, D.dtau_dqa), (1, D.dtau_ddqa)):
            cols = []
            for j in range(2):
                plus, minus = [qa, dqa, ddqa], [qa, dqa, ddqa]
                plus[slot] = plus[slot] + h * np.eye(2)[j]
                minus[slot] = minus[slot] - h * np.eye(2)[j]
                cols.append((noc.inverse_dynamics(ch, *plus) - noc.inverse_dynamics(ch, *minus))
                            / (2 * h))
            assert rel(exact, np.array(cols).T) < 1e-7
