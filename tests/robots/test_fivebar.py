"""The desktop five-bar of ``robots/fivebar/`` (README there): files, kinematics, dynamics.

Checked, with the figures measured on the aggressive motion below (201 samples over 1 s):

* the URDF + YAML closure file and the MJCF give the same chain facts and forces (3e-16 N m);
* the chain counts 2 degrees of freedom: a planar loop closed by a 3-D point, rank 2 of 3;
* assembly from the motor angles keeps them and closes the loop; the closed-form inverse
  kinematics below (two circle intersections, written from the geometry) agrees with it;
* inverse dynamics against Pinocchio's constraintDynamics (3e-15 relative), forward dynamics
  inverts it (1.4e-13 rad/s^2 of 107), simulation conserves energy;
* MuJoCo as an independent engine: its M, bias and connect Jacobian give noc's forces to 5e-16
  N m (bound 1e-9); its own simulation under noc's forces tracks the motion within 2.3e-6 rad
  over 0.5 s; Pinocchio's lcaba equals noc's forward dynamics to 3.6e-10 rad/s^2 (mu 1e-2).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from robot_checks import ROBOTS, Engine, Sinusoids, forces_determined, lcaba, total_mass

import noc

FOLDER = ROBOTS / "fivebar"
URDF, YAML, MJCF = FOLDER / "fivebar.urdf", FOLDER / "fivebar.yaml", FOLDER / "fivebar.xml"

# The geometry and masses of robots/fivebar/README.md [m, rad, kg]
BASE = 0.10                               # O1 = (-BASE/2, 0, 0), O2 = (BASE/2, 0, 0)
L1, L2 = 0.12, 0.16                       # proximal (crank) and distal links
HOME = (2.0 * math.pi / 3.0, math.pi / 3.0)   # crank angles at the zero pose, from +x to +z
MASS = {"proximal": 0.060, "distal": 0.045, "effector": 0.030}
TOTAL_MASS = 2 * MASS["proximal"] + 2 * MASS["distal"] + MASS["effector"]   # 0.24 kg

#: The aggressive motion: +-20 deg at 2 Hz and +-17 deg at 3 Hz about home (up to 107 rad/s^2).
MOTION = Sinusoids(np.zeros(2), np.array([0.35, 0.30]), 2.0 * np.pi * np.array([2.0, 3.0]),
                   np.array([0.0, 0.7]))


def pivots() -> tuple[np.ndarray, np.ndarray]:
    """O1, O2 in the (x, z) plane [m]."""
    return np.array([-BASE / 2, 0.0]), np.array([BASE / 2, 0.0])


def direct(theta: np.ndarray) -> np.ndarray:
    """P (x, z) [m] from the absolute crank angles: the intersection above A1 A2."""
    o1, o2 = pivots()
    a1 = o1 + L1 * np.array([math.cos(theta[0]), math.sin(theta[0])])
    a2 = o2 + L1 * np.array([math.cos(theta[1]), math.sin(theta[1])])
    d = a2 - a1
    dist = float(np.linalg.norm(d))
    h = math.sqrt(L2**2 - (dist / 2) ** 2)
    return a1 + d / 2 + h * np.array([-d[1], d[0]]) / dist


def inverse(p: np.ndarray) -> np.ndarray:
    """The absolute crank angles [rad] that put the distal joint at P (x, z), elbows out.

    Leg i: |P - O_i - L1 (cos t, sin t)| = L2 gives (P - O_i) . (cos t, sin t) = c with
    c = (|P - O_i|^2 + L1^2 - L2^2) / (2 L1), so t = atan2(P - O_i) +- acos(c / |P - O_i|):
    + for the left leg (elbow to the left), - for the right one.
    """
    out = []
    for o, sign in zip(pivots(), (1.0, -1.0), strict=True):
        v = p - o
        r = float(np.linalg.norm(v))
        c = (r * r + L1 * L1 - L2 * L2) / (2.0 * L1)
        out.append(math.atan2(v[1], v[0]) + sign * math.acos(c / r))
    return np.array(out)


def xz(chain: noc.ClosedChain, q: np.ndarray, frame: str = "effector") -> np.ndarray:
    """The (x, z) position of a frame at q [m] (and checks that y is 0)."""
    data = chain.model.createData()
    pin.framesForwardKinematics(chain.model, data, q)
    p = data.oMf[chain.model.getFrameId(frame)].translation
    assert abs(p[1]) < 1e-15
    return p[[0, 2]]


@pytest.fixture(scope="module")
def urdf_chain():
    return noc.chain_from_urdf(URDF, closures=YAML)


@pytest.fixture(scope="module")
def mjcf_chain():
    return noc.chain_from_mjcf(MJCF)


@pytest.fixture(scope="module")
def motion():
    return MOTION(np.linspace(0.0, 1.0, 201))


@pytest.fixture(scope="module")
def result(urdf_chain, motion):
    return noc.inverse_dynamics_result(urdf_chain, *motion, q_guess=urdf_chain.q_reference)


# --------------------------------------------------------------------- the files, noc info


@pytest.mark.parametrize("which", ["urdf", "mjcf"])
def test_info_facts(which, urdf_chain, mjcf_chain):
    chain = urdf_chain if which == "urdf" else mjcf_chain
    assert (chain.nq, chain.nv, chain.na, chain.nc) == (4, 4, 2, 3)
    assert chain.actuated == ("theta1", "theta2")
    assert chain.body_names == ["theta1", "elbow1", "theta2", "elbow2"]
    assert [c.kind for c in chain.closures] == ["point"]
    if which == "urdf":
        assert chain.closures == (noc.Closure("tip1", "tip2", "point"),)
    mob = chain.mobility
    assert (mob.rank, mob.dof, mob.redundant, mob.where) == (2, 2, 1, "reference")
    assert total_mass(chain) == pytest.approx(TOTAL_MASS, rel=1e-15)
    # the zero pose is the home pose: it closes the loop, and P is where the geometry puts it
    assert np.array_equal(chain.q_reference, np.zeros(4))
    assert np.linalg.norm(chain.residual(chain.q_reference)) < 1e-15
    np.testing.assert_allclose(xz(chain, chain.q_reference), direct(np.array(HOME)),
                               rtol=0, atol=1e-15)


def test_urdf_and_mjcf_have_the_same_bodies(urdf_chain, mjcf_chain):
    for j in range(1, urdf_chain.model.njoints):
        a, b = urdf_chain.model.inertias[j], mjcf_chain.model.inertias[j]
        assert a.mass == pytest.approx(b.mass, rel=1e-15)
        np.testing.assert_allclose(a.lever, b.lever, rtol=0, atol=1e-16)
        np.testing.assert_allclose(a.inertia, b.inertia, rtol=0, atol=1e-18)
        pa, pb = urdf_chain.model.jointPlacements[j], mjcf_chain.model.jointPlacements[j]
        assert pa.isApprox(pb, 1e-14)
    assert [urdf_chain.model.inertias[j].mass for j in range(1, 5)] == pytest.approx(
        [MASS["proximal"], MASS["distal"] + MASS["effector"], MASS["proximal"],
         MASS["distal"]], rel=1e-15)


def test_one_motor_is_too_few():
    """The count is made, not assumed: 2 DoF with one actuated joint is a MobilityError."""
    with pytest.raises(noc.MobilityError):
        noc.chain_from_urdf(URDF, ["theta1"], closures=YAML)


def test_urdf_and_mjcf_give_the_same_forces(urdf_chain, mjcf_chain, motion, result):
    tau_m = noc.inverse_dynamics(mjcf_chain, *motion, q_guess=mjcf_chain.q_reference)
    assert np.abs(result.tau_a).max() > 0.3                  # up to 0.31 N m
    assert np.abs(tau_m - result.tau_a).max() < 1e-10        # measured 3e-16 N m


# --------------------------------------------------------------------- kinematics


TARGETS = [direct(np.array(HOME)) + 0.02 * np.array([math.cos(a), math.sin(a)]) * s
           for s in (0.5, 1.0) for a in np.linspace(0.0, 2.0 * math.pi, 6, endpoint=False)]


@pytest.mark.parametrize("how", ["chain.assemble", "noc.assemble", "from afar"])
def test_assembly_keeps_qa_and_agrees_with_the_closed_form(how, urdf_chain, rng):
    chain = urdf_chain
    home = np.array(HOME)
    worst = 0.0
    for p in TARGETS:
        qa = inverse(p) - home
        if how == "from afar":   # passive joints up to 0.3 rad off the assembly
            guess = chain.q_reference.copy()
            guess[chain.idx_u] += rng.uniform(-0.3, 0.3, len(chain.idx_u))
            q = noc.assemble(chain, qa, guess)
        else:
            q = chain.assemble(qa) if how == "chain.assemble" else noc.assemble(chain, qa)
        assert np.array_equal(chain.qa_of(q), qa)
        assert np.linalg.norm(chain.residual(q)) <= chain.tol
        worst = max(worst, float(np.abs(xz(chain, q) - p).max()))
        # the elbows: distal link i points from A_i to P
        for i, o in enumerate(pivots()):
            t = inverse(p)[i]
            a = o + L1 * np.array([math.cos(t), math.sin(t)])
            np.testing.assert_allclose(xz(chain, q, f"tip{i + 1}"), p, rtol=0, atol=1e-10)
            phi = math.atan2(p[1] - a[1], p[0] - a[0])
            elbow = q[chain.model.joints[chain.model.getJointId(f"elbow{i + 1}")].idx_q]
            elbow0 = math.atan2(*(direct(home) - (o + L1 * np.array(
                [math.cos(home[i]), math.sin(home[i])])))[::-1]) - home[i]
            assert abs(math.remainder(t + elbow + elbow0 - phi, 2 * math.pi)) < 1e-10
    assert worst < 1e-10                                    # measured 3e-17 m


def test_closed_form_direct_and_inverse_agree():
    for p in TARGETS:
        np.testing.assert_allclose(direct(inverse(p)), p, rtol=0, atol=1e-15)
    with pytest.raises(ValueError):                          # out of reach: acos > 1
        inverse(np.array([0.0, L1 + L2 + 0.01]))


# --------------------------------------------------------------------- noc dynamics


def test_constraint_dynamics_check(urdf_chain, motion, result):
    check = noc.check_constraint_dynamics(urdf_chain, *motion, q_guess=urdf_chain.q_reference)
    assert check.ok(1e-9)                                    # measured 3e-15
    assert check.regularized == ()
    fault = noc.check_constraint_dynamics(urdf_chain, *motion, q_guess=urdf_chain.q_reference,
                                          tau_a=result.tau_a + [1e-6, 0.0])
    assert not fault.ok(1e-9)                                # 4e-5


def test_forward_inverts_inverse(urdf_chain, motion, result):
    ddqa = noc.forward_dynamics(urdf_chain, motion[0], motion[1], result.tau_a,
                                q_guess=urdf_chain.q_reference)
    assert np.abs(motion[2]).max() > 100.0
    assert np.abs(ddqa - motion[2]).max() < 1e-9             # measured 1.4e-13 rad/s^2


def _hold(chain: noc.ClosedChain) -> np.ndarray:
    return noc.inverse_dynamics(chain, np.zeros(2), np.zeros(2), np.zeros(2))


def test_simulation_conserves_energy(urdf_chain):
    hold = _hold(urdf_chain)

    def forces(t, qa, dqa):
        return hold + 0.02 * np.array([math.sin(20.0 * t), math.cos(13.0 * t)])

    run = noc.simulate(urdf_chain, np.zeros(2), np.zeros(2), (0.0, 0.4), forces,
                       t_eval=np.linspace(0.0, 0.4, 41), q_guess=urdf_chain.q_reference)
    balance = np.abs(run.energy_balance).max()
    assert np.abs(run.work).max() > 1e-3                     # the forces do work
    assert np.abs(run.qa).max() > 0.1                        # and move the robot
    assert run.max_closure_residual < 1e-12
    assert balance < 1e-10                                   # measured 1.7e-12 J (work 0.029 J)
    # planted fault: the energy of a robot with a 1 g heavier effector does not balance
    model = pin.Model(urdf_chain.model)
    j = model.getJointId("elbow1")
    inertia = model.inertias[j]
    model.inertias[j] = pin.Inertia(inertia.mass + 1e-3, inertia.lever, inertia.inertia)
    wrong = noc.ClosedChain(model, urdf_chain.closures, urdf_chain.actuated)
    energies = np.array([sum(noc.energy(wrong, q, dq)) for q, dq in zip(run.q, run.dq,
                                                                       strict=True)])
    assert np.abs(run.work - (energies - energies[0])).max() > 1e-6   # 5.0e-5 J


# --------------------------------------------------------------------- MuJoCo


@pytest.fixture(scope="module")
def engine(urdf_chain):
    return Engine(MJCF, urdf_chain)


def test_mujoco_inverse_dynamics_equals_noc(engine, result):
    tau_mj, residual = engine.forces(result)
    assert engine.m.neq == 1 and engine.d.nefc == 3          # one connect, no limit rows
    assert residual < 1e-12                                  # consistent system: 2e-16
    assert np.abs(tau_mj - result.tau_a).max() < 1e-9        # measured 5e-16 N m
    # the redundant row (out of the plane) leaves lambda, not the forces, undetermined
    A = engine.inverse(result.q[7], result.dq[7], result.ddq[7])[2]
    assert np.linalg.matrix_rank(A) == 4 and forces_determined(A, 2)


@pytest.mark.parametrize("body", ["effector", "distal2"])
def test_planted_fault_a_wrong_mass_in_mujoco_fails(body, urdf_chain, result):
    engine = Engine(MJCF, urdf_chain)
    engine.m.body_mass[engine.m.body(body).id] += 1e-6
    mujoco.mj_setConst(engine.m, engine.d)
    tau_mj, _ = engine.forces(result)
    assert np.abs(tau_mj - result.tau_a).max() > 1e-7        # measured 3.0e-6 / 2.6e-6 N m


def _mid_forces(chain: noc.ClosedChain, dt: float, duration: float) -> np.ndarray:
    n = int(round(duration / dt))
    return noc.inverse_dynamics(chain, *MOTION((np.arange(n) + 0.5) * dt),
                                q_guess=chain.q_reference)


def test_mujoco_simulation_tracks_the_motion(urdf_chain):
    engine = Engine(MJCF, urdf_chain)
    err, gap = engine.track(MOTION, _mid_forces(urdf_chain, 1e-4, 0.5), 0.5)
    assert err < 3.5e-6                                      # measured 2.3e-6 rad
    assert gap < 1.3e-8                                      # measured 8.5e-9 m


def test_planted_fault_forces_of_a_wrong_model_do_not_track(urdf_chain):
    """Forces computed for an effector 1 g heavier drive MuJoCo's robot off the motion."""
    model = pin.Model(urdf_chain.model)
    j = model.getJointId("elbow1")
    inertia = model.inertias[j]
    model.inertias[j] = pin.Inertia(inertia.mass + 1e-3, inertia.lever, inertia.inertia)
    wrong = noc.ClosedChain(model, urdf_chain.closures, urdf_chain.actuated)
    err, _ = Engine(MJCF, urdf_chain).track(MOTION, _mid_forces(wrong, 1e-4, 0.5), 0.5)
    assert err > 10 * 3.5e-6                                 # measured 1.0 rad: open loop diverges


# --------------------------------------------------------------------- lcaba


def test_lcaba_equals_noc_forward_dynamics(urdf_chain, motion, result):
    """lcaba (redundant point closure, proximal mu) against noc, forces off the motion's."""
    tau = result.tau_a + [0.05, -0.03]
    dda = noc.forward_dynamics(urdf_chain, motion[0], motion[1], tau,
                               q_guess=urdf_chain.q_reference)
    assert np.abs(dda - motion[2]).max() > 10.0
    ddq = lcaba(urdf_chain, result.q, result.dq, tau, 1e-2)
    assert np.abs(ddq[:, urdf_chain.idx_a] - dda).max() < 1e-9   # measured 3.6e-10 rad/s^2
    fault = lcaba(urdf_chain, result.q, result.dq, tau + [1e-6, 0.0], 1e-2)
    assert np.abs(fault[:, urdf_chain.idx_a] - dda).max() > 1e-6  # 1.0e-3 rad/s^2
