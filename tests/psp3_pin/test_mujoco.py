"""MuJoCo as an independent engine for the 3-PSP (issue 14), and Pinocchio's lcaba.

* Inverse dynamics: at loop-consistent states of the aggressive motion, MuJoCo's rigid-body
  terms (``mj_fullM``, ``qfrc_bias``) resolved with its equality-constraint Jacobian (the
  ``efc_J`` rows of the two connects), M ddq + bias = S^T F + J^T lambda by least squares, give
  the actuator forces of ``noc.inverse_dynamics`` and ``FastDynamics``. Measured: 8e-14 N
  (forces up to 19 N); no tiny-mass workaround is involved (``psp3_pin.model.mjcf``
  redistributes the inertia exactly), so the bound is 1e-9 N with a wide margin.
* Forward simulation: ``mj_step`` (RK4, 1e-4 s), open loop under noc's forces (evaluated at
  the middle of each step and held over it), tracks the motion over 0.5 s. MuJoCo's connects
  are soft; the bounds below are the measured max |a - a_ref| with a margin of about 1.5.
* lcaba: Pinocchio's loop-constrained ABA against ``noc.forward_dynamics`` on every cut.

Joint values map by name: the MJCF has the joints of Pinocchio's spherical cut, all one-dof.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from common import NONSYM

import noc
from noc.verify import regularized_chain, rigid_constraints
from psp3_pin import Psp3
from psp3_pin.fast import FastDynamics
from psp3_pin.model import CUTS, Psp3Params
from psp3_pin.model.mjcf import mjcf_string
from psp3_pin.trajectories import aggressive

#: MuJoCo's default connect settings, and the stiff ones of the generated file.
MUJOCO_DEFAULT = ((0.02, 1.0), (0.9, 0.95, 0.001, 0.5, 2.0))
STIFF_IMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)


class Engine:
    """A MuJoCo model of the 3-PSP with the index maps to Pinocchio's spherical cut."""

    def __init__(self, params: Psp3Params | None = None, xml: str | None = None, **options):
        self.robot = Psp3(params)
        self.m = mujoco.MjModel.from_xml_string(xml or mjcf_string(params, **options))
        self.d = mujoco.MjData(self.m)
        pm = self.robot.model("spherical")
        names = [pm.names[j] for j in range(1, pm.njoints)]
        self.pin_idx = np.array([pm.joints[pm.getJointId(n)].idx_q for n in names])
        self.mj_idx = np.array([self.m.jnt_qposadr[self.m.joint(n).id] for n in names])
        assert np.array_equal(self.mj_idx, [self.m.jnt_dofadr[self.m.joint(n).id]
                                            for n in names])  # all one-dof: qpos = qvel index
        self.act = np.array([self.m.jnt_dofadr[self.m.joint(n).id] for n in ("a1", "a2", "a3")])

    def set_state(self, q: np.ndarray, dq: np.ndarray) -> None:
        """Pinocchio's spherical-cut q, dq (9,) into MuJoCo's qpos, qvel, by joint name."""
        self.d.qpos[self.mj_idx] = q[self.pin_idx]
        self.d.qvel[self.mj_idx] = dq[self.pin_idx]

    def inverse(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray, float]:
        """Actuator forces (3,) [N], connect forces (6,) and the least-squares residual.

        M ddq + qfrc_bias = S^T F + J_eq^T lambda at the state (q, dq, ddq) of the spherical
        cut; J_eq the ``efc_J`` rows of the equality constraints after ``mj_forward``.
        """
        m, d = self.m, self.d
        self.set_state(q, dq)
        mujoco.mj_forward(m, d)
        qacc = np.zeros(m.nv)
        qacc[self.mj_idx] = ddq[self.pin_idx]
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        eq = d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        J = d.efc_J.reshape(d.nefc, m.nv)[eq]
        S = np.zeros((3, m.nv))
        S[np.arange(3), self.act] = 1.0
        A = np.hstack([S.T, J.T])
        rhs = M @ qacc + d.qfrc_bias
        x = np.linalg.lstsq(A, rhs, rcond=None)[0]
        return x[:3], x[3:], float(np.abs(A @ x - rhs).max())


@pytest.fixture(scope="module")
def motion():
    return aggressive().sample(41)


@pytest.fixture(scope="module")
def engine():
    return Engine()


def _mujoco_forces(engine: Engine, traj) -> np.ndarray:
    q, dq, ddq = engine.robot.state(traj.a, traj.da, traj.dda, "spherical")
    return np.array([engine.inverse(q[k], dq[k], ddq[k])[0] for k in range(len(traj.t))])


# --------------------------------------------------------------------- inverse dynamics


def test_inverse_dynamics_equals_noc_and_fast(engine, motion):
    chain = engine.robot.chain("spherical")
    q, dq, ddq = engine.robot.state(motion.a, motion.da, motion.dda, "spherical")
    tau_noc = noc.inverse_dynamics(chain, motion.a, motion.da, motion.dda)
    tau_fast = FastDynamics(engine.robot).inverse(motion.a, motion.da, motion.dda)
    out = [engine.inverse(q[k], dq[k], ddq[k]) for k in range(len(motion.t))]
    tau_mj = np.array([o[0] for o in out])
    assert engine.d.nefc == 6 and engine.m.neq == 2  # only the two connects, no limit rows
    assert max(o[2] for o in out) < 1e-12           # square, regular system: solved exactly
    assert np.abs(tau_noc).max() > 15.0             # the aggressive motion: up to 19 N
    assert np.abs(tau_mj - tau_noc).max() < 1e-9    # measured 8e-14 N
    assert np.abs(tau_mj - tau_fast).max() < 1e-9


def test_the_state_is_loop_consistent_in_mujoco(engine, motion):
    q, dq, _ = engine.robot.state(motion.a, motion.da, None, "spherical")
    m, d = engine.m, engine.d
    for k in range(0, len(motion.t), 5):
        engine.set_state(q[k], dq[k])
        mujoco.mj_forward(m, d)
        eq = d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        J = d.efc_J.reshape(d.nefc, m.nv)[eq]
        assert np.abs(d.efc_pos[eq]).max() < 1e-15            # positions closed: 6e-17 m
        assert np.abs(J @ d.qvel).max() < 1e-14               # velocities closed
        pose = engine.robot.direct_kinematics(motion.a[k])
        np.testing.assert_allclose(d.xpos[m.body("platform").id], pose.position, atol=1e-15)
        np.testing.assert_allclose(d.xmat[m.body("platform").id].reshape(3, 3), pose.rotation,
                                   atol=1e-15)


def test_the_nonsymmetric_robot_agrees(motion):
    traj = aggressive(NONSYM).sample(21)
    engine = Engine(NONSYM)
    tau_mj = _mujoco_forces(engine, traj)
    tau_noc = noc.inverse_dynamics(engine.robot.chain("spherical"), traj.a, traj.da, traj.dda)
    assert np.abs(tau_mj - tau_noc).max() < 1e-9


def test_moving_mass_between_bodies_that_move_together_changes_nothing(motion):
    """The MJCF's redistribution is exact: more of it is still exact; a wrong one is not."""
    traj = aggressive().sample(11)
    reference = _mujoco_forces(Engine(), traj)
    engine = Engine()
    m = engine.m
    s2, c2, s1 = (m.body(n).id for n in ("slider2", "collar2", "slider1"))
    m.body_mass[c2] += 0.2      # the same point S_2 in the closed chain
    m.body_mass[s2] -= 0.2
    mujoco.mj_setConst(m, engine.d)   # derived constants (subtree masses) follow the change
    assert np.abs(_mujoco_forces(engine, traj) - reference).max() < 1e-12
    m.body_mass[s2] += 0.1      # planted fault: 0.1 kg moved from S_2 to S_1
    m.body_mass[s1] -= 0.1
    mujoco.mj_setConst(m, engine.d)
    assert np.abs(_mujoco_forces(engine, traj) - reference).max() > 0.1


@pytest.mark.parametrize("change", [{"platform_mass": 1.0 + 1e-6},
                                    {"slider_mass": 0.5 + 1e-6},
                                    {"platform_inertia": ((5.655e-3, 0.0, 0.0),
                                                          (0.0, 5.655e-3 + 1e-6, 0.0),
                                                          (0.0, 0.0, 1.131e-2))}])
def test_planted_fault_a_perturbed_mass_in_the_mjcf_fails(change, motion):
    """A 1e-6 change of one mass or inertia in the MJCF moves the forces far beyond 1e-9 N."""
    robot = Psp3()
    tau_noc = noc.inverse_dynamics(robot.chain("spherical"), motion.a, motion.da, motion.dda)
    wrong = mjcf_string(Psp3Params().replace(**change))
    tau_mj = _mujoco_forces(Engine(xml=wrong), motion)
    assert np.abs(tau_mj - tau_noc).max() > 1e-7


# --------------------------------------------------------------------- forward simulation


def track(engine: Engine, duration: float = 0.5, forces=None) -> tuple[float, float]:
    """Open-loop mj_step under noc's forces along the aggressive motion.

    The force of step k is the exact inverse dynamics at t_k + dt/2 (FastDynamics, equal to
    noc's to 1e-12), held over the step (MuJoCo keeps ctrl constant within an RK4 step).

    Returns:
        max over the steps of max_i |a_i - a_ref,i| [m], and the largest connect violation
        |S_i(platform side) - S_i(slider)| [m].
    """
    m, d = engine.m, engine.d
    dt = m.opt.timestep
    n = int(round(duration / dt))
    motion = aggressive(engine.robot.params)
    mid = motion.evaluate((np.arange(n) + 0.5) * dt)
    fast = FastDynamics(engine.robot) if forces is None else forces
    tau = fast.inverse(mid.a, mid.da, mid.dda)
    ref = motion.evaluate(np.arange(1, n + 1) * dt).a
    a0, da0, _ = motion.state(0.0)
    mujoco.mj_resetData(m, d)
    q, dq, _ = engine.robot.state(a0, da0, None, "spherical")
    engine.set_state(q, dq)
    sites = [(m.site(f"loop_{i}_point_1").id, m.site(f"loop_{i}_point_2").id) for i in (2, 3)]
    err = viol = 0.0
    for k in range(n):
        d.ctrl[:] = tau[k]
        mujoco.mj_step(m, d)
        err = max(err, float(np.abs(d.qpos[engine.act] - ref[k]).max()))
        viol = max(viol, max(float(np.abs(d.site_xpos[s1] - d.site_xpos[s2]).max())
                             for s1, s2 in sites))
    assert abs(d.time - duration) < 1e-9
    return err, viol


#: (solref, solimp, integrator) -> measured max |a - a_ref| [m] and max connect violation [m]
#: over 0.5 s at the time step 1e-4 s.
TRACKING = [
    ((0.02, 1.0), MUJOCO_DEFAULT[1], "RK4", 9.20e-4, 1.31e-3),    # MuJoCo's defaults
    ((0.02, 1.0), STIFF_IMP, "RK4", 1.76e-6, 2.61e-6),
    ((0.005, 1.0), STIFF_IMP, "RK4", 1.05e-7, 1.70e-7),
    ((0.002, 1.0), STIFF_IMP, "RK4", 3.94e-8, 2.72e-8),           # the generated file's
    ((0.002, 1.0), STIFF_IMP, "implicitfast", 1.16e-4, 7.40e-7),  # first order in dt
]


@pytest.mark.parametrize(("solref", "solimp", "integrator", "error", "violation"), TRACKING)
def test_mujoco_simulation_tracks_the_motion(solref, solimp, integrator, error, violation):
    engine = Engine(solref=solref, solimp=solimp, integrator=integrator)
    err, viol = track(engine)
    assert err < 1.5 * error
    assert viol < 1.5 * violation


@pytest.mark.parametrize(("solref", "solimp", "measured"), [
    (*MUJOCO_DEFAULT, 5.13), ((0.002, 1.0), STIFF_IMP, 5.18e-3)])
def test_mujoco_forward_acceleration_at_the_exact_state(solref, solimp, measured, motion):
    """mj_forward's soft connects under noc's forces, at the exact state, 41 samples.

    The impedance d0 < 1 leaves a share (1 - d0) / d0 of the constraint unenforced: with
    MuJoCo's defaults the actuated accelerations are off by 5.1 m/s^2 (of 16.6), with the
    stiff setting by 5.2e-3 m/s^2 (d0 = 0.9999 is MuJoCo's largest, mjMAXIMP). The tracking
    above stays far tighter because the connects' spring-damper pulls the drift back.
    """
    engine = Engine(solref=solref, solimp=solimp)
    tau = FastDynamics(engine.robot).inverse(motion.a, motion.da, motion.dda)
    q, dq, _ = engine.robot.state(motion.a, motion.da, None, "spherical")
    err = 0.0
    for k in range(len(motion.t)):
        engine.set_state(q[k], dq[k])
        engine.d.ctrl[:] = tau[k]
        mujoco.mj_forward(engine.m, engine.d)
        err = max(err, float(np.abs(engine.d.qacc[engine.act] - motion.dda[k]).max()))
    assert 0.5 * measured < err < 1.5 * measured


def test_tracking_of_the_stiff_setting_is_second_order_in_the_step():
    """With stiff connects the error is the force's hold over a step: it scales as dt^2."""
    coarse, _ = track(Engine(timestep=2e-4))     # measured 1.60e-7 m
    fine, _ = track(Engine(timestep=1e-4))       # measured 3.94e-8 m
    assert 3.0 < coarse / fine < 5.0
    assert fine < 6e-8


def test_planted_fault_forces_of_a_wrong_model_do_not_track():
    """Forces computed for a platform 1 g heavier drive the platform off the motion."""
    wrong = FastDynamics(Psp3Params(platform_mass=1.001))
    err, _ = track(Engine(), forces=wrong)
    assert err > 10 * 6e-8


# --------------------------------------------------------------------- lcaba


def _lcaba(chain: noc.ClosedChain, q: np.ndarray, dq: np.ndarray, tau_a: np.ndarray,
           mu: float) -> np.ndarray:
    """Pinocchio's lcaba on the chain's tree and closures: ddq (N, nv) for tau = S^T tau_a."""
    model = chain.model
    data = model.createData()
    cms, cds = rigid_constraints(chain)
    pin.computeJointMinimalOrdering(model, data, cms)
    ia = [model.joints[model.getJointId(n)].idx_v for n in chain.actuated]
    out = []
    for qk, dqk, tk in zip(q, dq, tau_a, strict=True):
        tau = np.zeros(model.nv)
        tau[ia] = tk
        out.append(pin.lcaba(model, data, qk, dqk, tau, cms, cds,
                             pin.ProximalSettings(1e-12, mu, 100)).copy())
    return np.array(out)


@pytest.mark.parametrize("cut", CUTS)
@pytest.mark.parametrize("regularize", [False, True])
def test_lcaba_equals_noc_forward_dynamics(cut, regularize, motion):
    """lcaba = noc.forward_dynamics on the same chain, every cut.

    lcaba needs no regularisation here: the massless leaves (collars, platform copies) are the
    constrained bodies, and its proximal term mu gives them a finite inertia. The regularised
    chain (``noc.verify.regularized_chain``: 2.5e-3 kg on each massless leaf) is checked too,
    against noc on that chain. The forces are the motion's plus (5, -3, 2) N, so that ddq is
    not the motion's. Measured with mu = 1e-2 over 41 samples, on the actuated accelerations
    (about 10 m/s^2): 4e-12 (spherical), 2.6e-11 (platform), 9e-12 (floating) m/s^2, the same
    regularised; lcaba's error grows as mu shrinks (up to 3e-10 at 1e-3, 3e-9 at 1e-4).
    """
    robot = Psp3()
    chain = robot.chain(cut)
    if regularize:
        chain, names = regularized_chain(chain)
        assert names
    tau = FastDynamics(robot).inverse(motion.a, motion.da, motion.dda) + [5.0, -3.0, 2.0]
    dda_noc = noc.forward_dynamics(chain, motion.a, motion.da, tau)
    assert np.abs(dda_noc - motion.dda).max() > 1.0
    q, dq, _ = robot.state(motion.a, motion.da, None, cut)
    ia = [chain.model.joints[chain.model.getJointId(n)].idx_v for n in chain.actuated]
    ddq = _lcaba(chain, q, dq, tau, 1e-2)
    assert np.all(np.isfinite(ddq))
    assert np.abs(ddq[:, ia] - dda_noc).max() < 1e-10
    coarse = _lcaba(chain, q, dq, tau, 1e-4)
    assert np.abs(coarse[:, ia] - dda_noc).max() < 1e-8


def test_planted_fault_lcaba_sees_a_wrong_force(motion):
    robot = Psp3()
    chain = robot.chain("spherical")
    tau = FastDynamics(robot).inverse(motion.a, motion.da, motion.dda)
    q, dq, _ = robot.state(motion.a, motion.da, None, "spherical")
    ia = [chain.model.joints[chain.model.getJointId(n)].idx_v for n in chain.actuated]
    ddq = _lcaba(chain, q, dq, tau + [1e-6, 0.0, 0.0], 1e-2)
    assert np.abs(ddq[:, ia] - motion.dda).max() > 1e-7
