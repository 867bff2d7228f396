"""The 3-RPS of robots/3rps/ (Tsai's manipulator): its two descriptions and its dynamics.

* The URDF + example-parallel-robots closure file and the MJCF load into the same closed chain
  (joints, degrees of freedom, masses) and give the same actuator forces (measured 3e-14 N of
  18 N).
* Assembly from motor positions keeps them and closes the loops; an independent inverse
  kinematics from the platform pose (z, theta, phi), written here after Tsai (the parasitic
  x, y and the rotation psi about z from the three revolute-plane constraints, then the leg
  lengths in closed form), gives the assembled configuration to 1e-10.
* Along an aggressive motion, inverse dynamics passes Pinocchio's ``constraintDynamics``
  (``noc.check_constraint_dynamics``), forward dynamics inverts it, and ``noc.simulate`` under
  the motion's forces conserves energy and follows the motion.
* MuJoCo, an independent engine: its rigid-body terms resolved with its equality-constraint
  Jacobian give noc's forces (measured 8e-14 N, bound 1e-9 N; a platform 1 g heavier in the
  MJCF is 5e-3 N off), and its simulation driven open loop by noc's forces tracks the motion
  over 0.5 s within 1.8e-7 m (bound 3e-7 m; the forces of a platform 1 g heavier: 7.9e-5 m
  over 0.2 s).

Joint values map by name; the spherical joint s1 is a quaternion in both engines, (x, y, z, w)
in Pinocchio and (w, x, y, z) in MuJoCo, with the angular velocity in the platform's frame in
both.
"""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

import noc

ROBOT = Path(__file__).resolve().parents[2] / "robots" / "3rps"
URDF, YAML, MJCF = ROBOT / "robot.urdf", ROBOT / "robot.yaml", ROBOT / "rps3.xml"

# The numbers of robots/3rps/README.md, written again here (not read from the files).
BASE_RADIUS, PLATFORM_RADIUS, HOME_HEIGHT = 0.20, 0.10, 0.35          # [m]
GAMMA = np.radians([0.0, 120.0, 240.0])                                 # leg angles
HOME_LENGTH = math.hypot(BASE_RADIUS - PLATFORM_RADIUS, HOME_HEIGHT)    # l0 [m]
HOME_TILT = math.atan2(PLATFORM_RADIUS - BASE_RADIUS, HOME_HEIGHT)      # beta0 [rad]
MASSES = {"r1": 0.8, "p1": 0.3, "s1": 1.5, "r2": 0.8, "p2": 0.3, "r3": 0.8, "p3": 0.3}


def _cylinder(m, r, length):
    """Principal moments [kg m^2] of a solid cylinder about its centre, its axis along z."""
    return np.diag([m * (3 * r * r + length**2) / 12] * 2 + [m * r * r / 2])


#: Each body's centre of mass in its joint frame [m] and inertia about it [kg m^2].
BODIES = {"r": ((0.0, 0.0, 0.125), _cylinder(0.8, 0.025, 0.25)),     # cylinder + motor
          "p": ((0.0, 0.0, -0.125), _cylinder(0.3, 0.01, 0.25)),     # piston rod
          "s": ((-PLATFORM_RADIUS, 0.0, 0.0), _cylinder(1.5, 0.12, 0.01))}  # platform disc
JOINTS = ["r1", "p1", "s1", "r2", "p2", "r3", "p3"]
ACTUATED = ("p1", "p2", "p3")

# The aggressive motion: each leg 3 cm at 2 Hz (phases 120 deg apart: tilts) plus a 2 cm heave
# at 1.5 Hz; accelerations up to 6.4 m/s^2, forces up to 18 N, tilts up to 19.5 deg, parasitic
# x, y up to 2.8 mm.
W1, W2, A1, A2 = 2 * math.pi * 2.0, 2 * math.pi * 1.5, 0.03, 0.02
PHASE = np.array([0.0, 2 * math.pi / 3, 4 * math.pi / 3])


def motion(t):
    """The motor positions [m], velocities and accelerations at times t, (N, 3) each."""
    t = np.asarray(t, dtype=float)[..., None]
    a = A1 * np.sin(W1 * t + PHASE) + A2 * np.sin(W2 * t)
    da = A1 * W1 * np.cos(W1 * t + PHASE) + A2 * W2 * np.cos(W2 * t)
    dda = -A1 * W1**2 * np.sin(W1 * t + PHASE) - A2 * W2**2 * np.sin(W2 * t)
    return a, da, dda


@pytest.fixture(scope="module")
def urdf_chain():
    return noc.chain_from_urdf(URDF, closures=YAML)


@pytest.fixture(scope="module")
def mjcf_chain():
    return noc.chain_from_mjcf(MJCF)


@pytest.fixture(scope="module")
def samples():
    return motion(np.linspace(0.0, 1.0, 41))


# --------------------------------------------------------------------- the descriptions


@pytest.mark.parametrize("which", ["urdf", "mjcf"])
def test_joints_dof_and_masses(which, urdf_chain, mjcf_chain):
    chain = urdf_chain if which == "urdf" else mjcf_chain
    model = chain.model
    assert list(model.names)[1:] == JOINTS
    assert (chain.nq, chain.nv, chain.nc, chain.na) == (10, 9, 6, 3)
    assert chain.actuated == ACTUATED
    assert model.joints[model.getJointId("s1")].shortname() == "JointModelSpherical"
    assert chain.mobility.dof == 3 and chain.mobility.rank == 6
    for name, mass in MASSES.items():
        inertia = model.inertias[model.getJointId(name)]
        assert inertia.mass == pytest.approx(mass, abs=1e-15)
        lever, rotational = BODIES[name[0]]
        assert np.abs(inertia.lever - lever).max() < 1e-15
        assert np.abs(inertia.inertia - rotational).max() < 1e-15
    total = sum(model.inertias[j].mass for j in range(1, model.njoints))
    assert total == pytest.approx(4.8, abs=1e-14)
    assert np.linalg.norm(chain.residual(chain.q_reference)) < 1e-15   # home closes the loops


def test_mujoco_loads_the_same_masses():
    m = mujoco.MjModel.from_xml_path(str(MJCF))
    assert (m.nq, m.nv, m.neq, m.nu) == (10, 9, 2, 3)
    assert float(m.body_mass.sum()) == pytest.approx(4.8, abs=1e-14)
    assert m.body_mass[m.body("platform").id] == 1.5


def test_the_two_descriptions_give_the_same_forces(urdf_chain, mjcf_chain, samples):
    tau_urdf = noc.inverse_dynamics(urdf_chain, *samples)
    tau_mjcf = noc.inverse_dynamics(mjcf_chain, *samples)
    assert np.abs(tau_urdf).max() > 15.0                       # measured 18.1 N
    assert np.abs(tau_urdf - tau_mjcf).max() < 1e-10           # measured 3e-14 N


def test_planted_fault_a_heavier_platform_in_the_mjcf_changes_the_forces(urdf_chain, samples,
                                                                          tmp_path):
    wrong = tmp_path / "rps3.xml"
    wrong.write_text(MJCF.read_text().replace('mass="1.5"', 'mass="1.501"'))
    tau = noc.inverse_dynamics(noc.chain_from_mjcf(wrong), *samples)
    assert np.abs(tau - noc.inverse_dynamics(urdf_chain, *samples)).max() > 1e-3  # 5.0e-3 N


def test_without_the_spherical_retyping_the_chain_has_one_degree_of_freedom(tmp_path):
    """s1 left a revolute: nv 7, rank 6, 1 DoF for 3 motors: redundantly actuated (issue 24),
    so three independent motor motions are refused as inconsistent, not given forces."""
    closures = tmp_path / "robot.yaml"
    closures.write_text("\n".join(line for line in YAML.read_text().splitlines()
                                  if not line.startswith("joint_")) + "\n")
    chain = noc.chain_from_urdf(URDF, closures=closures)
    assert (chain.dof, chain.idle, chain.internal_forces) == (1, (), 2)
    qa = chain.qa_of(chain.q_reference) + np.array([0.01, -0.01, 0.02])
    with pytest.raises(noc.InconsistentActuation):
        noc.inverse_dynamics(chain, qa, np.zeros(3), np.zeros(3))


# --------------------------------------------------------------------- kinematics


def _rot(axis: int, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    R = np.eye(3)
    R[i, i] = R[j, j] = c
    R[i, j], R[j, i] = -s, s
    return R


def inverse_kinematics(z: float, theta: float, phi: float):
    """Tsai's inverse kinematics of the 3-RPS from the platform pose (z, theta, phi).

    The platform's orientation is R = Rx(theta) Ry(phi) Rz(psi), its centre P = (x, y, z).
    Each revolute axis is tangent to the base circle, so B_i = P + R b_i stays in the
    vertical plane through the base centre and A_i: t_i . (P + R b_i) = 0 with
    t_i = (-sin g_i, cos g_i, 0). These three equations fix the parasitic x, y and psi; then
    the leg lengths are |B_i - A_i| and the revolute angles follow from B_i - A_i in the leg's
    plane.

    Returns:
        (P (3,), R (3, 3), leg extensions l_i - l0 (3,) [m], revolute angles from home (3,)).
    """
    A = BASE_RADIUS * np.stack([np.cos(GAMMA), np.sin(GAMMA), np.zeros(3)], axis=1)
    b = PLATFORM_RADIUS * np.stack([np.cos(GAMMA), np.sin(GAMMA), np.zeros(3)], axis=1)
    tangent = np.stack([-np.sin(GAMMA), np.cos(GAMMA), np.zeros(3)], axis=1)
    tilt = _rot(0, theta) @ _rot(1, phi)

    def planes(u):
        x, y, psi = u
        B = np.array([x, y, z]) + b @ (tilt @ _rot(2, psi)).T
        return np.einsum("ij,ij->i", tangent, B)

    def jacobian(u):
        dR = tilt @ _rot(2, u[2]) @ np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
        return np.column_stack([tangent[:, 0], tangent[:, 1],
                                np.einsum("ij,ij->i", tangent, b @ dR.T)])

    u = np.zeros(3)
    for _ in range(20):                      # Newton's method from the centred pose
        u = u - np.linalg.solve(jacobian(u), planes(u))
        if np.abs(planes(u)).max() < 1e-17:
            break
    assert np.abs(planes(u)).max() < 1e-16
    x, y, psi = u
    P, R = np.array([x, y, z]), tilt @ _rot(2, psi)
    legs = P + b @ R.T - A
    extension = np.linalg.norm(legs, axis=1) - HOME_LENGTH
    local = np.einsum("kji,kj->ki", np.stack([_rot(2, g) for g in GAMMA]), legs)
    revolute = np.arctan2(local[:, 0], local[:, 2]) - HOME_TILT
    return P, R, extension, revolute


_RNG = np.random.default_rng(20261215)
#: Home, three chosen poses, and 12 seeded random ones (z in [0.30, 0.40] m, tilts within
#: +-0.3 rad), every one within the legs' stroke.
POSES = [(0.35, 0.0, 0.0), (0.38, 0.2, -0.1), (0.30, -0.25, 0.15), (0.33, 0.05, 0.3)] + [
    (float(z), float(theta), float(phi)) for z, theta, phi in zip(
        _RNG.uniform(0.30, 0.40, 12), _RNG.uniform(-0.3, 0.3, 12), _RNG.uniform(-0.3, 0.3, 12),
        strict=True)]


@pytest.mark.parametrize("pose", POSES)
def test_assembly_from_motor_positions_matches_tsai(pose, urdf_chain):
    P, R, extension, revolute = inverse_kinematics(*pose)
    assert np.abs(extension).max() < 0.1                     # within the stroke
    chain = urdf_chain
    q = noc.assemble(chain, extension)
    assert np.array_equal(q[chain.idx_qa], extension)         # the motors are held exactly
    assert np.linalg.norm(chain.residual(q)) < 1e-12
    model, data = chain.model, chain.model.createData()
    pin.framesForwardKinematics(model, data, q)
    centre = data.oMf[model.getFrameId("platform_centre")]
    assert np.abs(centre.translation - P).max() < 1e-10
    assert np.abs(centre.rotation - R).max() < 1e-10
    angles = [q[model.joints[model.getJointId(f"r{i}")].idx_q] for i in (1, 2, 3)]
    assert np.abs(np.array(angles) - revolute).max() < 1e-10
    if pose[1:] != (0.0, 0.0):
        assert np.abs(P[:2]).max() > 1e-4                     # a parasitic motion exists


def test_the_inverse_kinematics_can_tell_a_wrong_pose(urdf_chain):
    """The check above is not vacuous: a 1e-6 rad error in a tilt shows far above 1e-10."""
    _, R, extension, _ = inverse_kinematics(0.36, 0.2 + 1e-6, -0.1)
    q = noc.assemble(urdf_chain, inverse_kinematics(0.36, 0.2, -0.1)[2])
    data = urdf_chain.model.createData()
    pin.framesForwardKinematics(urdf_chain.model, data, q)
    rotation = data.oMf[urdf_chain.model.getFrameId("platform_centre")].rotation
    assert np.abs(rotation - R).max() > 1e-7


def test_unreachable_motor_positions_raise_not_converged(urdf_chain):
    """Leg 1 0.96 m long, legs 2 and 3 0.11 m: no platform of radius 0.1 m fits."""
    with pytest.raises(noc.NotConverged):
        noc.assemble(urdf_chain, [0.6, -0.25, -0.25])


# --------------------------------------------------------------------- dynamics


def test_inverse_dynamics_passes_constraint_dynamics(urdf_chain, samples):
    check = noc.check_constraint_dynamics(urdf_chain, *samples)
    assert check.regularized == ()                  # every body has mass
    assert check.ok(1e-9)                           # measured 7e-15 and 2e-15
    tau = noc.inverse_dynamics(urdf_chain, *samples)
    wrong = noc.check_constraint_dynamics(urdf_chain, *samples, tau_a=tau + [1e-6, 0.0, 0.0])
    assert not wrong.ok(1e-9)                       # 2.8e-7


def test_forward_dynamics_inverts_inverse_dynamics(urdf_chain, samples):
    a, da, dda = samples
    tau = noc.inverse_dynamics(urdf_chain, a, da, dda)
    assert np.abs(noc.forward_dynamics(urdf_chain, a, da, tau) - dda).max() < 1e-9  # 1e-14
    other = tau + [5.0, -3.0, 2.0]
    dda_other = noc.forward_dynamics(urdf_chain, a, da, other)
    assert np.abs(dda_other - dda).max() > 1.0
    assert np.abs(noc.inverse_dynamics(urdf_chain, a, da, dda_other) - other).max() < 1e-9


def test_simulation_under_the_motions_forces_conserves_energy(urdf_chain):
    """noc.simulate (DOP853, rtol 1e-10, atol 1e-12) for 0.25 s under the exact forces."""
    chain = urdf_chain

    def forces(t, qa, dqa):
        return noc.inverse_dynamics(chain, *(x[0] for x in motion([t])))

    t = np.linspace(0.0, 0.25, 26)
    a0, da0, _ = motion([0.0])
    res = noc.simulate(chain, a0[0], da0[0], (0.0, 0.25), forces, t_eval=t)
    assert res.status == 0
    assert np.abs(res.total - res.total[0]).max() > 0.4         # the energy changes by 0.46 J
    assert np.abs(res.energy_balance).max() < 1e-9              # measured 4.1e-10 J
    assert np.abs(res.qa - motion(t)[0]).max() < 1e-10          # measured 1.7e-11 m
    assert res.max_closure_residual < 1e-12


# --------------------------------------------------------------------- MuJoCo


class Engine:
    """MuJoCo on rps3.xml with the maps to and from a noc chain's q, dq, ddq (by joint name)."""

    def __init__(self, chain: noc.ClosedChain, xml: str | None = None):
        self.m = (mujoco.MjModel.from_xml_path(str(MJCF)) if xml is None
                  else mujoco.MjModel.from_xml_string(xml))
        self.d = mujoco.MjData(self.m)
        model = chain.model
        self.joints = []                 # (pin idx_q, idx_v, MuJoCo qpos, qvel address, nv)
        for name in JOINTS:
            jm, jid = model.joints[model.getJointId(name)], self.m.joint(name).id
            self.joints.append((jm.idx_q, jm.idx_v, self.m.jnt_qposadr[jid],
                                self.m.jnt_dofadr[jid], jm.nv))
        self.act = np.array([self.m.jnt_dofadr[self.m.joint(n).id] for n in ACTUATED])
        self.act_q = np.array([self.m.jnt_qposadr[self.m.joint(n).id] for n in ACTUATED])

    def velocity(self, v: np.ndarray) -> np.ndarray:
        out = np.zeros(self.m.nv)
        for _, iv, _, dof, nv in self.joints:
            out[dof:dof + nv] = v[iv:iv + nv]
        return out

    def set_state(self, q: np.ndarray, dq: np.ndarray) -> None:
        for iq, _, adr, _, nv in self.joints:
            if nv == 1:
                self.d.qpos[adr] = q[iq]
            else:                         # Pinocchio (x, y, z, w) -> MuJoCo (w, x, y, z)
                self.d.qpos[adr:adr + 4] = np.roll(q[iq:iq + 4], 1)
        self.d.qvel[:] = self.velocity(dq)

    def inverse(self, q, dq, ddq) -> tuple[np.ndarray, float]:
        """M ddq + bias = S^T F + J_eq^T lambda by least squares: F (3,), the residual."""
        m, d = self.m, self.d
        self.set_state(q, dq)
        mujoco.mj_forward(m, d)
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        eq = d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        J = d.efc_J.reshape(d.nefc, m.nv)[eq]
        S = np.zeros((3, m.nv))
        S[np.arange(3), self.act] = 1.0
        A = np.hstack([S.T, J.T])
        rhs = M @ self.velocity(ddq) + d.qfrc_bias
        x = np.linalg.lstsq(A, rhs, rcond=None)[0]
        return x[:3], float(np.abs(A @ x - rhs).max())


def _mujoco_forces(engine: Engine, result: noc.InverseDynamicsResult) -> np.ndarray:
    out = [engine.inverse(q, v, a) for q, v, a in zip(result.q, result.dq, result.ddq,
                                                      strict=True)]
    assert max(r for _, r in out) < 1e-12            # square and regular: solved exactly
    return np.array([f for f, _ in out])


def test_mujoco_inverse_dynamics_equals_noc(urdf_chain, samples):
    result = noc.inverse_dynamics_result(urdf_chain, *samples)
    engine = Engine(urdf_chain)
    tau = _mujoco_forces(engine, result)
    assert engine.d.nefc == 6                          # only the two connects
    assert np.abs(tau - result.tau_a).max() < 1e-9    # measured 8e-14 N (forces up to 18 N)


def test_planted_fault_a_wrong_mass_in_mujoco_fails(urdf_chain, samples):
    result = noc.inverse_dynamics_result(urdf_chain, *samples)
    engine = Engine(urdf_chain, MJCF.read_text().replace('mass="1.5"', 'mass="1.501"'))
    assert np.abs(_mujoco_forces(engine, result) - result.tau_a).max() > 1e-3   # 5.0e-3 N


def track(chain: noc.ClosedChain, engine: Engine, duration: float = 0.5) -> float:
    """Open-loop mj_step (the file's RK4, 1e-4 s) under ``chain``'s forces along the motion.

    The force of step k is noc's inverse dynamics at t_k + dt/2, held over the step (MuJoCo
    keeps ctrl constant within a step); the start is the exact state at t = 0.

    Returns:
        max over the steps and legs of |a - a_ref| [m].
    """
    m, d = engine.m, engine.d
    dt = m.opt.timestep
    n = int(round(duration / dt))
    tau = noc.inverse_dynamics(chain, *motion((np.arange(n) + 0.5) * dt))
    ref = motion(np.arange(1, n + 1) * dt)[0]
    start = noc.inverse_dynamics_result(chain, *(x[0] for x in motion([0.0])))
    mujoco.mj_resetData(m, d)
    engine.set_state(start.q, start.dq)
    err = 0.0
    for k in range(n):
        d.ctrl[:] = tau[k]
        mujoco.mj_step(m, d)
        err = max(err, float(np.abs(d.qpos[engine.act_q] - ref[k]).max()))
    assert abs(d.time - duration) < 1e-9
    return err


def test_mujoco_simulation_tracks_the_motion(urdf_chain):
    """MuJoCo's connects are soft (solref 0.002 s, solimp 0.9999): the bound is measured.

    Measured over 0.5 s: 1.8e-7 m at the file's 1e-4 s (5.6e-7 m at 2e-4 s, 8.1e-8 m at
    5e-5 s); with MuJoCo's default solref and solimp 3.2e-3 m. Open loop, the error grows:
    6.7e-6 m after 1 s.
    """
    assert track(urdf_chain, Engine(urdf_chain)) < 3e-7


def test_planted_fault_forces_of_a_heavier_platform_do_not_track(urdf_chain, tmp_path):
    wrong = tmp_path / "rps3.xml"
    wrong.write_text(MJCF.read_text().replace('mass="1.5"', 'mass="1.501"'))
    # measured 7.9e-5 m over 0.2 s (the right forces: 1.6e-8 m)
    assert track(noc.chain_from_mjcf(wrong), Engine(urdf_chain), 0.2) > 1e-5
