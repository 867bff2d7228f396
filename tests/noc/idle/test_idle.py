"""Idle coordinates (issue 24, item 2): detection, naming, hybrid inverse and forward dynamics.

The mechanisms are built in code (idle_chains.py): a five-bar whose second distal link is a rod
with two ball ends (one spin), a Delta-like robot with three parallelograms of ball-ended rods
(six spins), and the five-bar with a passive pendulum (refused). Every result is checked by a
route that does not share the NOC's code: Pinocchio's constraintDynamics on the same tree and
closures, finite differences along the motion, an energy balance, and the connection-point
velocities of the idle directions. Each check is run on a planted fault that it must reject.
"""

import idle_chains as ic
import numpy as np
import pinocchio as pin
import pytest

import noc
from noc.model import idle as idle_mod
from noc.sample.hybrid import HybridTerms

TOL = 1e-9
T = np.linspace(0.0, 1.0, 11)


def rel(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.abs(a - b).max(initial=0.0) / max(np.abs(b).max(initial=0.0), 1.0))


def motion(chain, t=T, amp=0.2):
    """A smooth motion of the actuated joints about the reference, (qa, dqa, ddqa)."""
    k = np.arange(1, chain.na + 1)
    w = np.outer(t, k)
    qa = chain.qa_of(chain.q_reference) + amp * np.sin(w)
    return qa, amp * k * np.cos(w), -amp * k**2 * np.sin(w)


@pytest.fixture(scope="module", params=["fivebar_rod", "delta"])
def chain(request):
    return ic.fivebar_rod_chain() if request.param == "fivebar_rod" else ic.delta_chain()


def constraint_dynamics(chain, q, dq, tau_a):
    """ddq of pin.constraintDynamics under S^T tau_a with the chain's closures (CONTACT_3D)."""
    model = chain.model
    cms = []
    for c in chain.closures:
        f1, f2 = model.frames[model.getFrameId(c.frame1)], model.frames[model.getFrameId(c.frame2)]
        cms.append(pin.RigidConstraintModel(pin.ContactType.CONTACT_3D, model, f1.parentJoint,
                                            f1.placement, f2.parentJoint, f2.placement,
                                            pin.ReferenceFrame.LOCAL_WORLD_ALIGNED))
    cds = [cm.createData() for cm in cms]
    data = model.createData()
    pin.initConstraintDynamics(model, data, cms, cds)
    tau = np.zeros(chain.nv)
    tau[chain.idx_a] = tau_a
    settings = pin.ProximalSettings(1e-14, 1e-12, 1e-10, 100)
    return pin.constraintDynamics(model, data, q, dq, tau, cms, cds, settings)


# ------------------------------------------------------------------ detection


def test_the_five_bar_rod_has_one_idle_spin():
    chain = ic.fivebar_rod_chain()
    assert (chain.dof, chain.na, chain.internal_forces) == (3, 2, 0)
    (spin,) = chain.idle
    assert isinstance(spin, noc.IdleCoordinate)
    assert spin.name == "spin of rod about its line b_z--loop_1_point_2"
    assert "rod" in spin.bodies and set(spin.joints) <= {"b_x", "b_y", "b_z"}
    n = spin.direction
    assert n.shape == (chain.nv,) and abs(np.linalg.norm(n) - 1.0) < 1e-12
    assert np.all(n[chain.idx_a] == 0.0)
    assert np.abs(noc.Phi(chain, chain.q_reference) @ n).max() < 1e-12
    assert np.abs(idle_mod.connection_velocity(chain, chain.q_reference, n[:, None])).max() \
        < 1e-12


def test_the_delta_has_one_spin_per_rod():
    chain = ic.delta_chain()
    assert (chain.dof, chain.na, len(chain.idle)) == (9, 3, 6)
    names = [c.name for c in chain.idle]
    for i in (1, 2, 3):
        for side in "ab":
            assert any(name.startswith(f"spin of rod{i}{side} about its line ball{i}{side}--")
                       for name in names)
    N = np.column_stack([c.direction for c in chain.idle])
    assert rel(N.T @ N, np.eye(6)) < 1e-12
    # each spin moves the joints of one rod only
    for c in chain.idle:
        assert len(c.joints) == 1 and c.joints[0].startswith("ball")


@pytest.mark.parametrize("kind", ["revolute", "ball"])
def test_a_passive_pendulum_is_refused_not_called_idle(kind):
    m, closures, q, actuated = ic.pendulum(kind)
    with pytest.raises(noc.MobilityError) as info:
        noc.ClosedChain(m, closures, actuated, q_reference=q)
    err = info.value
    message = str(err)
    assert message.startswith("underactuated: the chain has")
    assert "not an idle spin: it moves body" in message and "joint swing" in message
    # the rod's spin was found (and, on a ball, the bob's spin about the line through its
    # pivot and centre of mass, which moves no mass); the swing is the reason
    assert err.idle == (1 if kind == "revolute" else 2)
    assert "actuate" in message


def test_the_idle_check_rejects_a_non_idle_direction():
    # planted fault: a direction that moves a joint of the five-bar called idle
    chain = ic.fivebar_rod_chain()
    wrong = np.zeros(chain.nv)
    wrong[chain.model.joints[chain.model.getJointId("elbow1")].idx_v] = 1.0
    assert np.abs(idle_mod.connection_velocity(chain, chain.q_reference,
                                               wrong[:, None])).max() > 0.1


# ------------------------------------------------------------------ hybrid dynamics


def test_inverse_dynamics_agrees_with_constraint_dynamics(chain):
    qa, dqa, ddqa = motion(chain)
    res = noc.inverse_dynamics_result(chain, qa, dqa, ddqa)
    assert np.all(res.mode == res.mode[0])
    assert np.abs(res.constraint_residual()).max() < 1e-12
    assert np.abs(res.idle_velocity).max() < 1e-12
    assert np.abs(res.idle_acceleration).max() > 1e-3  # the spins do accelerate
    for k in range(len(T)):
        ddq = constraint_dynamics(chain, res.q[k], res.dq[k], res.tau_a[k])
        assert rel(ddq, res.ddq[k]) < TOL
    assert noc.check_constraint_dynamics(chain, qa, dqa, ddqa).ok()


def test_a_wrong_idle_sign_fails_the_check(chain, monkeypatch):
    qa, dqa, ddqa = (x[3] for x in motion(chain))
    good = HybridTerms._hybrid_parts

    def flipped(self, ddq0, tau_f):
        ddq, w = good(self, ddq0, tau_f)
        N = self.idle_basis
        wrong = ddq - 2.0 * N @ (N.T @ (ddq - ddq0))  # the idle accelerations' sign flipped
        return wrong, w + self._mass_matrix() @ (wrong - ddq)

    monkeypatch.setattr(HybridTerms, "_hybrid_parts", flipped)
    res = noc.inverse_dynamics_result(chain, qa, dqa, ddqa)
    ddq = constraint_dynamics(chain, res.q, res.dq, res.tau_a)
    assert rel(ddq, res.ddq) > 1e-4
    assert not noc.check_constraint_dynamics(chain, qa, dqa, ddqa).ok()


def test_given_idle_velocities(chain):
    qa, dqa, ddqa = (x[4] for x in motion(chain))
    ni = len(chain.idle)
    v = np.linspace(0.5, -0.8, ni)
    res = noc.inverse_dynamics_result(chain, qa, dqa, ddqa, dq_idle=v)
    assert rel(res.idle_velocity, v) < 1e-12
    assert np.abs(noc.Phi(chain, res.q) @ res.dq).max() < 1e-12
    assert rel(res.dq[chain.idx_a], dqa) < 1e-15
    ddq = constraint_dynamics(chain, res.q, res.dq, res.tau_a)
    assert rel(ddq, res.ddq) < TOL
    zero = noc.inverse_dynamics_result(chain, qa, dqa, ddqa)
    assert rel(res.dq - zero.dq, sum(v[i] * chain.idle[i].direction for i in range(ni))) > 0
    assert np.abs(res.tau_a - zero.tau_a).max() > 1e-9  # the spin's gyroscopic share
    with pytest.raises(noc.ShapeError):
        noc.inverse_dynamics(chain, qa, dqa, ddqa, dq_idle=np.zeros(ni + 1))


def test_energy_balance(chain):
    # the power of the actuators is the rate of change of the energy: dE/dt along (dq, ddq)
    qa, dqa, ddqa = (x[6] for x in motion(chain))
    v = np.full(len(chain.idle), 0.4)
    res = noc.inverse_dynamics_result(chain, qa, dqa, ddqa, dq_idle=v)
    h = 1e-6

    def total(sign):
        q = pin.integrate(chain.model, res.q, sign * h * res.dq)
        return sum(noc.energy(chain, q, res.dq + sign * h * res.ddq))

    rate = (total(1.0) - total(-1.0)) / (2.0 * h)
    power = float(res.tau_a @ dqa)
    assert abs(rate - power) < 1e-6 * max(1.0, abs(power))
    # planted fault: a force off by 1 % breaks the balance
    assert abs(rate - 1.01 * power) > 1e-6 * max(1.0, abs(power))


def test_finite_differences_along_the_motion(chain):
    # the velocities are the rates of the completed configurations; the accelerations are
    # the rates of the velocities except along the idle directions (the hybrid part)
    h = 1e-5
    t = np.array([0.3 - h, 0.3, 0.3 + h])
    qa, dqa, ddqa = motion(chain, t)
    res = noc.inverse_dynamics_result(chain, qa, dqa, ddqa)
    dq_fd = pin.difference(chain.model, res.q[0], res.q[2]) / (2 * h)
    assert rel(dq_fd, res.dq[1]) < 1e-6
    ddq_fd = (res.dq[2] - res.dq[0]) / (2 * h)
    N = np.column_stack([c.direction for c in chain.idle])
    s = noc.State.from_actuated(chain, qa[1], dqa[1], ddqa[1])
    N = s.idle_basis
    off = ddq_fd - res.ddq[1]
    assert rel(ddq_fd[chain.idx_a], ddqa[1]) < 1e-6
    assert rel(off - N @ (N.T @ off), np.zeros(chain.nv)) < 1e-5
    assert rel(N.T @ res.ddq[1], res.idle_acceleration[1]) < 1e-12


def test_the_idle_basis_stays_continuous_along_a_motion(chain):
    qa, dqa, ddqa = motion(chain, np.linspace(0.0, 1.0, 41), amp=0.4)
    previous = None
    for k in range(len(qa)):
        s = noc.State._complete(chain, qa[k], dqa[k], ddqa[k], None, previous)
        if previous is not None:
            # neighbours agree: no sign flip or swap between samples
            assert np.abs(np.diag(previous.idle_basis.T @ s.idle_basis)).min() > 0.9
        previous = s


def test_forward_dynamics_inverts_the_hybrid_inverse(chain):
    qa, dqa, ddqa = motion(chain)
    v = np.full(len(chain.idle), -0.3)
    res = noc.inverse_dynamics_result(chain, qa, dqa, ddqa, dq_idle=v)
    tau = res.tau_a
    assert rel(noc.forward_dynamics(chain, qa, dqa, tau, dq_idle=v), ddqa) < TOL
    # the Schur-complement inertia and the hybrid bias give the same (the ODE's route), at
    # the same configuration (the idle coordinates depend on the path that reached it)
    s = noc.State.from_actuated(chain, qa[2], dqa[2], q_guess=res.q[2], dq_idle=v)
    ddqa_2 = np.linalg.solve(s.generalized_inertia(), tau[2] - s.bias())
    assert rel(ddqa_2, ddqa[2]) < TOL


def test_the_joint_space_model_gives_the_hybrid_forces(chain):
    qa, dqa, ddqa = motion(chain)
    jsm = noc.joint_space_model(chain, qa, dqa)
    tau = noc.inverse_dynamics(chain, qa, dqa, ddqa)
    assert rel(jsm.tau_a(dqa, ddqa), tau) < TOL
    assert rel(jsm.q, noc.inverse_dynamics_result(chain, qa, dqa, ddqa).q) < 1e-15
    # the parts separately: gravity at rest, the inertia from two accelerations
    s = noc.State.from_actuated(chain, qa[3], np.zeros(chain.na), np.zeros(chain.na),
                                q_guess=jsm.q[3])
    I3, _, g3 = s.joint_space_model()
    assert rel(-g3, s.inverse_dynamics()) < TOL
    assert rel(I3, s.generalized_inertia()) < TOL
    assert np.all(np.linalg.eigvalsh(I3) > 0.0)
    # planted fault: the tree's inertia without the idle projection gives other forces
    Lm = s.L
    Mq = pin.crba(chain.model, chain.model.createData(), s.q)
    Mq = np.triu(Mq) + np.triu(Mq, 1).T
    assert rel(Lm.T @ Mq @ Lm, I3) > 1e-6
    # with idle velocities the state's model is refused
    v = noc.State.from_actuated(chain, qa[3], dqa[3], dq_idle=np.ones(len(chain.idle)))
    with pytest.raises(noc.InvalidChain, match="joint-space model"):
        v.joint_space_model()


def test_the_completion_does_not_drift_the_idle_coordinates():
    # a closed loop in qa brings the chain back to where it started (no idle drift)
    chain = ic.fivebar_rod_chain()
    t = np.linspace(0.0, 2 * np.pi, 61)
    q0 = chain.qa_of(chain.q_reference)
    qa = q0 + 0.15 * np.column_stack([np.sin(t), np.sin(t) * np.cos(t)])
    res = noc.inverse_dynamics_result(chain, qa, np.zeros_like(qa), np.zeros_like(qa))
    gap = np.linalg.norm(pin.difference(chain.model, res.q[0], res.q[-1]))
    assert gap < 1e-6


def test_the_derivatives_and_the_regressor_are_refused_clearly(chain):
    qa, dqa, ddqa = (x[1] for x in motion(chain))
    for call in (lambda: noc.inverse_dynamics_derivatives(chain, qa, dqa, ddqa),
                 lambda: noc.forward_dynamics_derivatives(chain, qa, dqa, ddqa),
                 lambda: noc.regressor(chain, qa, dqa, ddqa)):
        with pytest.raises(noc.InvalidChain, match="not computed yet for a chain with idle"):
            call()


def test_the_rank_and_the_determined_closure_forces(chain):
    qa, dqa, ddqa = (x[2] for x in motion(chain))
    s = noc.State.from_actuated(chain, qa, dqa, ddqa)
    Phi = noc.Phi(chain, s.q)
    assert s.rank == np.linalg.matrix_rank(Phi, 1e-9 * np.abs(Phi).max()) == chain.nv - chain.dof
    res = noc.inverse_dynamics_result(chain, qa, dqa, ddqa)
    N = s.closure_force_null_space()
    assert N.shape == (chain.nc, chain.nc - s.rank)
    assert np.abs(Phi.T @ N).max(initial=0.0) < 1e-10
    assert res.closure_forces_determined.shape == (chain.nc,)


def test_a_spin_is_not_another_assembly_mode():
    chain = ic.fivebar_rod_chain()
    modes = noc.assembly_modes(chain, chain.qa_of(chain.q_reference), starts=16)
    # the five-bar's tip above or below the line of the elbows, the rod spun anyhow: 2 modes
    assert len(modes) == 2 and modes[0].reference
    gap = idle_mod.connection_points(chain, modes[0].q) - idle_mod.connection_points(
        chain, modes[1].q)
    assert np.abs(gap).max() > 0.1
    assert all(np.isfinite(m.condition_number) for m in modes)


def test_the_complement_record_of_an_idle_chain(chain):
    qa, dqa, ddqa = (x[5] for x in motion(chain))
    s = noc.State.from_actuated(chain, qa, dqa, ddqa)
    comp = noc.complement(chain, s.q)
    assert np.isfinite(comp.condition_number) and comp.condition_number < 1e6
    assert np.abs(comp.Phi @ comp.L).max() < 1e-12
    assert rel(comp.L, s.L) < 1e-12
    # minimum norm: the pseudo-inverse's range has no idle component
    N = s.idle_basis[chain.idx_u]
    assert np.abs(N.T @ comp.Phi_u_pinv).max() < 1e-12
    assert rel(comp.Phi_u @ comp.Phi_u_pinv @ comp.Phi_u, comp.Phi_u) < 1e-12


def test_friction_on_the_idle_joints():
    # the idle accelerations include the friction of the spinning joints (no net force along
    # the idle directions), and constraintDynamics under S^T tau_a - tau_f agrees (the rod's
    # ball is three revolutes: one-dof joints, which friction needs)
    chain = ic.fivebar_rod_chain()
    qa, dqa, ddqa = (x[7] for x in motion(chain))
    joints = sorted({j for c in chain.idle for j in c.joints} | set(chain.actuated))
    friction = noc.Friction(viscous={j: 0.05 for j in joints})
    v = np.full(len(chain.idle), 0.6)
    res = noc.inverse_dynamics_result(chain, qa, dqa, ddqa, friction=friction, dq_idle=v)
    plain = noc.inverse_dynamics_result(chain, qa, dqa, ddqa, dq_idle=v)
    assert np.abs(res.idle_acceleration - plain.idle_acceleration).max() > 1e-6
    tau_f = friction.torques(chain, res.dq)
    model = chain.model
    data = model.createData()
    w = pin.rnea(model, data, res.q, res.dq, res.ddq) + tau_f
    N = noc.State.from_actuated(chain, qa, dqa, ddqa, dq_idle=v).idle_basis
    assert np.abs(N.T @ w).max() < 1e-10 * max(1.0, np.abs(w).max())
    assert noc.check_constraint_dynamics(chain, qa, dqa, ddqa, friction=friction).ok()


def test_a_nearly_idle_spin_is_accepted_with_a_warning_a_far_one_refused():
    # b_y 0.1 mm off the ball's centre along its axis: the spin moves b_y's origin a little
    m, closures, q, actuated = ic.fivebar_rod(offset=1e-4)
    with pytest.warns(UserWarning, match="idle spins only nearly") as caught:
        chain = noc.ClosedChain(m, closures, actuated, q_reference=q)
    assert "b_y" in str(caught[0].message)
    assert len(chain.idle) == 1 and chain.idle[0].name.startswith("spin of rod about its line")
    qa, dqa, ddqa = motion(chain)
    assert noc.check_constraint_dynamics(chain, qa, dqa, ddqa).ok()
    # 5 cm off: a real freedom of the ball's links, refused
    m, closures, q, actuated = ic.fivebar_rod(offset=0.05)
    with pytest.raises(noc.MobilityError, match="not an idle spin"):
        noc.ClosedChain(m, closures, actuated, q_reference=q)


def test_a_pendulum_called_idle_fails_the_idle_check(monkeypatch):
    # planted fault: with the acceptance loosened, the pendulum's swing is taken for idle;
    # the connection-point check along chain.idle then fails, as it must
    monkeypatch.setattr(idle_mod, "NEAR_IDLE_RTOL", 1e3)
    m, closures, q, actuated = ic.pendulum("revolute")
    with pytest.warns(UserWarning, match="only nearly"):
        chain = noc.ClosedChain(m, closures, actuated, q_reference=q)
    N = np.column_stack([c.direction for c in chain.idle])
    assert np.abs(idle_mod.connection_velocity(chain, chain.q_reference, N)).max() > 0.05
    good = ic.fivebar_rod_chain()
    Ng = np.column_stack([c.direction for c in good.idle])
    assert np.abs(idle_mod.connection_velocity(good, good.q_reference, Ng)).max() < 1e-12
