"""Every closure kind with an axis, judged by an independent formulation of the same mechanism:
the closing joint put in the tree and the loop closed by a 6-D weld (point/weld only, which
Pinocchio's ``constraintDynamics`` judges through ``_reference.py``).

The mechanism: a spatial arm of six revolutes (generic axes) from the ground, its tip frame E
closed on a ground frame G that coincides with it at the zero pose, through the kind's joint:

==============  =====  ==================================================  ======
kind            rows   the joints of the twin (from G, axes in G)          motors
==============  =====  ==================================================  ======
revolute        5      R about a                                           1
prismatic       5      P along a                                           1
cylindrical     4      R about a, P along a                                2
universal       4      R about a, R about axis2                            2
planar          3      P along u, P along v (u, v normal to a), R about a  3
==============  =====  ==================================================  ======

In the twin the joints carry a small body D welded to E (6 rows); in the closure form D is
fixed to the arm's last link at E, so the two are the same mechanism with the same masses.
Both are loaded as ``noc.ClosedChain`` s and driven through the same motion of the first arm
joints: the actuator forces and the arm's motion must agree to 1e-9, and the twin must pass the
reference.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from _files import smooth_motion
from _reference import check_result

import noc

#: the arm: joint positions (the ground frame's coordinates) and axes, at the zero pose
ARM = [((0.0, 0.0, 0.0), (0.0, 0.0, 1.0)), ((0.0, 0.0, 0.2), (0.0, 1.0, 0.0)),
       ((0.25, 0.0, 0.25), (1.0, 0.3, 0.2)), ((0.4, 0.1, 0.2), (0.1, 1.0, 0.4)),
       ((0.45, 0.05, 0.05), (0.3, -0.2, 1.0)), ((0.5, -0.05, 0.0), (1.0, 0.1, -0.3))]
TIP = np.array([0.55, 0.0, -0.05])
A, AXIS2 = np.array([0.0, 0.6, 0.8]), np.array([1.0, 0.0, 0.0])  # a and axis2, normal
#: kind -> the arm joints actuated (those best conditioned at the zero pose)
MOTORS = {"revolute": (3,), "prismatic": (4,), "cylindrical": (2, 3), "universal": (3, 5),
          "planar": (1, 3, 4)}
KINDS = {kind: [f"arm{k}" for k in joints] for kind, joints in MOTORS.items()}
#: the motors' amplitude [rad]: a single loop of seven joints moves its passive joints
#: several times faster than its motors
AMPLITUDE = 0.005


def _rod(a: np.ndarray, b: np.ndarray, mass: float) -> pin.Inertia:
    """A slender rod from a to b (joint-frame coordinates; joint frames are ground-aligned)."""
    d = b - a
    length = float(np.linalg.norm(d))
    e = d / length
    inertia = mass * length**2 / 12 * (np.eye(3) - np.outer(e, e)) + 1e-5 * np.eye(3)
    return pin.Inertia(mass, (a + b) / 2, inertia)


def arm() -> tuple[pin.Model, int]:
    """The arm alone (every joint frame aligned with the ground's), and its last joint."""
    model = pin.Model()
    parent, previous = 0, np.zeros(3)
    points = [np.array(p) for p, _ in ARM] + [TIP]
    for k, (p, axis) in enumerate(ARM):
        p = np.array(p)
        jid = model.addJoint(parent, pin.JointModelRevoluteUnaligned(np.array(axis) /
                                                                     np.linalg.norm(axis)),
                             pin.SE3(np.eye(3), p - previous), f"arm{k + 1}")
        model.appendBodyToJoint(jid, _rod(np.zeros(3), points[k + 1] - p, 0.5 - 0.05 * k),
                                pin.SE3.Identity())
        parent, previous = jid, p
    model.addFrame(pin.Frame("E", parent, pin.SE3(np.eye(3), TIP - previous),
                             pin.FrameType.OP_FRAME))
    model.addFrame(pin.Frame("G", 0, pin.SE3(np.eye(3), TIP), pin.FrameType.OP_FRAME))
    return model, parent


DUMMY = pin.Inertia(0.05, np.array([0.01, 0.02, -0.01]), np.diag([2e-5, 3e-5, 4e-5]))


def closure_form(kind: str) -> noc.ClosedChain:
    model, last = arm()
    tip = model.frames[model.getFrameId("E")].placement
    model.appendBodyToJoint(last, DUMMY, tip)
    closure = noc.Closure("G", "E", kind, axis=tuple(A),
                          axis2=tuple(AXIS2) if kind == "universal" else None)
    return noc.ClosedChain(model, [closure], KINDS[kind])


def twin(kind: str) -> noc.ClosedChain:
    model, _ = arm()
    u = np.cross(A, AXIS2)
    u /= np.linalg.norm(u)
    v = np.cross(A, u)
    joints = {"revolute": [("R", A)], "prismatic": [("P", A)],
              "cylindrical": [("R", A), ("P", A)], "universal": [("R", A), ("R", AXIS2)],
              "planar": [("P", u), ("P", v), ("R", A)]}[kind]
    parent, placement = 0, pin.SE3(np.eye(3), TIP)
    for k, (kind_of, axis) in enumerate(joints):
        jm = (pin.JointModelRevoluteUnaligned(axis) if kind_of == "R"
              else pin.JointModelPrismaticUnaligned(axis))
        parent = model.addJoint(parent, jm, placement, f"cut{k + 1}")
        placement = pin.SE3.Identity()
    model.appendBodyToJoint(parent, DUMMY, pin.SE3.Identity())
    model.addFrame(pin.Frame("D", parent, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    return noc.ClosedChain(model, [noc.Closure("D", "E", "frame")], KINDS[kind])


@pytest.fixture(scope="module", params=sorted(KINDS))
def pair(request):
    kind = request.param
    chain = twin(kind)
    qa, dqa, ddqa = smooth_motion(np.zeros(len(KINDS[kind])), n=10, amplitude=AMPLITUDE)
    return kind, chain, noc.inverse_dynamics_result(chain, qa, dqa, ddqa), (qa, dqa, ddqa)


def test_the_twin_passes_the_reference(pair):
    kind, _, res, (_, _, ddqa) = pair
    assert check_result(res, ddqa).failures() == [], kind


def test_the_closure_kind_gives_the_twins_forces_and_motion(pair):
    kind, tw, res_twin, motion = pair
    chain = closure_form(kind)
    res = noc.inverse_dynamics_result(chain, *motion)
    scale = max(1.0, float(np.max(np.abs(res_twin.tau_a))))
    assert float(np.max(np.abs(res.tau_a - res_twin.tau_a))) < 1e-9 * scale, kind
    arm_q = [tw.model.joints[tw.model.getJointId(f"arm{k + 1}")].idx_q for k in range(6)]
    mine = [chain.model.joints[chain.model.getJointId(f"arm{k + 1}")].idx_q for k in range(6)]
    assert np.allclose(res.q[:, mine], res_twin.q[:, arm_q], atol=1e-10)
    assert np.allclose(res.dq[:, mine], res_twin.dq[:, arm_q], atol=1e-9)
