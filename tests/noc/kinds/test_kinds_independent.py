"""Every closure kind against an independent formulation: the cut joint put in the tree.

For each kind, the mechanism of :mod:`mechanisms` is built (a) closed by the kind and (b) with
the cut joint in the tree, closed by a 6-D weld: noc's inverse dynamics of (a) must equal that
of (b), and Pinocchio's constraintDynamics on (b) under (a)'s forces must reproduce the motion,
to 1e-9 relative. A planted wrong row makes the comparison fail.
"""

import mechanisms as mm
import numpy as np
import pinocchio as pin
import pytest

import noc
from noc.model import kinds

NEW = ["revolute", "distance", "universal", "prismatic", "cylindrical", "planar"]
TIMES = np.linspace(0.0, 5.0, 6)


def rel(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / max(np.max(np.abs(b)), 1.0))


def samples():
    rows = [mm.motion(t) for t in TIMES]
    return tuple(np.array([r[k] for r in rows]) for k in range(3))


@pytest.fixture(scope="module", params=NEW + ["point", "frame"])
def pair(request):
    return request.param, *mm.built(request.param)


def test_sizes_and_reference_closed(pair):
    kind, a, b = pair
    assert a.nc == noc.CLOSURE_KINDS[kind] and b.nc == 6
    assert np.linalg.norm(a.residual(a.q_reference)) < 1e-12
    assert np.linalg.norm(b.residual(b.q_reference)) < 1e-12
    assert a.mobility is not None and a.mobility.dof == 2


def test_inverse_dynamics_equals_the_in_tree_formulation(pair):
    kind, a, b = pair
    qa, dqa, ddqa = samples()
    ra = noc.inverse_dynamics_result(a, qa, dqa, ddqa)
    rb = noc.inverse_dynamics_result(b, qa, dqa, ddqa)
    assert rel(ra.tau_a, rb.tau_a) < 1e-9
    # the same motion of the common tree (chain A first, chain B last in both): q, dq, ddq
    def common(x, n):
        return np.hstack([x[:, :2], x[:, x.shape[1] - (n - 2):]])

    assert rel(ra.q, common(rb.q, a.nq)) < 1e-9
    assert rel(ra.dq, common(rb.dq, a.nv)) < 1e-9
    assert rel(ra.ddq, common(rb.ddq, a.nv)) < 1e-9


def test_constraint_dynamics_of_the_in_tree_form_reproduces_the_motion(pair):
    kind, a, b = pair
    qa, dqa, ddqa = samples()
    tau = noc.inverse_dynamics(a, qa, dqa, ddqa)
    check = noc.check_constraint_dynamics(b, qa, dqa, ddqa, tau_a=tau)
    assert check.ok(1e-9), check
    assert not check.regularized
    # a planted error of 1e-6 relative in the forces shows
    wrong = noc.check_constraint_dynamics(b, qa, dqa, ddqa, tau_a=tau * (1 + 1e-6))
    assert not wrong.ok(1e-9)


@pytest.mark.parametrize("kind", NEW)
def test_phi_is_the_exact_jacobian_of_the_residual(kind):
    a, _ = mm.built(kind)
    rng = np.random.default_rng(3)
    q = a.q_reference + 0.05 * rng.standard_normal(a.nq)  # off the manifold too
    P = noc.Phi(a, q)
    h = 1e-6
    fd = np.column_stack([(a.residual(q + h * e) - a.residual(q - h * e)) / (2 * h)
                          for e in np.eye(a.nv)])
    assert rel(P, fd) < 1e-8
    # Newton closes the loops from off the manifold
    q1 = noc.assemble(a, mm.QA_REF, a.q_reference + 0.01 * rng.standard_normal(a.nq))
    assert np.linalg.norm(a.residual(q1)) < 1e-12


@pytest.mark.parametrize("kind", NEW)
def test_drift_and_phi_dot_are_the_time_derivatives(kind):
    a, _ = mm.built(kind)
    rng = np.random.default_rng(5)
    q = a.q_reference + 0.05 * rng.standard_normal(a.nq)
    dq, ddq = rng.standard_normal(a.nv), rng.standard_normal(a.nv)

    def phi_dq(t):  # flat tree: q(t) = q + t dq + t^2/2 ddq exactly
        return noc.Phi(a, q + t * dq + 0.5 * t * t * ddq) @ (dq + t * ddq)

    h = 1e-5
    fd = (phi_dq(h) - phi_dq(-h)) / (2 * h)
    s = noc.State(a, q, dq, ddq)
    assert rel(s.Phi @ ddq + s.drift(), fd) < 1e-7
    assert rel(s.Phi_dot() @ dq, s.drift()) < 1e-12
    fdP = (noc.Phi(a, q + h * dq) - noc.Phi(a, q - h * dq)) / (2 * h)
    assert rel(s.Phi_dot(), fdP) < 1e-7


@pytest.mark.parametrize("kind", NEW)
def test_closed_motion_keeps_phi_ddq_plus_gamma_zero(kind):
    a, _ = mm.built(kind)
    for t in TIMES:
        s = noc.State.from_actuated(a, *mm.motion(t))
        assert np.linalg.norm(s.Phi @ s.ddq + s.drift()) < 1e-10 * max(1.0, np.abs(s.ddq).max())
        assert np.linalg.norm(s.Phi @ s.dq) < 1e-12
        assert rel(s.Phi @ s.L, np.zeros((a.nc, a.na))) < 1e-12


@pytest.mark.parametrize("kind", NEW)
def test_closure_forces_balance_the_tree(kind):
    """M ddq + h = S^T tau_a + Phi^T lambda with the public rows of Phi and lambda."""
    a, _ = mm.built(kind)
    s = noc.State.from_actuated(a, *mm.motion(0.7))
    tau = np.zeros(a.nv)
    tau[a.idx_a] = s.inverse_dynamics()
    lam = s.closure_forces()
    tree = pin.rnea(a.model, a.model.createData(), s.q, s.dq, s.ddq)
    assert rel(tau + s.Phi.T @ lam, tree) < 1e-12
    assert len(a.closure_row_names) == a.nc


def _fails(qa, dqa, ddqa, good):
    """True if the revolute mechanism's forces are refused or differ from ``good``."""
    try:
        bad = noc.inverse_dynamics(mm.built("revolute")[0], qa, dqa, ddqa)
    except noc.NocError:
        return True
    return rel(bad, good) > 1e-9


def test_a_planted_wrong_row_fails_the_comparison(monkeypatch):
    # the fault is planted in the Python rows: this checks the Python path on its own
    # (compare mode would report it as a KernelMismatch with the kernel's own rows)
    monkeypatch.setenv("NOC_KERNEL", "python")
    qa, dqa, ddqa = samples()
    good = noc.inverse_dynamics(mm.built("revolute")[1], qa, dqa, ddqa)
    assert not _fails(qa, dqa, ddqa, good)
    jacobian = kinds.KindRows.jacobian

    def wrong(self, model, data, q):  # a moment row mixed with a force row
        P = jacobian(self, model, data, q)
        P[3] += 1e-3 * P[0]
        return P

    monkeypatch.setattr(kinds.KindRows, "jacobian", wrong)
    assert _fails(qa, dqa, ddqa, good)
    monkeypatch.setattr(kinds.KindRows, "jacobian", jacobian)
    acceleration = kinds.KindRows.acceleration

    def wrong_drift(self, *args):
        return acceleration(self, *args) * 1.001

    monkeypatch.setattr(kinds.KindRows, "acceleration", wrong_drift)
    assert _fails(qa, dqa, ddqa, good)


@pytest.mark.parametrize("kind", NEW)
def test_verify_checks_every_kind_on_its_in_tree_form(kind):
    a, _ = mm.built(kind)
    qa, dqa, ddqa = samples()
    check = noc.check_constraint_dynamics(a, qa, dqa, ddqa)
    assert check.ok(1e-9), check
    assert "PASS" in repr(check)
    tau = noc.inverse_dynamics(a, qa, dqa, ddqa)
    wrong = noc.check_constraint_dynamics(a, qa, dqa, ddqa, tau_a=tau * (1 + 1e-7))
    assert not wrong.ok(1e-9) and "FAIL" in repr(wrong)
    with pytest.raises(noc.InvalidChain, match="no constraint model"):
        noc.rigid_constraints(a)


def test_verify_catches_a_planted_wrong_row(monkeypatch):
    # the fault is planted in the Python rows: this checks the Python path on its own
    # (compare mode would report it as a KernelMismatch with the kernel's own rows)
    monkeypatch.setenv("NOC_KERNEL", "python")
    a, _ = mm.built("universal")
    qa, dqa, ddqa = samples()
    acceleration = kinds.KindRows.acceleration
    monkeypatch.setattr(kinds.KindRows, "acceleration",
                        lambda self, *args: acceleration(self, *args) * 1.001)
    assert not noc.check_constraint_dynamics(a, qa, dqa, ddqa).ok(1e-9)


@pytest.mark.parametrize("kind", NEW)
def test_derivatives_equal_the_in_tree_formulation_and_finite_differences(kind):
    a, b = mm.built(kind)
    qa, dqa, ddqa = mm.motion(0.9)
    D = noc.inverse_dynamics_derivatives(a, qa, dqa, ddqa)
    Db = noc.inverse_dynamics_derivatives(b, qa, dqa, ddqa)  # distance: b has a ball joint
    for x, y in zip(D, Db, strict=True):
        assert rel(x, y) < 1e-10
    h = 1e-5
    for slot, exact in ((0, D.dtau_dqa), (1, D.dtau_ddqa)):
        cols = []
        for j in range(2):
            plus, minus = [qa, dqa, ddqa], [qa, dqa, ddqa]
            plus[slot] = plus[slot] + h * np.eye(2)[j]
            minus[slot] = minus[slot] - h * np.eye(2)[j]
            cols.append((noc.inverse_dynamics(a, *plus) - noc.inverse_dynamics(a, *minus))
                        / (2 * h))
        assert rel(exact, np.array(cols).T) < 1e-7
    tau = noc.inverse_dynamics(a, qa, dqa, ddqa)
    F = noc.forward_dynamics_derivatives(a, qa, dqa, tau)
    assert rel(F.dddqa_dtau @ D.dtau_dddqa, np.eye(2)) < 1e-10
    assert rel(F.dddqa_dqa, -F.dddqa_dtau @ D.dtau_dqa) < 1e-10


def test_a_planted_wrong_partial_fails_the_derivative_comparison(monkeypatch):
    from noc.model import kind_partials

    a, b = mm.built("revolute")
    qa, dqa, ddqa = mm.motion(0.9)
    good = noc.inverse_dynamics_derivatives(b, qa, dqa, ddqa).dtau_dqa
    rotation = kind_partials._rotation
    monkeypatch.setattr(kind_partials, "_rotation",
                        lambda *args: rotation(*args) * np.array([[1.0], [1.001]]))
    assert rel(noc.inverse_dynamics_derivatives(a, qa, dqa, ddqa).dtau_dqa, good) > 1e-8



def _wrench_on_body1(a, s, lam):
    """The closure's wrench on body 1 from its public rows lambda: (force, moment at p1), {B}."""
    ev = a._kind_rows[0]
    data = a.model.createData()
    pin.framesForwardKinematics(a.model, data, s.q)
    o1, o2 = data.oMf[a.closure_frames[0][0]], data.oMf[a.closure_frames[0][1]]
    R1, d = o1.rotation, o1.rotation.T @ (o2.translation - o1.translation)
    if ev.distance:
        return -lam[0] * d / np.linalg.norm(d) @ R1.T, np.zeros(3)
    k = ev.T.shape[0]
    f = ev.T.T @ lam[:k]
    S = ev.B @ (R1.T @ o2.rotation).T
    m = np.cross(d, f) + np.cross(S, ev.N).T @ lam[k:]
    return R1 @ f, R1 @ m


@pytest.mark.parametrize("kind", NEW)
def test_closure_forces_are_the_wrench_the_cut_joint_transmits(kind):
    """(a)'s closure forces, per row, are the wrench that (b)'s cut joint puts on body 1."""
    a, b = mm.built(kind)
    for t in (0.4, 2.2):
        qa, dqa, ddqa = mm.motion(t)
        sa = noc.State.from_actuated(a, qa, dqa, ddqa)
        sb = noc.State.from_actuated(b, qa, dqa, ddqa)
        f, m = _wrench_on_body1(a, sa, sa.closure_forces())
        # (b): the weld's force on the moved half (at w1's origin, {B}) as an external force
        mb, db = b.model, b.model.createData()
        lam = sb.closure_forces()
        pin.framesForwardKinematics(mb, db, sb.q)
        w1 = mb.frames[b.closure_frames[0][0]]
        at = db.oMf[b.closure_frames[0][0]].translation
        world = pin.Force(lam[:3], lam[3:] + np.cross(at, lam[:3]))  # about the origin of {B}
        fext = [pin.Force.Zero() for _ in range(mb.njoints)]
        fext[w1.parentJoint] = db.oMi[w1.parentJoint].actInv(world)
        pin.rnea(mb, db, sb.q, sb.dq, sb.ddq, fext)
        cut0 = mb.getJointId("cut0")
        sent = db.oMi[cut0].act(db.f[cut0])  # body 1 -> the cut subtree, about {B}'s origin
        data = a.model.createData()
        pin.framesForwardKinematics(a.model, data, sa.q)
        p1 = data.oMf[a.closure_frames[0][0]].translation
        f_b = -sent.linear
        m_b = -(sent.angular - np.cross(p1, sent.linear))
        scale = max(np.abs(np.concatenate([f_b, m_b])).max(), 1.0)
        assert np.abs(f - f_b).max() / scale < 1e-9, (f, f_b)
        assert np.abs(m - m_b).max() / scale < 1e-9, (m, m_b)
        # a wrong sign of one moment row would show
        if kind != "distance":
            wrong = sa.closure_forces().copy()
            wrong[-1] *= -1
            f2, m2 = _wrench_on_body1(a, sa, wrong)
            assert np.abs(m2 - m_b).max() / scale > 1e-6


@pytest.mark.parametrize("kind", ["revolute", "distance", "planar"])
def test_forward_dynamics_joint_space_and_regressor_follow(kind):
    a, b = mm.built(kind)
    qa, dqa, ddqa = mm.motion(1.1)
    tau = noc.inverse_dynamics(a, qa, dqa, ddqa)
    assert rel(noc.forward_dynamics(a, qa, dqa, tau), ddqa) < 1e-9
    # the joint-space inertia equals the in-tree mechanism's
    Ia = noc.State.from_actuated(a, qa, dqa).generalized_inertia()
    Ib = noc.State.from_actuated(b, qa, dqa).generalized_inertia()
    assert rel(Ia, Ib) < 1e-9
    Y = noc.regressor(a, qa, dqa, ddqa)
    assert rel(Y @ noc.parameters(a), tau) < 1e-12


def test_weld_derivatives_below_a_ball_joint():
    """The in-tree point closure (a ball joint below the root, then a weld) against (a).

    Pinocchio 4.1's WORLD acceleration partials in q are wrong in a ball joint's columns
    there (4e-6 relative in d tau / d qa before the weld rows were taken from LOCAL ones).
    """
    a, b = mm.built("point")
    qa, dqa, ddqa = mm.motion(0.9)
    Da, Db = (noc.inverse_dynamics_derivatives(c, qa, dqa, ddqa) for c in (a, b))
    for x, y in zip(Da, Db, strict=True):
        assert rel(x, y) < 1e-10
