"""An idle spin with almost no inertia: the cause of robot_delta's 1.7e-6 (issue 24's
integration), reproduced on a small mechanism written here.

robot_delta closes each loop by welding two tiny bodies (6.5e-6 kg, 1.6e-11 kg m^2), each on a
revolute at the end of one arm: the welded pair can spin about their common axis, an idle
coordinate whose inertia is 1e-7 of the arms'. On robot_delta, Pinocchio's M, h, closure
Jacobian and drift solved exactly (rational residuals, then refined) give accelerations that
``pin.constraintDynamics`` meets to 3e-11; noc's hybrid step was 4.5e-6 off them. It took the
force along the idle directions as N^T w with w = rnea(q, dq, ddq0) (entries of 1e-4 on the
arms' joints) and N from an SVD of Phi_u (round-off of 4e-14 on those joints), so 2e-17 of
noise was divided by 1.6e-11, the equations of motion still met to 1e-13 (the error carries
no force worth measuring). The force along N is now taken after removing the least-squares
closure forces (``noc.sample.hybrid``): noc is within 2e-11 of the exact solution on
robot_delta, and within 1e-10 of constraintDynamics here.

Such a spin's acceleration is determined by the rounded data only to about (closure residual
of q, or round-off in the closure Jacobian's zeros) x (closure force) / (spin inertia): here
some 1e-8, as another rounding of the Jacobian shows (the last test). constraintDynamics and
noc agree far better than that because they evaluate the same kinematics; in the
kinetic-energy metric every route agrees to 1e-10.

The mechanism: a planar five-bar (two cranks actuated, two distal links) whose distal links each
carry, at the common tip, a tiny body on a revolute about the plane's normal; the two tiny
bodies are welded. The planted fault is the former formula, N^T w, which the reference must
reject here.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from _files import smooth_motion
from _reference import check_inverse_dynamics

import noc
from noc.sample import hybrid
from noc.sample.hybrid import HybridTerms

CRANK, DISTAL, GROUND = 0.2, 0.3, 0.2
QA = (2.2, 0.9)  # the cranks' angles at the reference [rad]
TINY = pin.Inertia(6.5e-6, np.zeros(3), 1.6e-11 * np.eye(3))


def _xz(t: float) -> np.ndarray:
    """The x axis of a frame turned by t [rad] about y, in (x, z)."""
    return np.array([np.cos(t), -np.sin(t)])


def _body(mass: float, length: float) -> pin.Inertia:
    """A slender link along its x axis, centre of mass off its line (no symmetry)."""
    return pin.Inertia(mass, np.array([0.45 * length, 0.0, 0.01]),
                       np.diag([1e-5, mass * length**2 / 12, mass * length**2 / 12 + 1e-5]))


def _revolute(model: pin.Model, parent: int, name: str, xyz, inertia: pin.Inertia) -> int:
    j = model.addJoint(parent, pin.JointModelRY(), pin.SE3(np.eye(3), np.asarray(xyz, float)),
                       name)
    model.appendBodyToJoint(j, inertia, pin.SE3.Identity())
    model.addFrame(pin.Frame(name, j, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    return j


def tiny_spin_fivebar() -> tuple[pin.Model, list[tuple[str, str, str]], np.ndarray]:
    """(model, closures as (frame1, frame2, '6d'), the closed reference q (nq,))."""
    a1 = CRANK * _xz(QA[0])
    a2 = np.array([GROUND, 0.0]) + CRANK * _xz(QA[1])
    d = a2 - a1
    dist = float(np.linalg.norm(d))
    h = np.sqrt(DISTAL**2 - (dist / 2) ** 2)
    tip = a1 + d / 2 + h * np.array([d[1], -d[0]]) / dist
    phi1, phi2 = (float(np.arctan2(-(tip[1] - a[1]), tip[0] - a[0])) for a in (a1, a2))
    m = pin.Model()
    m.gravity = pin.Motion(np.array([0.0, 0.0, -9.81]), np.zeros(3))
    c1 = _revolute(m, 0, "crank1", [0, 0, 0], _body(0.2, CRANK))
    e1 = _revolute(m, c1, "elbow1", [CRANK, 0, 0], _body(0.3, DISTAL))
    leaf1 = _revolute(m, e1, "leaf1", [DISTAL, 0, 0], TINY)
    c2 = _revolute(m, 0, "crank2", [GROUND, 0, 0], _body(0.25, CRANK))
    e2 = _revolute(m, c2, "elbow2", [CRANK, 0, 0], _body(0.35, DISTAL))
    leaf2 = _revolute(m, e2, "leaf2", [DISTAL, 0, 0], TINY)
    q = np.array([QA[0], phi1 - QA[0], 0.0, QA[1], phi2 - QA[1], phi1 - phi2])
    assert [m.joints[j].idx_q for j in (c1, e1, leaf1, c2, e2, leaf2)] == list(range(6))
    return m, [("leaf1", "leaf2", "6d")], q


def chain_of(model: pin.Model, closures, q: np.ndarray) -> noc.ClosedChain:
    return noc.ClosedChain(model, [noc.Closure(f1, f2, "frame") for f1, f2, _ in closures],
                           ["crank1", "crank2"], q_reference=q)


def judged(chain: noc.ClosedChain, model: pin.Model, closures):
    qa, dqa, ddqa = smooth_motion(chain.qa_of(chain.q_reference), 20, 0.05)
    res = noc.inverse_dynamics_result(chain, qa, dqa, ddqa)
    return res, check_inverse_dynamics(model, closures, ["crank1", "crank2"], res.q, res.dq,
                                       res.ddq, res.tau_a, ddqa)


def test_the_welded_tiny_bodies_spin_idle():
    model, closures, q = tiny_spin_fivebar()
    chain = chain_of(model, closures, q)
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    gap = data.oMf[model.getFrameId("leaf1")].actInv(data.oMf[model.getFrameId("leaf2")])
    assert np.linalg.norm(pin.log6(gap).vector) < 1e-14
    (spin,) = chain._idle.idle
    assert set(spin.joints) == {"leaf1", "leaf2"}
    M = pin.crba(model, model.createData(), q)
    N = chain._idle.N
    assert float((N.T @ M @ N)[0, 0]) < 1e-10  # the spin's inertia, against 1e-3 and more


def test_the_tiny_spin_accelerations_are_constraint_dynamics():
    model, closures, q = tiny_spin_fivebar()
    res, check = judged(chain_of(model, closures, q), model, closures)
    assert check.failures() == []
    assert float(np.abs(res.ddq[:, [2, 5]]).max()) > 1e-2  # the spins do accelerate


def _unprojected(self, ddq0, tau_f):
    """The former hybrid step: the force along N taken as N^T w directly."""
    N = self.idle_basis
    Mq = self._mass_matrix()
    w0 = pin.rnea(self.chain.model, self._own("jac"), self.q, self.dq, ddq0)
    MN = Mq @ N
    y = hybrid._solve_sym(N.T @ MN, -(N.T @ (w0 if tau_f is None else w0 + tau_f)))
    return ddq0 + N @ y, w0 + MN @ y


def test_the_former_unprojected_step_is_rejected(monkeypatch):
    """Planted fault: N^T w without the closure forces removed loses the tiny spin's
    acceleration; the reference (constraintDynamics at 1e-9) must say so."""
    model, closures, q = tiny_spin_fivebar()
    monkeypatch.setattr(HybridTerms, "_hybrid_parts", _unprojected)
    _, check = judged(chain_of(model, closures, q), model, closures)
    assert any("acceleration error" in line for line in check.failures())


@pytest.mark.parametrize("error", [1e-6, 1e-3])
def test_a_wrong_spin_acceleration_is_rejected(error):
    """Planted fault: the spins' accelerations off by ``error`` [rad/s^2] fail the reference."""
    model, closures, q = tiny_spin_fivebar()
    chain = chain_of(model, closures, q)
    qa, dqa, ddqa = smooth_motion(chain.qa_of(chain.q_reference), 20, 0.05)
    res = noc.inverse_dynamics_result(chain, qa, dqa, ddqa)
    ddq = res.ddq + error * chain._idle.N[:, 0]
    check = check_inverse_dynamics(model, closures, ["crank1", "crank2"], res.q, res.dq, ddq,
                                   res.tau_a, ddqa)
    assert any("acceleration error" in line for line in check.failures())


def _weld_accelerations(model: pin.Model, data: pin.Data, closures, q: np.ndarray,
                        dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
    """The welds' relative accelerations (6 per weld, in frame1) for ddq, by Pinocchio's LOCAL
    frame velocities and accelerations: d/dt (c1Xc2 v2 - v1) = c1Xc2 a2 - a1 - v1 x c1Xc2 v2."""
    pin.forwardKinematics(model, data, q, dq, ddq)
    rows = []
    for frame1, frame2, _ in closures:
        F1, F2 = (model.frames[model.getFrameId(n)] for n in (frame1, frame2))
        X = (data.oMi[F1.parentJoint] * F1.placement).actInv(
            data.oMi[F2.parentJoint] * F2.placement)
        v1, v2, a1, a2 = (get(model, data, F.parentJoint, F.placement, pin.LOCAL)
                          for get, F in ((pin.getFrameVelocity, F1), (pin.getFrameVelocity, F2),
                                         (pin.getFrameAcceleration, F1),
                                         (pin.getFrameAcceleration, F2)))
        rows.append((X.act(a2) - a1 - v1.cross(X.act(v2))).vector)
    return np.concatenate(rows)


def exact_forward(model: pin.Model, closures, actuated, q: np.ndarray, dq: np.ndarray,
                  tau_a: np.ndarray) -> np.ndarray:
    """ddq (nv,) solving Pinocchio's equations exactly for its rounded data: M ddq + h =
    S^T tau_a + J^T lambda and J ddq + gamma = 0 (M by crba, h by nonLinearEffects, J and
    gamma from :func:`_weld_accelerations`, its independent rows by a pivoted QR), by LU and
    three steps of refinement whose residuals are computed in rational arithmetic."""
    from fractions import Fraction

    from scipy.linalg import qr

    data = model.createData()
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    h = pin.nonLinearEffects(model, data, q, dq)
    tau = np.zeros(model.nv)
    tau[[model.joints[model.getJointId(n)].idx_v for n in actuated]] = tau_a
    gamma = _weld_accelerations(model, data, closures, q, dq, np.zeros(model.nv))
    J = np.column_stack([_weld_accelerations(model, data, closures, q, dq, e) - gamma
                         for e in np.eye(model.nv)])
    _, R, piv = qr(J.T, pivoting=True)
    rows = np.sort(piv[:int(np.sum(np.abs(np.diag(R)) > 1e-10 * abs(R[0, 0])))])
    J, gamma = J[rows], gamma[rows]
    nc = len(rows)
    A = np.block([[M, -J.T], [J, np.zeros((nc, nc))]])
    b = np.concatenate([tau - h, -gamma])
    A_exact = [[Fraction(v) for v in row] for row in A]
    b_exact = [Fraction(v) for v in b]
    x = np.linalg.solve(A, b)
    for _ in range(3):
        xs = [Fraction(v) for v in x]
        r = np.array([float(bi - sum(a * y for a, y in zip(row, xs, strict=True)))
                      for row, bi in zip(A_exact, b_exact, strict=True)])
        x = x + np.linalg.solve(A, r)
    return x[:model.nv]


def _energy_error(model: pin.Model, q: np.ndarray, ddq: np.ndarray, exact: np.ndarray) -> float:
    """|ddq - exact|_M / |exact|_M, the kinetic-energy metric of Pinocchio's M at q."""
    M = pin.crba(model, model.createData(), q)
    M = np.triu(M) + np.triu(M, 1).T
    e = ddq - exact
    return float(np.sqrt((e @ M @ e) / (exact @ M @ exact)))


def test_noc_and_constraint_dynamics_are_the_exact_solution_here(monkeypatch):
    """Who is right, by a third route: the exact solution of Pinocchio's own equations for its
    rounded data (rational residuals). noc and constraintDynamics are within 1e-10 of it in
    the kinetic-energy metric. The spins' accelerations themselves are determined by the data
    only to about (closure residual of q x closure force) / spin inertia: 1e-16 m x 1 N /
    3.2e-11 kg m^2, some 1e-8 here (another rounding of the closure Jacobian's zeros moves
    them that much), so the raw comparison with this route is at 1e-6; the former formula
    is off by more than that, 8.5e-6 at sample 0."""
    model, closures, q = tiny_spin_fivebar()
    res, check = judged(chain_of(model, closures, q), model, closures)
    for k in (0, 9, 19):
        exact = exact_forward(model, closures, ["crank1", "crank2"], res.q[k], res.dq[k],
                              res.tau_a[k])
        scale = max(float(np.linalg.norm(exact)), 1.0)
        for ddq in (check.ddq_pinocchio[k], res.ddq[k]):
            assert _energy_error(model, res.q[k], ddq, exact) < 1e-10
            assert np.linalg.norm(ddq - exact) < 1e-6 * scale
    monkeypatch.setattr(HybridTerms, "_hybrid_parts", _unprojected)
    former, _ = judged(chain_of(model, closures, q), model, closures)
    exact = exact_forward(model, closures, ["crank1", "crank2"], former.q[0], former.dq[0],
                          former.tau_a[0])
    assert np.linalg.norm(former.ddq[0] - exact) > 1e-6 * max(np.linalg.norm(exact), 1.0)
