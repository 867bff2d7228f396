"""MJCF as public collections write it, judged by MuJoCo (issue 24, item 6).

A legged linkage in the style of public MJCF collections: a hip and a knee with joint ``ref``
(MuJoCo's ``qpos0``) and ``armature`` (one set in a ``<default>`` class), a motor crank, and a
rod hung on a ball joint whose far end is connected to the shin by ``<connect body1 body2
anchor>`` (the anchor in body1's frame, the point on body2 taken where it is at ``qpos0``). Its
rod can spin about its own line: an idle spin. MuJoCo computes the mass matrix (``mj_fullM``,
armature included), the bias forces (``qfrc_bias``) and the connect's residual and Jacobian
(``efc_pos``, ``efc_J``); the loaded Pinocchio model must give the same to 1e-9 relative.

Conventions checked here: Pinocchio's q of a hinge or slide is MuJoCo's qpos (the joint
``ref`` is the value at which the file's pose is drawn, so the file's pose is q = ref =
``qpos0``); a ball joint's quaternion is (w, x, y, z) in MuJoCo, (x, y, z, w) in Pinocchio,
its velocity the angular velocity in the child body's frame in both.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import noc

mujoco = pytest.importorskip("mujoco")

LEG = """<mujoco model="leg">
  <compiler angle="radian"/>
  <option gravity="0 0 -9.81"/>
  <default>
    <joint armature="0.01" damping="0"/>
    <default class="rod">
      <joint type="ball" armature="0.002"/>
    </default>
  </default>
  <worldbody>
    <body name="pelvis">
      <body name="thigh">
        <joint name="hip" type="hinge" axis="0 1 0" ref="0.3" armature="0.05"/>
        <inertial pos="0.01 0 -0.2" mass="2.0" diaginertia="0.03 0.031 0.004"/>
        <body name="shin" pos="0 0 -0.4" euler="0 0.2 0">
          <joint name="knee" type="hinge" axis="0 1 0" ref="-0.5"/>
          <inertial pos="0 0.01 -0.2" mass="1.0" diaginertia="0.015 0.016 0.002"/>
        </body>
      </body>
      <body name="crank" pos="0.1 0 0">
        <joint name="motor" type="hinge" axis="0 1 0" armature="0.1"/>
        <inertial pos="0.05 0 0" mass="0.3" diaginertia="0.0003 0.001 0.001"/>
        <body name="rod" pos="0.1 0 0">
          <joint name="rod_ball" class="rod"/>
          <inertial pos="0 0 -0.25" mass="0.2" diaginertia="0.004 0.004 0.0001"/>
        </body>
      </body>
    </body>
  </worldbody>
  <equality>
    <connect body1="rod" body2="shin" anchor="0 0 -0.5"/>
  </equality>
  <actuator>
    <motor joint="hip"/>
    <motor joint="motor"/>
  </actuator>
</mujoco>
"""

#: The four-bar of tests/data/loaders/fourbar.xml with ref and armature, closed by a body
#: connect: no idle spin, so its chain computes on every branch.
FOURBAR = """<mujoco model="fourbar_arm">
  <compiler angle="radian"/>
  <default><joint type="hinge" axis="0 1 0" armature="0.02"/></default>
  <worldbody>
    <body name="ground">
      <body name="l_crank">
        <joint name="crank" armature="0.2"/>
        <inertial pos="0.2 0 0" mass="1.0" diaginertia="1e-4 0.0133 0.0133"/>
        <body name="l_coupler" pos="0.4 0 0">
          <joint name="knee" ref="0.4"/>
          <inertial pos="0.6 0 0" mass="2.0" diaginertia="1e-4 0.24 0.24"/>
        </body>
      </body>
      <body name="l_rocker" pos="1.0 0 0" euler="0 -1.2 0">
        <joint name="rocker" ref="-1.2" armature="0.05"/>
        <inertial pos="0.4 0 0" mass="1.5" diaginertia="1e-4 0.08 0.08"/>
      </body>
    </body>
  </worldbody>
  <equality><connect body1="l_rocker" body2="l_coupler" anchor="0.8 0 0"/></equality>
  <actuator><motor joint="crank"/></actuator>
</mujoco>
"""


def write(tmp_path, text, name="robot.xml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def to_q(model: pin.Model, m, qpos: np.ndarray) -> np.ndarray:
    """MuJoCo's qpos as Pinocchio's q, joint by joint by name."""
    q = np.empty(model.nq)
    for j in range(1, model.njoints):
        jm, a = model.joints[j], m.jnt_qposadr[m.joint(model.names[j]).id]
        if jm.nq == 4:  # ball: (w, x, y, z) -> (x, y, z, w)
            q[jm.idx_q:jm.idx_q + 4] = np.roll(qpos[a:a + 4], -1)
        else:
            q[jm.idx_q] = qpos[a]
    return q


def to_v(model: pin.Model, m, qvel: np.ndarray) -> np.ndarray:
    """MuJoCo's qvel in Pinocchio's order (the same per joint: local angular velocity)."""
    v = np.empty(model.nv)
    for j in range(1, model.njoints):
        jm, a = model.joints[j], m.jnt_dofadr[m.joint(model.names[j]).id]
        v[jm.idx_v:jm.idx_v + jm.nv] = qvel[a:a + jm.nv]
    return v


def perm(model: pin.Model, m) -> np.ndarray:
    """Pinocchio's tangent index of each MuJoCo dof."""
    p = np.empty(model.nv, dtype=int)
    for j in range(1, model.njoints):
        jm, a = model.joints[j], m.jnt_dofadr[m.joint(model.names[j]).id]
        p[a:a + jm.nv] = np.arange(jm.idx_v, jm.idx_v + jm.nv)
    return p


def random_state(m, rng):
    qpos = m.qpos0 + 0.4 * rng.standard_normal(m.nq)
    for j in range(m.njnt):
        if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_BALL:
            a = m.jnt_qposadr[j]
            qpos[a:a + 4] /= np.linalg.norm(qpos[a:a + 4])
    return qpos, rng.standard_normal(m.nv)


def rel(a, b) -> float:
    return float(np.abs(np.asarray(a) - np.asarray(b)).max() / max(np.abs(b).max(), 1e-300))


#: The leg on a raised, tilted pelvis: Pinocchio 4.1's parser drops the placement of the
#: first top-level body, which the loader restores (a body without placement around it).
TILTED = LEG.replace('<body name="pelvis">', '<body name="pelvis" pos="0.1 0 1" euler="0.3 0 0.2">')


@pytest.mark.parametrize("text", [LEG, FOURBAR, TILTED], ids=["leg", "fourbar", "tilted"])
def test_tree_mass_matrix_bias_and_frames_are_mujocos(tmp_path, text, rng):
    path = write(tmp_path, text)
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    model, _, _ = noc.loaders.read_mjcf(path)
    data = model.createData()
    p = perm(model, m)
    assert np.array_equal(model.armature[p], m.dof_armature)  # defaults classes included
    for _ in range(5):
        qpos, qvel = random_state(m, rng)
        d.qpos[:], d.qvel[:] = qpos, qvel
        mujoco.mj_forward(m, d)
        M_mj = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M_mj)
        q, v = to_q(model, m, qpos), to_v(model, m, qvel)
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        assert rel(M[np.ix_(p, p)], M_mj) < 1e-9  # armature on the diagonal
        assert rel(pin.rnea(model, data, q, v, np.zeros(model.nv))[p], d.qfrc_bias) < 1e-9
        pin.framesForwardKinematics(model, data, q)
        for b in range(1, m.nbody):
            f = model.getFrameId(m.body(b).name, pin.FrameType.BODY)
            assert np.abs(data.oMf[f].translation - d.xpos[b]).max() < 1e-12
            assert np.abs(data.oMf[f].rotation - d.xmat[b].reshape(3, 3)).max() < 1e-12


def test_pinocchio_alone_would_drop_the_roots_placement(tmp_path):
    path = write(tmp_path, TILTED)
    raw = pin.buildModelFromMJCF(str(path))
    data = raw.createData()
    pin.framesForwardKinematics(raw, data, pin.neutral(raw))
    pelvis = data.oMf[raw.getFrameId("pelvis", pin.FrameType.BODY)]
    assert np.allclose(pelvis.translation, 0.0)  # the caveat is real (Pinocchio 4.1)
    model, _, _ = noc.loaders.read_mjcf(path)
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    pelvis = data.oMf[model.getFrameId("pelvis", pin.FrameType.BODY)]
    assert np.allclose(pelvis.translation, [0.1, 0.0, 1.0], atol=1e-15)


def test_a_planted_missing_armature_is_seen(tmp_path, rng):
    path = write(tmp_path, LEG)
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    model, _, _ = noc.loaders.read_mjcf(path)
    model.armature[:] = 0.0  # the fault: the parser's armature dropped
    qpos, _ = random_state(m, rng)
    d.qpos[:] = qpos
    mujoco.mj_forward(m, d)
    M_mj = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M_mj)
    M = pin.crba(model, model.createData(), to_q(model, m, qpos))
    M = np.triu(M) + np.triu(M, 1).T
    p = perm(model, m)
    assert rel(M[np.ix_(p, p)], M_mj) > 1e-3


@pytest.mark.parametrize("text", [LEG, FOURBAR], ids=["leg", "fourbar"])
def test_the_body_connect_holds_at_qpos0_with_mujocos_residual_and_jacobian(tmp_path, text,
                                                                              rng):
    path = write(tmp_path, text)
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    model, closures, _ = noc.loaders.read_mjcf(path)
    probe = noc.model.reference.ClosureProbe(model, closures)
    p = perm(model, m)
    r0, _ = noc.model.closing.residual_and_jacobian(probe, to_q(model, m, m.qpos0))
    assert np.abs(r0).max() < 1e-15  # MuJoCo: the connect is met at qpos0 (q = ref)
    for _ in range(5):
        qpos, _ = random_state(m, rng)
        d.qpos[:] = qpos
        mujoco.mj_forward(m, d)
        r, P = noc.model.closing.residual_and_jacobian(probe, to_q(model, m, qpos))
        assert rel(r, d.efc_pos[:3]) < 1e-9  # anchor on body1 minus anchor on body2, in {B}
        assert rel(P[:, p], d.efc_J.reshape(d.nefc, m.nv)[:3]) < 1e-9


def test_the_reference_pose_is_qpos0_and_the_rod_spin_is_counted(tmp_path):
    path = write(tmp_path, LEG)
    m = mujoco.MjModel.from_xml_path(str(path))
    try:
        chain = noc.chain_from_mjcf(path)
    except noc.MobilityError as exc:  # until idle coordinates compute: the rod's spin
        model, _, _ = noc.loaders.read_mjcf(path)
        assert exc.exact and exc.dof == 3 and exc.rank == 3 and exc.nv == 6
        assert np.allclose(exc.q, to_q(model, m, m.qpos0), atol=1e-15)  # closed at qpos0
    else:
        assert np.allclose(chain.q_reference, to_q(chain.model, m, m.qpos0), atol=1e-15)


def test_the_chain_dynamics_with_ref_and_armature_are_mujocos(tmp_path, rng):
    path = write(tmp_path, FOURBAR)
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    chain = noc.chain_from_mjcf(path)
    q0 = to_q(chain.model, m, m.qpos0)
    assert np.array_equal(chain.q_reference, q0)  # qpos0 closes the loop: the reference
    p = perm(chain.model, m)
    T = np.linspace(0.0, 1.0, 6)
    qa = (0.3 * np.sin(2 * T))[:, None]
    dqa, ddqa = (0.6 * np.cos(2 * T))[:, None], (-1.2 * np.sin(2 * T))[:, None]
    res = noc.inverse_dynamics_result(chain, qa, dqa, ddqa)
    worst = worst_planted = 0.0
    for k in range(len(T)):
        d.qpos[:] = res.q[k][p]  # hinges only: q and qpos entries match one to one
        d.qvel[:] = res.dq[k][p]
        mujoco.mj_forward(m, d)
        M_mj = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M_mj)
        L = noc.L(chain, res.q[k])[p]  # MuJoCo's dof order
        tau = L.T @ (M_mj @ res.ddq[k][p] + d.qfrc_bias)  # projected: the closure force drops
        worst = max(worst, rel(res.tau_a[k], tau))
        no_arm = L.T @ ((M_mj - np.diag(m.dof_armature)) @ res.ddq[k][p] + d.qfrc_bias)
        worst_planted = max(worst_planted, rel(res.tau_a[k], no_arm))
    assert worst < 1e-9
    assert worst_planted > 1e-3  # the armature really enters the forces
    assert noc.check_constraint_dynamics(chain, qa, dqa, ddqa).ok(1e-9)


COUPLED = LEG.replace("</equality>", '  <joint joint1="knee" joint2="hip" '
                      'polycoef="0.1 -0.5 0.2 0.05 0"/>\n    <joint joint1="motor"/>\n  '
                      "</equality>")


def coupling_row(c: noc.JointCoupling, q1: float, q2: float | None) -> float:
    """The coupling's residual as MuJoCo defines it, written out."""
    x = 0.0 if q2 is None else q2 - c.offset2
    return (q1 - c.offset1) - sum(a * x**k for k, a in enumerate(c.polycoef))


def test_equality_joint_is_a_coupling_with_mujocos_semantics(tmp_path, rng):
    path = write(tmp_path, COUPLED)
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    model, closures, _ = noc.loaders.read_mjcf(path)
    couplings = [c for c in closures if isinstance(c, noc.JointCoupling)]
    assert couplings == [noc.JointCoupling("knee", "hip", (0.1, -0.5, 0.2, 0.05, 0.0), -0.5, 0.3),
                         noc.JointCoupling("motor", None, (0.0, 1.0, 0.0, 0.0, 0.0), 0.0, 0.0)]
    for _ in range(5):
        qpos, _ = random_state(m, rng)
        d.qpos[:] = qpos
        mujoco.mj_forward(m, d)
        for eq, c in ((1, couplings[0]), (2, couplings[1])):
            row = d.efc_pos[(d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY)
                            & (d.efc_id == eq)]
            q1 = qpos[m.jnt_qposadr[m.joint(c.joint1).id]]
            q2 = None if c.joint2 is None else qpos[m.jnt_qposadr[m.joint(c.joint2).id]]
            assert row.shape == (1,) and abs(coupling_row(c, q1, q2) - row[0]) < 1e-12
            # planted: the offsets (qpos0, the joints' ref) forgotten
            wrong = noc.JointCoupling(c.joint1, c.joint2, c.polycoef)
            if c.offset1 or c.offset2:
                assert abs(coupling_row(wrong, q1, q2) - row[0]) > 1e-3
    try:
        chain = noc.chain_from_mjcf(path)
    except noc.InvalidChain as exc:  # couplings are computed once the closure kinds land
        assert "coupling" in str(exc)
    else:
        assert couplings[0] in chain.closures


@pytest.mark.parametrize("edit, words", [
    ('<joint joint1="knee" joint2="hip"/>', None),
    ('<joint joint1="knee" joint2="hip" polycoef="0 1 0 0 0 1"/>', "at most 5 coefficients"),
    ('<joint joint2="hip"/>', "has no joint1"),
    ('<joint joint1="kne"/>', 'joint1="kne": no joint of that name'),
    ('<joint joint1="rod_ball"/>', 'joint1 "rod_ball" is not a one-dof joint'),
    ('<joint joint1="knee" polycoef="0 x"/>', "is not a list of numbers"),
    ('<connect body1="rod" body2="thigh" anchor="0 0 0" active="false"/>', "active='false'"),
    ('<tendon/>', "is not supported"),
])
def test_bad_equality_joints_are_refused_with_the_line(tmp_path, edit, words):
    path = write(tmp_path, LEG.replace("</equality>", f"  {edit}\n  </equality>"))
    if words is None:
        c = [c for c in noc.loaders.read_mjcf(path)[1] if isinstance(c, noc.JointCoupling)]
        assert c[0].polycoef == (0.0, 1.0, 0.0, 0.0, 0.0)  # MuJoCo's default
        return
    with pytest.raises(noc.errors.InvalidFile) as info:
        noc.loaders.read_mjcf(path)
    assert words in info.value.reason, info.value.reason
    assert info.value.line is None or info.value.line > 30
