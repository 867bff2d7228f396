"""The small Delta robot of ``robots/delta/`` (README there): files, kinematics, dynamics.

Clavel's Delta with **parallelogram** forearms jointed by revolutes: each parallelogram is a
planar loop closed by a 3-D point (one redundant row), and legs 2 and 3 hold the platform by a
hinge written as two point closures (one more redundant row each), so the chain has 21 closure
rows of rank 13 and 3 DoF. Measured on the aggressive motion below (101 samples over 1 s):

* URDF + YAML and MJCF give the same forces (1.1e-15 N m);
* assembly from the arm angles keeps them and closes the loops; the closed-form inverse
  kinematics below (each leg's centre line of length L_b from the elbow to the platform's
  attachment, written from the geometry) agrees with it; the platform does not rotate;
* constraintDynamics agrees (accelerations 1.7e-14, minimum-norm closure forces 1.9e-10
  relative; noc's are the minimum-norm ones by hand to 5e-15), forward dynamics inverts
  inverse dynamics (1.5e-13 rad/s^2), simulation conserves energy;
* MuJoCo: its M, bias and connect Jacobian give noc's torques to 9.4e-16 N m (bound 1e-9); its
  own simulation under them tracks the motion within 3.9e-7 rad over 0.5 s; lcaba equals noc's
  forward dynamics to 2.3e-10 rad/s^2 (mu 1e-2).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from robot_checks import ROBOTS, Engine, Sinusoids, forces_determined, lcaba, total_mass

import noc

FOLDER = ROBOTS / "delta"
URDF, YAML, MJCF = FOLDER / "delta.urdf", FOLDER / "delta.yaml", FOLDER / "delta.xml"

# The geometry and masses of robots/delta/README.md [m, rad, kg]
R_BASE, R_PLATFORM = 0.10, 0.03     # base and platform radii to the arm / wrist axes
LA, LB, HALF_WIDTH = 0.10, 0.22, 0.025   # arm, forearm (rod) length, half the bars' length
HOME = math.radians(30.0)           # arm angle below the horizontal at the zero pose
GAMMA = (0.0, 2.0 * math.pi / 3.0, 4.0 * math.pi / 3.0)
MASS = {"arm": 0.080, "bar": 0.010, "rod": 0.015, "platform": 0.100}
TOTAL_MASS = 3 * (MASS["arm"] + 2 * MASS["bar"] + 2 * MASS["rod"]) + MASS["platform"]  # 0.49

#: The aggressive motion: +-17, +-14, +-17 deg at 2, 2.5, 3 Hz about home (up to 107 rad/s^2).
MOTION = Sinusoids(np.zeros(3), np.array([0.30, 0.25, 0.30]),
                   2.0 * np.pi * np.array([2.0, 2.5, 3.0]), np.array([0.0, 1.0, 2.0]))

EZ = np.array([0.0, 0.0, 1.0])


def axes(i: int) -> tuple[np.ndarray, np.ndarray]:
    """u_i (radial) and t_i (the arm's axis, tangent) of leg i (0, 1, 2)."""
    g = GAMMA[i]
    return np.array([math.cos(g), math.sin(g), 0.0]), np.array([-math.sin(g), math.cos(g), 0.0])


def inverse(p: np.ndarray) -> np.ndarray:
    """The absolute arm angles [rad] (below the horizontal) that put the platform centre at p.

    Leg i: the elbow E_i = R u_i + L_a (cos t u_i - sin t z), the attachment P_i = p + r u_i,
    |P_i - E_i| = L_b (the parallelogram's centre line). With v = p + (r - R) u_i,
    a = v . u_i, c = v . z: a cos t - c sin t = K = (|v|^2 + L_a^2 - L_b^2) / (2 L_a), so
    t = -atan2(c, a) - acos(K / hypot(a, c)), the branch with the elbow out.
    """
    out = []
    for i in range(3):
        u, _ = axes(i)
        v = p + (R_PLATFORM - R_BASE) * u
        a, c = float(v @ u), float(v @ EZ)
        k = (float(v @ v) + LA * LA - LB * LB) / (2.0 * LA)
        out.append(-math.atan2(c, a) - math.acos(k / math.hypot(a, c)))
    return np.array(out)


def home_position() -> np.ndarray:
    """The platform centre at the zero pose [m]."""
    return np.array([0.0, 0.0, -LA * math.sin(HOME)
                     - math.sqrt(LB**2 - (R_BASE + LA * math.cos(HOME) - R_PLATFORM) ** 2)])


def placement(chain: noc.ClosedChain, q: np.ndarray, frame: str,
              kind: pin.FrameType = pin.FrameType.BODY) -> pin.SE3:
    """The placement of a frame (a link's body frame by default) at q."""
    data = chain.model.createData()
    pin.framesForwardKinematics(chain.model, data, q)
    return data.oMf[chain.model.getFrameId(frame, kind)]


@pytest.fixture(scope="module")
def urdf_chain():
    return noc.chain_from_urdf(URDF, closures=YAML)


@pytest.fixture(scope="module")
def mjcf_chain():
    return noc.chain_from_mjcf(MJCF)


@pytest.fixture(scope="module")
def motion():
    return MOTION(np.linspace(0.0, 1.0, 101))


@pytest.fixture(scope="module")
def result(urdf_chain, motion):
    return noc.inverse_dynamics_result(urdf_chain, *motion, q_guess=urdf_chain.q_reference)


# --------------------------------------------------------------------- the files, noc info


@pytest.mark.parametrize("which", ["urdf", "mjcf"])
def test_info_facts(which, urdf_chain, mjcf_chain):
    chain = urdf_chain if which == "urdf" else mjcf_chain
    assert (chain.nq, chain.nv, chain.na, chain.nc) == (16, 16, 3, 21)
    assert chain.actuated == ("theta1", "theta2", "theta3")
    assert [c.kind for c in chain.closures] == ["point"] * 7
    mob = chain.mobility
    assert (mob.rank, mob.dof, mob.redundant, mob.where) == (13, 3, 8, "reference")
    assert total_mass(chain) == pytest.approx(TOTAL_MASS, rel=1e-15)
    assert np.array_equal(chain.q_reference, np.zeros(16))
    assert np.linalg.norm(chain.residual(chain.q_reference)) < 1e-15
    kind = pin.FrameType.BODY if which == "urdf" else pin.FrameType.OP_FRAME   # a site
    tcp = placement(chain, chain.q_reference, "tcp", kind)
    np.testing.assert_allclose(tcp.translation, home_position(), rtol=0, atol=1e-15)
    np.testing.assert_allclose(tcp.rotation, np.eye(3), rtol=0, atol=1e-15)


def test_urdf_and_mjcf_have_the_same_bodies(urdf_chain, mjcf_chain):
    assert list(urdf_chain.model.names) == list(mjcf_chain.model.names)
    for j in range(1, urdf_chain.model.njoints):
        a, b = urdf_chain.model.inertias[j], mjcf_chain.model.inertias[j]
        assert a.mass == pytest.approx(b.mass, rel=1e-15)
        np.testing.assert_allclose(a.lever, b.lever, rtol=0, atol=1e-16)
        np.testing.assert_allclose(a.inertia, b.inertia, rtol=0, atol=1e-15 * 1e-4)
        assert urdf_chain.model.jointPlacements[j].isApprox(mjcf_chain.model.jointPlacements[j],
                                                            1e-14)


def test_two_motors_are_too_few():
    with pytest.raises(noc.MobilityError):
        noc.chain_from_urdf(URDF, ["theta1", "theta2"], closures=YAML)


def test_urdf_and_mjcf_give_the_same_forces(mjcf_chain, motion, result):
    tau_m = noc.inverse_dynamics(mjcf_chain, *motion, q_guess=mjcf_chain.q_reference)
    assert np.abs(result.tau_a).max() > 0.3                  # up to 0.38 N m
    assert np.abs(tau_m - result.tau_a).max() < 1e-10        # measured 1.1e-15 N m


# --------------------------------------------------------------------- kinematics


TARGETS = [home_position() + 0.03 * np.array(d) for d in
           ((0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1), (0, 0, -1), (-0.6, 0.6, 0.5),
            (0.5, -0.7, -0.5), (-0.7, -0.7, 0.0))]


def test_closed_form_inverse_kinematics_at_home():
    np.testing.assert_allclose(inverse(home_position()), [HOME] * 3, rtol=0, atol=1e-15)
    with pytest.raises(ValueError):                          # out of reach: acos > 1
        inverse(np.array([0.0, 0.0, -0.4]))


@pytest.mark.parametrize("how", ["chain.assemble", "noc.assemble", "from afar"])
def test_assembly_keeps_qa_and_agrees_with_the_closed_form(how, urdf_chain, rng):
    chain = urdf_chain
    worst = 0.0
    for p in TARGETS:
        qa = inverse(p) - HOME
        if how == "from afar":   # passive joints up to 0.3 rad off the assembly
            guess = chain.q_reference.copy()
            guess[chain.idx_u] += rng.uniform(-0.3, 0.3, len(chain.idx_u))
            q = noc.assemble(chain, qa, guess)
        else:
            q = chain.assemble(qa) if how == "chain.assemble" else noc.assemble(chain, qa)
        assert np.array_equal(chain.qa_of(q), qa)
        assert np.linalg.norm(chain.residual(q)) <= chain.tol
        tcp = placement(chain, q, "tcp")
        worst = max(worst, float(np.abs(tcp.translation - p).max()))
        # the parallelograms keep the platform's orientation, and each pair of rods parallel
        np.testing.assert_allclose(tcp.rotation, np.eye(3), rtol=0, atol=1e-12)
        for k in (1, 2, 3):
            ra, rb = (placement(chain, q, f"rod{k}{s}") for s in "ab")
            assert np.abs(ra.rotation[:, 0] - rb.rotation[:, 0]).max() < 1e-12
    assert worst < 1e-10                                     # measured 1.1e-16 m


# --------------------------------------------------------------------- noc dynamics


def test_constraint_dynamics_check(urdf_chain, motion, result):
    check = noc.check_constraint_dynamics(urdf_chain, *motion, q_guess=urdf_chain.q_reference)
    assert check.ok(1e-9)              # measured 1.7e-14 (accelerations), 1.9e-10 (forces)
    fault = noc.check_constraint_dynamics(urdf_chain, *motion, q_guess=urdf_chain.q_reference,
                                          tau_a=result.tau_a + [1e-6, 0.0, 0.0])
    assert not fault.ok(1e-9)                                # 2.9e-5


def test_closure_forces_are_the_minimum_norm_ones(urdf_chain, result):
    """By hand: lambda = pinv(J^T) (rnea(q, dq, ddq) - S^T tau_a), J the closures' {B} rows.

    Measured 5e-15 relative (Pinocchio's proximal constraintDynamics, the check above, gets
    within 2e-10 of it). A closure force changed along the 8-dimensional null space of J^T
    balances the same motion but is not the minimum-norm one.
    """
    from noc.assembly import residual_and_jacobian

    chain, model = urdf_chain, urdf_chain.model
    data = model.createData()
    for k in range(0, len(result.q), 10):
        q, dq, ddq = result.q[k], result.dq[k], result.ddq[k]
        tau = np.zeros(chain.nv)
        tau[chain.idx_a] = result.tau_a[k]
        rhs = pin.rnea(model, data, q, dq, ddq) - tau
        J = residual_and_jacobian(chain, q)[1]
        u, sv, vt = np.linalg.svd(J.T)
        assert np.count_nonzero(sv > 1e-10 * sv[0]) == 13
        lam = np.linalg.pinv(J.T, rcond=1e-10) @ rhs
        assert np.abs(J.T @ lam - rhs).max() < 1e-12              # consistent: 16 equations
        scale = np.abs(lam).max()
        assert np.abs(result.closure_forces[k] - lam).max() < 1e-12 * scale
        other = result.closure_forces[k] + 0.01 * scale * vt[-1]   # a null vector of J^T
        assert np.abs(J.T @ other - rhs).max() < 1e-12
        assert np.abs(other - lam).max() > 1e-3 * scale


def test_forward_inverts_inverse(urdf_chain, motion, result):
    ddqa = noc.forward_dynamics(urdf_chain, motion[0], motion[1], result.tau_a,
                                q_guess=urdf_chain.q_reference)
    assert np.abs(motion[2]).max() > 100.0
    assert np.abs(ddqa - motion[2]).max() < 1e-9             # measured 1.5e-13 rad/s^2


def _heavier_platform(chain: noc.ClosedChain, dm: float) -> noc.ClosedChain:
    model = pin.Model(chain.model)
    j = model.getJointId("wrist1")
    inertia = model.inertias[j]
    model.inertias[j] = pin.Inertia(inertia.mass + dm, inertia.lever, inertia.inertia)
    return noc.ClosedChain(model, chain.closures, chain.actuated)


def test_simulation_conserves_energy(urdf_chain):
    hold = noc.inverse_dynamics(urdf_chain, np.zeros(3), np.zeros(3), np.zeros(3))

    def forces(t, qa, dqa):
        return hold + 0.02 * np.array([math.sin(20.0 * t), math.cos(13.0 * t), 0.0])

    run = noc.simulate(urdf_chain, np.zeros(3), np.zeros(3), (0.0, 0.3), forces,
                       t_eval=np.linspace(0.0, 0.3, 31), q_guess=urdf_chain.q_reference)
    balance = np.abs(run.energy_balance).max()
    assert np.abs(run.work).max() > 1e-3                     # measured 0.037 J
    assert np.abs(run.qa).max() > 0.05                       # measured 0.13 rad
    assert run.max_closure_residual < 1e-12
    assert balance < 1e-10                                   # measured 7.3e-13 J
    wrong = _heavier_platform(urdf_chain, 1e-3)
    energies = np.array([sum(noc.energy(wrong, q, dq)) for q, dq in zip(run.q, run.dq,
                                                                       strict=True)])
    assert np.abs(run.work - (energies - energies[0])).max() > 1e-6   # measured 1.3e-4 J


# --------------------------------------------------------------------- MuJoCo


@pytest.fixture(scope="module")
def engine(urdf_chain):
    return Engine(MJCF, urdf_chain)


def test_mujoco_inverse_dynamics_equals_noc(engine, result):
    tau_mj, residual = engine.forces(result)
    assert engine.m.neq == 7 and engine.d.nefc == 21         # seven connects, no limit rows
    assert residual < 1e-12                                  # consistent system: 1.1e-15
    assert np.abs(tau_mj - result.tau_a).max() < 1e-9        # measured 9.4e-16 N m
    # 16 equations, 3 + 21 unknowns of rank 16: lambda is undetermined, the torques are not
    A = engine.inverse(result.q[7], result.dq[7], result.ddq[7])[2]
    assert np.linalg.matrix_rank(A) == 16 and forces_determined(A, 3)


@pytest.mark.parametrize("body", ["platform", "rod2b", "lower3"])
def test_planted_fault_a_wrong_mass_in_mujoco_fails(body, urdf_chain, result):
    engine = Engine(MJCF, urdf_chain)
    engine.m.body_mass[engine.m.body(body).id] += 1e-6
    mujoco.mj_setConst(engine.m, engine.d)
    tau_mj, _ = engine.forces(result)
    assert np.abs(tau_mj - result.tau_a).max() > 1e-7        # measured 1.3e-6 to 1.7e-6 N m


def _mid_forces(chain: noc.ClosedChain, dt: float, duration: float) -> np.ndarray:
    n = int(round(duration / dt))
    return noc.inverse_dynamics(chain, *MOTION((np.arange(n) + 0.5) * dt),
                                q_guess=chain.q_reference)


def test_mujoco_simulation_tracks_the_motion(urdf_chain):
    err, gap = Engine(MJCF, urdf_chain).track(MOTION, _mid_forces(urdf_chain, 1e-4, 0.5), 0.5)
    assert err < 6e-7                                        # measured 3.9e-7 rad
    assert gap < 7.5e-8                                      # measured 5.0e-8 m


def test_planted_fault_forces_of_a_wrong_model_do_not_track(urdf_chain):
    """Torques computed for a platform 1 g heavier drive MuJoCo's robot off the motion."""
    wrong = _heavier_platform(urdf_chain, 1e-3)
    err, _ = Engine(MJCF, urdf_chain).track(MOTION, _mid_forces(wrong, 1e-4, 0.5), 0.5)
    assert err > 10 * 6e-7                                   # measured 2.5e-2 rad


# --------------------------------------------------------------------- lcaba


def test_lcaba_equals_noc_forward_dynamics(urdf_chain, motion, result):
    """lcaba with 8 redundant rows (proximal mu) against noc, forces off the motion's."""
    tau = result.tau_a + [0.05, -0.03, 0.02]
    dda = noc.forward_dynamics(urdf_chain, motion[0], motion[1], tau,
                               q_guess=urdf_chain.q_reference)
    assert np.abs(dda - motion[2]).max() > 10.0
    ddq = lcaba(urdf_chain, result.q, result.dq, tau, 1e-2)
    assert np.abs(ddq[:, urdf_chain.idx_a] - dda).max() < 1e-9   # measured 2.3e-10 rad/s^2
    fault = lcaba(urdf_chain, result.q, result.dq, tau + [1e-6, 0.0, 0.0], 1e-2)
    assert np.abs(fault[:, urdf_chain.idx_a] - dda).max() > 1e-6  # 5.5e-4 rad/s^2
