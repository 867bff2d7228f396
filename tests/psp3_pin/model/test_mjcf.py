"""The MJCF of the 3-PSP: generation, the committed file, and what MuJoCo and Pinocchio read."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from common import NONSYM, ROOT

from psp3_pin import Psp3
from psp3_pin.errors import InvalidParameter
from psp3_pin.model import Psp3Params
from psp3_pin.model.mjcf import (
    COLLAR_INERTIA_SHARE,
    COLLAR_MASS_SHARE,
    DEFAULT_SOLIMP,
    DEFAULT_SOLREF,
    SLIDER_ROTATIONAL_INERTIA,
    body_inertias,
    committed_mjcf_path,
    mjcf_string,
    regenerate,
)
from psp3_pin.trajectories import aggressive

JOINTS = ("a1", "theta1", "phi1", "lambda1", "b1", "b2", "b3", "a2", "a3")
BODIES = ("slider1", "platform", "collar2", "collar3", "slider2", "slider3")


def _load(params: Psp3Params | None = None, **options) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(mjcf_string(params, **options))


def _full_inertia(m: mujoco.MjModel, body: int) -> np.ndarray:
    """The rotational inertia about the body's centre of mass, in the body frame, (3, 3)."""
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, m.body_iquat[body])
    rot = rot.reshape(3, 3)
    return rot @ np.diag(m.body_inertia[body]) @ rot.T


# --------------------------------------------------------------------- the committed file


def test_committed_file_is_reproducible_byte_for_byte(tmp_path):
    written = regenerate(tmp_path)
    assert written == tmp_path / "psp3.xml"
    committed = committed_mjcf_path()
    assert committed == ROOT / "robots" / "psp3" / "psp3.xml"
    assert committed.read_bytes() == written.read_bytes(), (
        "regenerate robots/psp3/psp3.xml (see robots/psp3/README.md)")
    assert written.read_bytes() == mjcf_string(Psp3Params()).encode("utf-8")


def test_committed_file_loads_and_steps():
    m = mujoco.MjModel.from_xml_path(str(committed_mjcf_path()))
    d = mujoco.MjData(m)
    robot = Psp3()
    q = robot.configuration(np.array(robot.params.home_a))
    pm = robot.model("spherical")
    for name in JOINTS:
        d.qpos[m.jnt_qposadr[m.joint(name).id]] = q[pm.joints[pm.getJointId(name)].idx_q]
    d.ctrl[:] = 8.175  # gravity's share per leg at home, (m_s + m_p / 3) g [N]
    for _ in range(100):
        mujoco.mj_step(m, d)
    assert np.all(np.isfinite(d.qpos))
    assert np.abs(d.qvel).max() < 1e-3  # held at home: only the soft connects settle


def test_readme_says_how_the_file_is_made():
    text = (ROOT / "robots" / "psp3" / "README.md").read_text(encoding="utf-8")
    for needle in ("mjcf_string", "regenerate", "test_mjcf.py", "test_mujoco.py", "hinges",
                   "urdf/README.md"):
        assert needle in text


# --------------------------------------------------------------------- the model MuJoCo reads


def test_joints_actuators_constraints_and_options():
    params = Psp3Params()
    m = _load()
    assert m.nq == m.nv == 9 and m.nu == 3 and m.neq == 2 and m.nbody == 8
    assert tuple(m.joint(i).name for i in range(m.njnt)) == JOINTS
    slide, hinge = mujoco.mjtJoint.mjJNT_SLIDE, mujoco.mjtJoint.mjJNT_HINGE
    e = params.arm_directions
    axes = {"a1": [0, 0, 1], "theta1": [1, 0, 0], "phi1": [0, 1, 0], "lambda1": [0, 0, 1],
            "b1": -e[0], "b2": e[1], "b3": e[2], "a2": [0, 0, 1], "a3": [0, 0, 1]}
    for name, axis in axes.items():
        j = m.joint(name)
        assert j.type == (hinge if name[:-1] in ("theta", "phi", "lambda") else slide)
        np.testing.assert_allclose(j.axis, axis, atol=1e-16)
        np.testing.assert_array_equal(j.pos, 0.0)
        assert m.qpos0[m.jnt_qposadr[j.id]] == 0.0  # q = 0 is the body placement of the file
    np.testing.assert_array_equal(m.jnt_range[m.joint("theta1").id],
                                  [-params.angle_limit, params.angle_limit])
    np.testing.assert_array_equal(m.jnt_range[m.joint("b2").id], params.b_limits)
    for i in (1, 2, 3):
        np.testing.assert_array_equal(m.body(f"slider{i}").pos, params.rail_points[i - 1])
        act = m.actuator(f"a{i}")
        assert act.trntype == mujoco.mjtTrn.mjTRN_JOINT and act.trnid[0] == m.joint(f"a{i}").id
        assert act.gear[0] == 1.0
    for k, i in enumerate((2, 3)):
        assert m.eq_type[k] == mujoco.mjtEq.mjEQ_CONNECT
        assert m.eq_objtype[k] == mujoco.mjtObj.mjOBJ_SITE
        assert tuple(m.eq_obj1id[k:k + 1]) == (m.site(f"loop_{i}_point_1").id,)
        assert tuple(m.eq_obj2id[k:k + 1]) == (m.site(f"loop_{i}_point_2").id,)
        np.testing.assert_array_equal(m.eq_solref[k], DEFAULT_SOLREF)
        np.testing.assert_array_equal(m.eq_solimp[k], DEFAULT_SOLIMP)
    np.testing.assert_array_equal(m.opt.gravity, [0.0, 0.0, -9.81])
    assert m.opt.timestep == 1e-4 and m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    assert m.body("base").parentid == 0 and m.body("base").weldid == 0  # one fixed root


@pytest.mark.parametrize("params", [Psp3Params(), NONSYM], ids=["seed", "nonsymmetric"])
def test_masses_and_inertias_are_the_urdf_ones_redistributed(params):
    m = _load(params)
    expected = body_inertias(params)
    for name in BODIES:
        b = m.body(name).id
        mass, inertia = expected[name]
        assert m.body_mass[b] == mass
        np.testing.assert_array_equal(m.body_ipos[b], 0.0)
        # MuJoCo stores principal moments and axes: the product is back to 6e-15 relative
        np.testing.assert_allclose(_full_inertia(m, b), inertia, rtol=0,
                                   atol=2e-14 * np.abs(inertia).max())
    ms, jp = params.slider_mass, params.inertia_matrix
    assert expected["slider1"][0] == ms
    for i in (2, 3):  # one point mass m_s at S_i, shared by slider i and collar i
        assert expected[f"slider{i}"][0] + expected[f"collar{i}"][0] == ms
        assert expected[f"collar{i}"][0] == COLLAR_MASS_SHARE * ms
    assert expected["platform"][0] == params.platform_mass
    total = sum(expected[n][1] for n in ("platform", "collar2", "collar3"))
    np.testing.assert_array_equal(total, jp)  # exact: shares 1/2, 1/4, 1/4
    assert COLLAR_INERTIA_SHARE == 0.25
    for i in (1, 2, 3):
        np.testing.assert_array_equal(expected[f"slider{i}"][1],
                                      SLIDER_ROTATIONAL_INERTIA * np.eye(3))
    assert mujoco.mj_getTotalmass(m) == pytest.approx(3 * ms + params.platform_mass, abs=1e-15)


def _pinocchio_redistributed(params: Psp3Params) -> pin.Model:
    """The URDF's spherical-cut tree with the MJCF's body inertias (about each body origin)."""
    model = pin.Model(Psp3(params).model("spherical"))
    for joint, body in (("a1", "slider1"), ("a2", "slider2"), ("a3", "slider3"),
                        ("b1", "platform"), ("b2", "collar2"), ("b3", "collar3")):
        mass, inertia = body_inertias(params)[body]
        model.inertias[model.getJointId(joint)] = pin.Inertia(mass, np.zeros(3), inertia)
    for joint in ("theta1", "phi1", "lambda1"):
        assert model.inertias[model.getJointId(joint)].mass == 0.0
    return model


@pytest.mark.parametrize("params", [Psp3Params(), NONSYM], ids=["seed", "nonsymmetric"])
def test_tree_mass_matrix_and_bias_equal_pinocchio_on_the_urdf_tree(params):
    """The same tree: MuJoCo's M and qfrc_bias = Pinocchio's crba and nle, at any q, dq.

    Random configurations (the tree needs no loop closure): measured 4e-17 relative.
    """
    m = _load(params)
    d = mujoco.MjData(m)
    model = _pinocchio_redistributed(params)
    data = model.createData()
    pin_idx = [model.joints[model.getJointId(n)].idx_q for n in JOINTS]
    mj_idx = [m.jnt_qposadr[m.joint(n).id] for n in JOINTS]
    rng = np.random.default_rng(14)
    for _ in range(20):
        q = rng.uniform(-0.7, 0.7, model.nq)
        dq = rng.normal(0.0, 1.0, model.nv)
        d.qpos[mj_idx], d.qvel[mj_idx] = q[pin_idx], dq[pin_idx]
        mujoco.mj_forward(m, d)
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        Mp = pin.crba(model, data, q)
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        h = pin.nonLinearEffects(model, data, q, dq)
        assert np.abs(M[np.ix_(mj_idx, mj_idx)] - Mp[np.ix_(pin_idx, pin_idx)]).max() < 1e-14
        assert np.abs(d.qfrc_bias[mj_idx] - h[pin_idx]).max() < 1e-13


def test_the_connect_rows_are_the_site_jacobians():
    """efc_J's equality rows: d(site1 - site2)/dq, which vanish with the loops closed."""
    m = _load()
    d = mujoco.MjData(m)
    robot = Psp3()
    traj = aggressive().sample(5)
    q, dq, _ = robot.state(traj.a, traj.da, None, "spherical")
    pm = robot.model("spherical")
    pin_idx = [pm.joints[pm.getJointId(n)].idx_q for n in JOINTS]
    mj_idx = [m.jnt_qposadr[m.joint(n).id] for n in JOINTS]
    for k in range(len(traj.t)):
        d.qpos[mj_idx], d.qvel[mj_idx] = q[k, pin_idx], dq[k, pin_idx]
        mujoco.mj_forward(m, d)
        eq = d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        J = d.efc_J.reshape(d.nefc, m.nv)[eq]
        rows = []
        for i in (2, 3):
            jac = []
            for s in (f"loop_{i}_point_1", f"loop_{i}_point_2"):
                jp = np.zeros((3, m.nv))
                mujoco.mj_jacSite(m, d, jp, None, m.site(s).id)
                jac.append(jp)
            rows.append(jac[0] - jac[1])
        np.testing.assert_allclose(J, np.vstack(rows), rtol=0, atol=1e-15)
        assert np.abs(d.efc_pos[eq]).max() < 1e-15


def test_pinocchio_reads_the_mjcf_as_the_same_tree():
    """buildModelAndConstraintsFromMJCF: one composite joint for theta1..b1, the same M."""
    model, points, frames = pin.buildModelAndConstraintsFromMJCF(str(committed_mjcf_path()))
    assert (model.nq, model.nv, len(points), len(frames)) == (9, 9, 2, 0)
    assert list(model.names) == ["universe", "a1", "Composite_theta1", "b2", "b3", "a2", "a3"]
    for i in (2, 3):
        for s in (1, 2):
            assert model.existFrame(f"loop_{i}_point_{s}")
    ref = _pinocchio_redistributed(Psp3Params())
    comp = model.joints[model.getJointId("Composite_theta1")].idx_q
    index = {"a1": model.joints[model.getJointId("a1")].idx_q, "theta1": comp,
             "phi1": comp + 1, "lambda1": comp + 2, "b1": comp + 3}
    for n in ("b2", "b3", "a2", "a3"):
        index[n] = model.joints[model.getJointId(n)].idx_q
    mine = [index[n] for n in JOINTS]
    theirs = [ref.joints[ref.getJointId(n)].idx_q for n in JOINTS]
    q = Psp3().configuration(np.array([0.52, 0.47, 0.5]))
    qm = np.zeros(9)
    qm[mine] = q[theirs]
    M = pin.crba(model, model.createData(), qm)
    Mr = pin.crba(ref, ref.createData(), q)
    M, Mr = (np.triu(x) + np.triu(x, 1).T for x in (M, Mr))
    assert np.abs(M[np.ix_(mine, mine)] - Mr[np.ix_(theirs, theirs)]).max() < 1e-14


# --------------------------------------------------------------------- errors


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"params": Psp3Params(slider_mass=0.0)}, "slider_mass"),
    ({"params": "seed"}, "params"),
    ({"timestep": 0.0}, "timestep"),
    ({"timestep": float("nan")}, "timestep"),
    ({"integrator": "rk4"}, "integrator"),
    ({"solref": (0.02,)}, "solref"),
    ({"solimp": (0.9, 0.95, 0.001, 0.5, float("inf"))}, "solimp"),
    ({"solimp": "stiff"}, "solimp"),
])
def test_invalid_arguments_are_refused(kwargs, field):
    with pytest.raises(InvalidParameter) as info:
        mjcf_string(**kwargs)
    assert field in str(info.value)


def test_options_reach_the_model():
    m = _load(timestep=2e-4, integrator="implicitfast", solref=(0.01, 0.5),
              solimp=(0.95, 0.99, 0.002, 0.5, 2.0))
    assert m.opt.timestep == 2e-4
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    np.testing.assert_array_equal(m.eq_solref, [[0.01, 0.5], [0.01, 0.5]])
    np.testing.assert_array_equal(m.eq_solimp[1], [0.95, 0.99, 0.002, 0.5, 2.0])
