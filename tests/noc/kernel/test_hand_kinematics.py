"""The closure pass's kinematics by hand (``cpp/kinematics.cpp``), against Pinocchio's.

The kernel's closure pass (the residual and Phi at each Newton iterate, the world Jacobian
that the inverse dynamics reuses) writes data.oMi and the world Jacobian's columns by hand
for the joints of a fixed axis (revolute, unbounded revolute, prismatic: aligned or not) and
the quaternion joints (spherical, free flyer) and the translation joint. The independent
route is ``pin.computeJointJacobians`` on a fresh Data:
- on trees of every such joint type, at random placements, axes and configurations, each
  world placement and each Jacobian column agree to 1e-13 (entries of order one);
- a model with another joint (planar, universal, spherical ZYX) is left to Pinocchio: the
  binding says so and its numbers are Pinocchio's exactly;
- on the chains of both_paths, the kernel with the pass by hand (``ChainKernel.hand``) and
  with computeJointJacobians give the closure rows, the forces of a motion and the
  joint-space model to 1e-12; a model with a composite joint cannot have it switched on.
The compare mode of the whole suite checks the kernel against the Python path besides.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from both_paths import CHAINS, built, close, motion, needs_kernel, with_and_without

import noc
from noc.compiled import chains, loader

pytestmark = needs_kernel


@pytest.fixture(scope="module")
def hand_kinematics():
    return loader._load()[0].hand_kinematics


def _unit(rng) -> np.ndarray:
    v = rng.standard_normal(3)
    return v / np.linalg.norm(v)


def _unbounded_unaligned(axis: np.ndarray) -> pin.JointModel:
    """A continuous joint about ``axis`` as Pinocchio's URDF parser makes it (its Python
    constructor takes no axis); about +e_k the parser makes the aligned RUBX, RUBY, RUBZ."""
    x, y, z = (float(c) for c in axis)
    urdf = f"""<robot name="one"><link name="a"/><link name="b"/>
      <joint name="j" type="continuous"><parent link="a"/><child link="b"/>
      <axis xyz="{x!r} {y!r} {z!r}"/></joint></robot>"""
    joint = pin.buildModelFromXML(urdf).joints[1]
    assert joint.shortname() in ("JointModelRevoluteUnboundedUnaligned", "JointModelRUBX",
                                 "JointModelRUBY", "JointModelRUBZ")
    return joint


#: each joint type the pass writes by hand, made from a random unit axis
HAND_JOINTS = {
    "RX": lambda a: pin.JointModelRX(), "RY": lambda a: pin.JointModelRY(),
    "RZ": lambda a: pin.JointModelRZ(),
    "RevoluteUnaligned": lambda a: pin.JointModelRevoluteUnaligned(a),
    "RUBX": lambda a: pin.JointModelRUBX(), "RUBY": lambda a: pin.JointModelRUBY(),
    "RUBZ": lambda a: pin.JointModelRUBZ(),
    "RevoluteUnboundedUnaligned": _unbounded_unaligned,
    "PX": lambda a: pin.JointModelPX(), "PY": lambda a: pin.JointModelPY(),
    "PZ": lambda a: pin.JointModelPZ(),
    "PrismaticUnaligned": lambda a: pin.JointModelPrismaticUnaligned(a),
    "Spherical": lambda a: pin.JointModelSpherical(),
    "FreeFlyer": lambda a: pin.JointModelFreeFlyer(),
    "Translation": lambda a: pin.JointModelTranslation()}


def _tree(kinds: list[str], seed: int) -> pin.Model:
    """A tree of the given joint types, each on a random earlier joint (or the universe) at
    a random placement."""
    rng = np.random.default_rng(seed)
    model = pin.Model()
    for n, kind in enumerate(kinds):
        parent = int(rng.integers(0, n + 1))
        make = HAND_JOINTS[kind] if kind in HAND_JOINTS else getattr(pin, f"JointModel{kind}")
        joint = make(_unit(rng)) if kind in HAND_JOINTS else make()
        model.addJoint(parent, joint, pin.SE3.Random(), f"j{n}_{kind}")
    return model


def _random_q(model: pin.Model, rng) -> np.ndarray:
    """A configuration on the model's manifold, a step of order one from the neutral one."""
    return pin.integrate(model, pin.neutral(model), rng.uniform(-2.0, 2.0, model.nv))


def _pinocchio(model: pin.Model, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    data = model.createData()
    J = pin.computeJointJacobians(model, data, q).copy()
    oMi = np.vstack([data.oMi[i].homogeneous for i in range(1, model.njoints)])
    return oMi, J


def _agrees(hand_kinematics, model: pin.Model, rng, n: int, tol: float) -> None:
    """At n random configurations: the pass by hand is allowed, and its oMi and J are
    Pinocchio's to tol of their largest entry (at least 1)."""
    for _ in range(n):
        q = _random_q(model, rng)
        ok, oMi, J = hand_kinematics(model, q)
        ref_oMi, ref_J = _pinocchio(model, q)
        assert ok
        assert np.abs(oMi - ref_oMi).max() < tol * max(1.0, np.abs(ref_oMi).max())
        assert np.abs(J - ref_J).max() < tol * max(1.0, np.abs(ref_J).max())


@pytest.mark.parametrize("kind", sorted(HAND_JOINTS))
def test_each_joint_type_as_pinocchio_computes_it(hand_kinematics, kind):
    """A chain of four joints of one type on random parents: oMi and J to 1e-13."""
    _agrees(hand_kinematics, _tree([kind] * 4, seed=len(kind)), np.random.default_rng(7), 5,
            1e-13)


@pytest.mark.parametrize("axis", [(0.0, -1.0, 0.0), (-1.0, 0.0, 0.0), (0.0, 0.0, -1.0),
                                  (0.0, 0.0, 1.0), (1.0, 0.0, 0.0)])
def test_an_unaligned_joint_about_a_frame_axis(hand_kinematics, axis):
    """URDF joints about +-e_k (the five-bar's are about -e_y) take the aligned formulas with
    the angle's sign: revolute, continuous and prismatic, against Pinocchio's."""
    axis = np.array(axis)
    model = pin.Model()
    joints = [pin.JointModelRevoluteUnaligned(axis), _unbounded_unaligned(axis),
              pin.JointModelPrismaticUnaligned(axis)]
    for n, joint in enumerate(joints * 2):
        model.addJoint(n, joint, pin.SE3.Random(), f"j{n}")
    _agrees(hand_kinematics, model, np.random.default_rng(9), 5, 1e-13)


def test_a_tree_of_every_type_together(hand_kinematics):
    """All fifteen types in one random tree, twice over, at twenty configurations."""
    kinds = sorted(HAND_JOINTS) * 2
    np.random.default_rng(3).shuffle(kinds)
    model = _tree(kinds, seed=11)
    _agrees(hand_kinematics, model, np.random.default_rng(5), 20, 1e-12)


def test_a_planted_fault_is_seen(hand_kinematics):
    """The comparison is tight: a joint placement 1e-12 off in its translation moves the
    world placements and the Jacobian by that much, beyond the test's 1e-13."""
    model = _tree(["RevoluteUnaligned", "PrismaticUnaligned", "Spherical"], seed=2)
    q = _random_q(model, np.random.default_rng(1))
    ref_oMi, ref_J = _pinocchio(model, q)
    model.jointPlacements[1] = pin.SE3(model.jointPlacements[1].rotation,
                                       model.jointPlacements[1].translation + 1e-12)
    _, oMi, J = hand_kinematics(model, q)  # the placement is read at each call
    assert np.abs(oMi - ref_oMi).max() > 5e-13
    assert np.abs(J - ref_J).max() > 5e-13


@pytest.mark.parametrize("other", ["Planar", "SphericalZYX"])
def test_another_joint_is_left_to_pinocchio(hand_kinematics, other):
    model = _tree(["RZ", other, "PX"], seed=4)
    q = _random_q(model, np.random.default_rng(2))
    ok, oMi, J = hand_kinematics(model, q)
    ref_oMi, ref_J = _pinocchio(model, q)
    assert not ok
    assert np.array_equal(oMi, ref_oMi) and np.array_equal(J, ref_J)


def test_a_configuration_of_the_wrong_size_is_refused(hand_kinematics):
    model = _tree(["RZ", "PX"], seed=1)
    with pytest.raises(ValueError, match="nq"):
        hand_kinematics(model, np.zeros(model.nq + 1))


@pytest.fixture(scope="module", params=sorted(CHAINS))
def named(request):
    chain = built(request.param)
    return request.param, chain, chains.kernel_of(loader._load()[0], chain)


def _both(kernel, call):
    """call() with the pass by hand and with computeJointJacobians."""
    return with_and_without(kernel, "hand", call)


def test_the_pass_by_hand_runs_where_every_joint_allows_it(named):
    name, chain, kernel = named
    allowed = all(j.shortname().removeprefix("JointModel") in HAND_JOINTS
                  for j in list(chain.model.joints)[1:])
    assert kernel.hand == allowed, name
    if name == "psp3-mjcf":  # a composite joint
        assert not allowed
        kernel.hand = True
        assert not kernel.hand


def test_the_chains_numbers_equal_those_of_pinocchios_pass(monkeypatch, named):
    """The closure rows at the reference, the forces of a motion tracked from the reference
    and the joint-space model of a batch: to 1e-12 with either pass."""
    name, chain, kernel = named
    if not kernel.hand:
        pytest.skip("computeJointJacobians on this chain")
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    qa, dqa, ddqa = motion(chain, 12)
    (r, P), (r0, P0) = _both(kernel, lambda: tuple(
        np.array(x) for x in kernel.closure_rows(chain.q_reference)))
    assert np.abs(r - r0).max() < 1e-13 and np.abs(P - P0).max() < 1e-12, name
    by_hand, by_pin = _both(kernel, lambda: noc.inverse_dynamics(
        chain, qa, dqa, ddqa, q_guess=chain.q_reference))
    assert close(by_pin, by_hand, 1e-12), (name, np.abs(by_hand - by_pin).max())
    by_hand, by_pin = _both(kernel, lambda: noc.joint_space_model(chain, qa, dqa))
    for field in ("I", "C", "tau_g"):
        a, b = getattr(by_pin, field), getattr(by_hand, field)
        assert close(a, b, 1e-12), (name, field)
