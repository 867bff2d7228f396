"""Our own mechanisms (tests/noc/fixtures/mechanisms/), each loaded as a user loads it and its
inverse dynamics judged by Pinocchio's constrained dynamics on the tree and closures that
Pinocchio and PyYAML read from the same files (``_reference.py``, ``_files.py``).

- ``delta``: a Delta robot, parallelogram forearms of six ball-ended rods: 6 idle spins;
- ``knee``: a knee linkage, a rod with two ball ends closed by a weld: 1 idle spin;
- ``fivebar3``: a planar five-bar with three motors: redundant actuation, least-norm forces;
- ``fourbar_open``: its file pose does not close with the motor at zero: the reference pose
  is the closest closed pose with every joint free;
- ``fourbar_unreachable``: no pose closes it: the error names the closure and its residual;
- ``leg_mjcf/leg.xml``: an MJCF leg (connect by body1/body2/anchor, a rod on a ball joint,
  joint ref and armature): 1 idle spin; judged by MuJoCo too (``_mujoco.py``: its mass matrix,
  bias and equality Jacobian).
"""

from __future__ import annotations

import re
import sys

import numpy as np
import pinocchio as pin
import pytest
from _files import MECHANISMS, independent, load, smooth_motion
from _reference import (
    check_inverse_dynamics,
    closure_residuals,
    constraint_jacobian,
    constraints,
)

import noc

sys.path.insert(0, str(MECHANISMS))
import make_mechanisms  # noqa: E402

#: mechanism -> (motors, velocity coordinates, closure rows, rank of Phi, idle spins)
COUNTS = {"delta": (3, 24, 15, 15, 6), "knee": (2, 9, 6, 6, 1), "fivebar3": (3, 4, 3, 2, 0)}


def test_the_committed_files_are_what_the_generator_writes():
    for rel, text in make_mechanisms.files().items():
        assert (MECHANISMS / rel).read_text() == text, f"regenerate {rel}"


@pytest.mark.parametrize("name", sorted(COUNTS))
def test_the_fixture_closes_at_its_zero_pose_with_the_stated_mobility(name):
    """The fixture itself, by Pinocchio alone: closed at the zero pose, Phi of the stated rank,
    and the stated number of free motions with the motors locked (all rod spins)."""
    model, closures, motors = independent(MECHANISMS / name)
    na, nv, rows, rank, idle = COUNTS[name]
    assert (len(motors), model.nv) == (na, nv)
    specs, cms, cds = constraints(model, closures)
    data = model.createData()
    q = pin.neutral(model)
    J = constraint_jacobian(model, data, q, cms, cds)
    assert J.shape == (rows, nv) and np.linalg.matrix_rank(J, 1e-9) == rank
    passive = [i for i in range(nv)
               if i not in [model.joints[model.getJointId(m)].idx_v for m in motors]]
    assert nv - len(motors) - np.linalg.matrix_rank(J[:, passive], 1e-9) == idle
    assert closure_residuals(model, data, specs, q, np.zeros(nv))[0] < 1e-14


#: redundantly actuated mechanism -> the motors that drive it (the others follow the closures)
DRIVING = {"fivebar3": ("motor1", "motor2")}


def motion(name: str, chain: noc.ClosedChain,
           amplitude: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """qa, dqa, ddqa, each (20, na), of a smooth motion near the reference pose that keeps the
    closures: every motor oscillates (``smooth_motion``), except in a redundantly actuated
    mechanism, where only the :data:`DRIVING` motors do and the others' qa, dqa, ddqa are
    those of the chain driven by them (the same files, ``actuated=`` the driving motors:
    a non-redundant chain's inverse dynamics gives the whole q, dq, ddq)."""
    if name not in DRIVING:
        return smooth_motion(chain.qa_of(chain.q_reference), amplitude=amplitude)
    driven = noc.chain_from_urdf(MECHANISMS / name / "robot.urdf", list(DRIVING[name]),
                                 closures=MECHANISMS / name / "robot.yaml")
    assert driven.internal_forces == 0
    qa, dqa, ddqa = smooth_motion(driven.qa_of(driven.q_reference), amplitude=amplitude)
    res = noc.inverse_dynamics_result(driven, qa, dqa, ddqa)
    model = chain.model
    iq = [model.joints[model.getJointId(m)].idx_q for m in chain.actuated]
    iv = [model.joints[model.getJointId(m)].idx_v for m in chain.actuated]
    return res.q[:, iq], res.dq[:, iv], res.ddq[:, iv]


def judged(name: str, amplitude: float = 0.05):
    """Load ``name`` with no options, run a smooth motion of its motors near the reference
    pose (:func:`motion`) through noc.inverse_dynamics_result, and judge it by the
    reference."""
    chain = load(MECHANISMS / name)
    qa, dqa, ddqa = motion(name, chain, amplitude)
    res = noc.inverse_dynamics_result(chain, qa, dqa, ddqa)
    model, closures, motors = independent(MECHANISMS / name)
    assert list(chain.actuated) == motors
    return res, check_inverse_dynamics(model, closures, motors, res.q, res.dq, res.ddq,
                                       res.tau_a, ddqa)


#: the motors' amplitude [rad]: fourbar_open's closest closed pose is 4 deg from the fold of
#: its coupler and rocker (where no motion of the motor is possible), the others have room
AMPLITUDE = {"fourbar_open": 0.02}


@pytest.mark.parametrize("name", ["delta", "knee", "fivebar3", "fourbar_open"])
def test_inverse_dynamics_matches_constraint_dynamics(name):
    _, check = judged(name, AMPLITUDE.get(name, 0.05))
    assert check.failures() == [], name


@pytest.mark.parametrize("name", ["delta", "knee"])
def test_with_the_motors_still_the_idle_spins_have_no_velocity(name):
    """The idle coordinates' velocity is zero unless the user gives one: with the motors at
    rest (dqa = 0) nothing moves (dq = 0), whatever their acceleration; the accelerations
    are still those of constraintDynamics."""
    chain = load(MECHANISMS / name)
    qa0 = chain.qa_of(chain.q_reference)
    ddqa = np.linspace(-1.0, 1.0, chain.na)
    res = noc.inverse_dynamics_result(chain, qa0, np.zeros(chain.na), ddqa)
    assert float(np.max(np.abs(res.dq))) < 1e-12
    model, closures, motors = independent(MECHANISMS / name)
    assert check_inverse_dynamics(model, closures, motors, res.q, res.dq, res.ddq, res.tau_a,
                                  ddqa).failures() == []


def internal_forces(model: pin.Model, closures, motors, q: np.ndarray) -> np.ndarray:
    """The actuator-force directions that produce no motion at q, (na, k): t with S^T t in the
    range of Pinocchio's closure Jacobian transposed (an SVD of [S^T, -J^T])."""
    _, cms, cds = constraints(model, closures)
    J = constraint_jacobian(model, model.createData(), q, cms, cds)
    S = np.zeros((len(motors), model.nv))
    for r, m in enumerate(motors):
        S[r, model.joints[model.getJointId(m)].idx_v] = 1.0
    A = np.hstack([S.T, -J.T])
    _, s, vt = np.linalg.svd(A)
    null = vt[np.sum(s > 1e-10 * s[0]):].T
    basis, sv, _ = np.linalg.svd(null[: len(motors)], full_matrices=False)
    return basis[:, sv > 1e-10]


def test_redundant_actuation_gives_the_least_norm_forces():
    """fivebar3 (2 degrees of freedom, 3 motors): the forces produce the motion (the reference)
    and have no component along the internal-force directions (the least 2-norm ones)."""
    res, check = judged("fivebar3")
    assert check.ok()
    model, closures, motors = independent(MECHANISMS / "fivebar3")
    for k in range(len(res.q)):
        N = internal_forces(model, closures, motors, res.q[k])
        assert N.shape == (3, 1)
        assert abs(N[:, 0] @ res.tau_a[k]) < 1e-9 * np.linalg.norm(res.tau_a[k])


def test_redundant_motors_moved_independently_are_refused_naming_the_motor():
    """fivebar3's three motors on independent sinusoids do not keep the closures (two of them
    determine the third): refused with InconsistentActuation naming the motor that
    disagrees, never a result; the consistent motion of :func:`motion` with one motor off by
    1e-4 rad at one sample is refused too."""
    chain = load(MECHANISMS / "fivebar3")
    qa, dqa, ddqa = smooth_motion(chain.qa_of(chain.q_reference), amplitude=0.05)
    with pytest.raises(noc.InconsistentActuation) as info:
        noc.inverse_dynamics_result(chain, qa, dqa, ddqa)
    err = info.value
    assert err.what == "qa" and err.joint in chain.actuated and err.joint in str(err)
    assert err.gap > 1e-3 and "\n" not in str(err)
    qa, dqa, ddqa = motion("fivebar3", chain, 0.05)
    qa[7, 2] += 1e-4
    with pytest.raises(noc.InconsistentActuation) as info:
        noc.inverse_dynamics_result(chain, qa, dqa, ddqa)
    assert info.value.joint in str(info.value) and "sample 7" in str(info.value)


def test_a_file_pose_that_does_not_close_gives_the_closest_closed_pose():
    """fourbar_open: with the motor at zero no pose closes; the reference pose is closed, moves
    the motor too, and is the closest closed pose to the file's (the move is normal to the
    closure manifold: orthogonal to the null space of Pinocchio's closure Jacobian)."""
    chain = load(MECHANISMS / "fourbar_open")
    model, closures, motors = independent(MECHANISMS / "fourbar_open")
    specs, cms, cds = constraints(model, closures)
    data = model.createData()
    q = chain.q_reference
    assert closure_residuals(model, data, specs, q, np.zeros(model.nv))[0] < 1e-10
    assert abs(q[model.joints[model.getJointId("motor")].idx_q]) > np.radians(80)
    move = pin.difference(model, pin.neutral(model), q)
    J = constraint_jacobian(model, data, q, cms, cds)
    _, s, vt = np.linalg.svd(J)
    tangent = vt[np.sum(s > 1e-10 * s[0]):]
    assert np.linalg.norm(tangent @ move) < 1e-6 * np.linalg.norm(move)


def test_a_chain_that_cannot_close_is_refused_naming_the_closure():
    with pytest.raises(noc.NocError) as info:
        load(MECHANISMS / "fourbar_unreachable")
    message = str(info.value)
    assert "\n" not in message
    assert "coupler_end" in message and "rocker_end" in message
    # its residual: the gap, 0.2 m - (0.08 + 0.05) m
    numbers = [float(x) for x in re.findall(r"\d+\.\d+(?:e-?\d+)?", message)]
    assert any(abs(x - 0.07) < 1e-3 for x in numbers), message


# --- (c) an MJCF leg as public MuJoCo collections write them, judged by MuJoCo too ----------

LEG = MECHANISMS / "leg_mjcf" / "leg.xml"
LEG_MOTORS = ["hip", "knee_motor"]


def mujoco_model():
    import mujoco

    return mujoco.MjModel.from_xml_path(str(LEG))


def random_states(mj, n: int = 5):
    """MuJoCo states near qpos0: hinges moved, the ball at a random orientation, any qvel."""
    rng = np.random.default_rng(7)
    for _ in range(n):
        qpos = mj.qpos0.copy()
        qpos[:3] += 0.3 * rng.normal(size=3)
        quat = rng.normal(size=4)
        qpos[3:7] = quat / np.linalg.norm(quat)
        yield qpos, rng.normal(size=mj.nv)


def rel(a, b) -> float:
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1.0))


def test_the_mjcf_leg_tree_is_mujocos():
    """chain_from_mjcf with no options: the bodies where MuJoCo puts them (relative to the
    torso), and the mass matrix (armature included) and bias of MuJoCo to 1e-9."""
    import mujoco
    from _mujoco import from_mujoco, mujoco_terms

    chain = noc.chain_from_mjcf(LEG)
    assert list(chain.actuated) == LEG_MOTORS
    mj = mujoco_model()
    model, data = chain.model, chain.model.createData()
    mjdata = mujoco.MjData(mj)
    torso = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_BODY, "torso")
    for qpos, qvel in random_states(mj):
        q, dq = from_mujoco(model, mj, qpos, qvel)
        M, bias, _ = mujoco_terms(mj, qpos, qvel)
        assert rel(pin.crba(model, data, q), M) < 1e-9
        assert rel(pin.nonLinearEffects(model, data, q, dq), bias) < 1e-9
        mjdata.qpos[:] = qpos
        mujoco.mj_kinematics(mj, mjdata)
        pin.framesForwardKinematics(model, data, q)
        base = data.oMf[model.getFrameId("torso")]
        for body in ("thigh", "shin", "crank", "rod"):
            b = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_BODY, body)
            placed = base.actInv(data.oMf[model.getFrameId(body)])
            assert np.allclose(placed.translation, mjdata.xpos[b] - mjdata.xpos[torso],
                               atol=1e-12), body
            assert np.allclose(placed.rotation, mjdata.xmat[b].reshape(3, 3), atol=1e-12)


def test_the_mjcf_leg_reference_pose_is_qpos0():
    """The connect is met at qpos0 (knee = ref 0.3, knee_motor = ref -0.2, the ball at rest),
    as MuJoCo defines it: that is the reference pose."""
    from _mujoco import to_mujoco

    chain = noc.chain_from_mjcf(LEG)
    mj = mujoco_model()
    qpos, _ = to_mujoco(chain.model, mj, chain.q_reference, np.zeros(chain.nv))
    if qpos[3] < 0:
        qpos[3:7] *= -1.0
    assert np.allclose(qpos, mj.qpos0, atol=1e-12)


def test_the_mjcf_leg_inverse_dynamics_matches_constraint_dynamics_and_mujoco():
    """Its motors' smooth motion: the reference (constraintDynamics) and MuJoCo's equations of
    motion (M ddq + qfrc_bias = S^T tau_a + efc_J^T lambda, with its idle spin free) agree
    with noc's forces to 1e-9."""
    from _mujoco import mujoco_actuator_forces
    from _reference import check_result

    chain = noc.chain_from_mjcf(LEG)
    qa, dqa, ddqa = smooth_motion(chain.qa_of(chain.q_reference))
    res = noc.inverse_dynamics_result(chain, qa, dqa, ddqa)
    assert check_result(res, ddqa).failures() == []
    mj = mujoco_model()
    for k in range(len(qa)):
        tau, residual = mujoco_actuator_forces(chain.model, mj, LEG_MOTORS, res.q[k],
                                               res.dq[k], res.ddq[k])
        assert residual < 1e-12
        assert rel(res.tau_a[k], tau) < 1e-9


def test_the_mujoco_judge_fails_a_planted_fault():
    """MuJoCo's forces for a hybrid solution of Pinocchio's own KKT system (on the tree that
    noc's MJCF reader builds, which loads today) agree; a force off by 1e-6 does not."""
    from _mujoco import from_mujoco, mujoco_actuator_forces
    from _reference import kkt_inverse_dynamics

    from noc.loaders.mjcf import read_mjcf

    model, closures, _ = read_mjcf(LEG)
    mj = mujoco_model()
    q, _ = from_mujoco(model, mj, mj.qpos0, np.zeros(mj.nv))
    specs, cms, cds = constraints(model, closures)
    J = constraint_jacobian(model, model.createData(), q, cms, cds)
    _, s, vt = np.linalg.svd(J)
    dq = vt[np.sum(s > 1e-10 * s[0]):].T @ np.linspace(-1.0, 1.0, model.nv - len(s))
    ddq, tau_a = kkt_inverse_dynamics(model, closures, LEG_MOTORS, q, dq, np.array([0.5, -2.0]))
    tau, residual = mujoco_actuator_forces(model, mj, LEG_MOTORS, q, dq, ddq)
    assert residual < 1e-12 and rel(tau_a, tau) < 1e-12
    assert rel(tau_a * (1 + 1e-6), tau) > 1e-9
    ddq_wrong = ddq.copy()
    ddq_wrong[model.joints[model.getJointId("knee")].idx_v] += 1e-6
    assert rel(tau_a, mujoco_actuator_forces(model, mj, LEG_MOTORS, q, dq, ddq_wrong)[0]) > 1e-9
    # the mass matrices agree with the armature, and a missing armature shows
    from _mujoco import mujoco_terms, to_mujoco

    qpos, qvel = to_mujoco(model, mj, q, dq)
    M = mujoco_terms(mj, qpos, qvel)[0]
    assert rel(pin.crba(model, model.createData(), q), M) < 1e-12
    mj.dof_armature[:] = 0.0
    assert rel(pin.crba(model, model.createData(), q), mujoco_terms(mj, qpos, qvel)[0]) > 1e-3
