"""Small mechanisms with idle spins, redundant actuation or a real passive freedom, built in code.

* :func:`fivebar_rod`: a planar five-bar (cranks ``crank1``, ``crank2`` actuated) whose second
  distal link is a rod with two ball ends: a ball at the elbow A2 made of three revolutes
  (``b_x``, ``b_y``, ``b_z``, two light links between them) and a point closure at the tip P on
  distal link 1. The rod spins about its line A2-P: one idle coordinate. Its inertia is a
  full, non-axisymmetric tensor with the centre of mass off the line, so that the spin has
  real dynamics.
* :func:`delta`: a 3-arm Delta-like robot: three actuated revolutes ``m1..m3`` at the base, each
  upper arm carrying two parallel rods (a parallelogram) on Pinocchio spherical joints, whose
  other ends are closed by points to a platform on a free-flyer: 6 idle spins.
* :func:`pendulum`: :func:`fivebar_rod` plus a pendulum on a passive revolute hanging from
  distal link 1 (must be refused), or on a ball (``kind="ball"``).
* redundancy: the point five-bar of ``tests/fivebar.py`` with ``elbow1`` actuated too.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

import noc

CRANK, DISTAL, GROUND, ROD = 0.6, 0.8, 1.0, 0.8
QA5 = np.array([-1.2, -2.0])


def _inertia(mass: float, com, diag, rng_seed: int) -> pin.Inertia:
    rng = np.random.default_rng(rng_seed)
    A = rng.normal(size=(3, 3))
    Q, _ = np.linalg.qr(A)
    I = Q @ np.diag(diag) @ Q.T  # noqa: E741
    return pin.Inertia(mass, np.asarray(com, dtype=float), I)


def _revolute(model, parent, name, axis, xyz, inertia, rot=None) -> int:
    joint = {"x": pin.JointModelRX(), "y": pin.JointModelRY(), "z": pin.JointModelRZ()}[axis]
    rot = np.eye(3) if rot is None else rot
    j = model.addJoint(parent, joint, pin.SE3(rot, np.asarray(xyz, dtype=float)), name)
    model.appendBodyToJoint(j, inertia, pin.SE3.Identity())
    model.addFrame(pin.Frame(name + "_link", j, pin.SE3.Identity(), pin.FrameType.BODY))
    return j


def _close(model: pin.Model, q: np.ndarray, j1: int, j2: int, at1: np.ndarray, name: str
           ) -> noc.Closure:
    """A point closure: frame on j1 at its local ``at1``, frame on j2 at the same world point."""
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    world = data.oMi[j1].act(at1)
    local2 = data.oMi[j2].actInv(world)
    f1 = model.addFrame(pin.Frame(f"loop_{name}_point_1", j1, pin.SE3(np.eye(3), at1),
                                  pin.FrameType.OP_FRAME))
    f2 = model.addFrame(pin.Frame(f"loop_{name}_point_2", j2, pin.SE3(np.eye(3), local2),
                                  pin.FrameType.OP_FRAME))
    return noc.Closure(model.frames[f1].name, model.frames[f2].name)


def _fivebar_angles(qa) -> dict[str, float]:
    t1, t2 = float(qa[0]), float(qa[1])
    a1 = np.array([CRANK * np.cos(-t1), CRANK * np.sin(-t1)])
    a2 = np.array([GROUND + CRANK * np.cos(-t2), CRANK * np.sin(-t2)])
    d = a2 - a1
    dist = float(np.hypot(*d))
    h = np.sqrt(DISTAL**2 - (dist / 2) ** 2)
    p = a1 + d / 2 + h * np.array([-d[1], d[0]]) / dist
    w1 = np.arctan2(p[1] - a1[1], p[0] - a1[0])
    return {"crank1": t1, "elbow1": -w1 - t1, "crank2": t2}, p, a2


def fivebar_rod(extra=None, offset=0.0):
    """The five-bar with a ball-ended rod: (model, closures, q_reference, actuated).

    ``offset`` [m] moves the ball's middle revolute ``b_y`` along its axis off the ball's
    centre (a CAD file's rounding): the spin is then idle only nearly.
    """
    m = pin.Model()
    m.gravity = pin.Motion(np.array([0.0, 0.0, -9.81]), np.zeros(3))
    light = pin.Inertia(1e-3, np.zeros(3), 1e-6 * np.eye(3))
    c1 = _revolute(m, 0, "crank1", "y", [0, 0, 0], _inertia(1.0, [CRANK / 2, 0, 0],
                                                           [2e-4, 0.03, 0.03], 1))
    e1 = _revolute(m, c1, "elbow1", "y", [CRANK, 0, 0], _inertia(1.4, [DISTAL / 2, 0, 0],
                                                                [2e-4, 0.07, 0.07], 2))
    c2 = _revolute(m, 0, "crank2", "y", [GROUND, 0, 0], _inertia(1.2, [CRANK / 2, 0, 0],
                                                                [2e-4, 0.04, 0.04], 3))
    bx = _revolute(m, c2, "b_x", "x", [CRANK, 0, 0], light)
    by = _revolute(m, bx, "b_y", "y", [0, offset, 0], light)
    angles, p, a2 = _fivebar_angles(QA5)
    # the rod's frame: at A2, x along A2 -> P at the reference (b_* = 0)
    u = np.array([p[0] - a2[0], 0.0, p[1] - a2[1]])
    u /= np.linalg.norm(u)
    t2 = angles["crank2"]
    R_crank2 = pin.utils.rotate("y", t2)
    R_rod = R_crank2.T @ _frame(u)  # in crank2's (= b_y's at zero) frame
    rod_inertia = _inertia(0.9, [0.45 * ROD, 0.02, -0.01], [0.02, 0.05, 0.06], 4)
    rod = m.addJoint(by, pin.JointModelRZ(), pin.SE3(R_rod, np.array([0.0, -offset, 0.0])),
                     "b_z")
    m.appendBodyToJoint(rod, rod_inertia, pin.SE3.Identity())
    m.addFrame(pin.Frame("rod", rod, pin.SE3.Identity(), pin.FrameType.BODY))
    extra_joint = None
    if extra is not None:
        extra_joint = extra(m, e1)
    q = pin.neutral(m)
    for name, value in angles.items():
        q[m.joints[m.getJointId(name)].idx_q] = value
    closures = [_close(m, q, e1, rod, np.array([DISTAL, 0.0, 0.0]), "1")]
    del extra_joint
    return m, closures, q, ["crank1", "crank2"]


def _frame(u: np.ndarray) -> np.ndarray:
    """A rotation whose x axis is u (3,) and whose z axis is y x u-ish."""
    x = u / np.linalg.norm(u)
    t = np.array([0.0, 1.0, 0.0]) if abs(x[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    z = np.cross(x, t)
    z /= np.linalg.norm(z)
    return np.column_stack([x, np.cross(z, x), z])


def fivebar_rod_chain(**kw) -> noc.ClosedChain:
    m, closures, q, actuated = fivebar_rod()
    return noc.ClosedChain(m, closures, actuated, q_reference=q, **kw)


def pendulum(kind: str = "revolute") -> tuple:
    """The five-bar with a pendulum hanging from distal link 1 (a passive freedom)."""

    def hang(m, parent):
        body = _inertia(0.5, [0.0, 0.0, -0.3], [0.01, 0.012, 0.002], 5)
        if kind == "revolute":
            return _revolute(m, parent, "swing", "y", [DISTAL / 2, 0, 0], body)
        j = m.addJoint(parent, pin.JointModelSpherical(),
                       pin.SE3(np.eye(3), np.array([DISTAL / 2, 0, 0])), "swing")
        m.appendBodyToJoint(j, body, pin.SE3.Identity())
        m.addFrame(pin.Frame("bob", j, pin.SE3.Identity(), pin.FrameType.BODY))
        return j

    return fivebar_rod(extra=hang)


# ---------------------------------------------------------------------- the Delta-like robot

R_BASE, R_PLAT, UPPER, HALF = 0.20, 0.06, 0.25, 0.03
MOTORS = np.array([0.35, 0.4, 0.3])
P0 = np.array([0.01, -0.02, -0.32])


def delta():
    """(model, closures, q_reference, actuated) of the Delta-like robot."""
    m = pin.Model()
    m.gravity = pin.Motion(np.array([0.0, 0.0, -9.81]), np.zeros(3))
    plat = m.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "platform")
    m.appendBodyToJoint(plat, _inertia(0.4, [0, 0, -0.01], [1e-3, 1.2e-3, 2e-3], 10),
                        pin.SE3.Identity())
    m.addFrame(pin.Frame("platform_link", plat, pin.SE3.Identity(), pin.FrameType.BODY))
    rods = []
    for i in range(3):
        g = 2 * np.pi * i / 3
        Rz = pin.utils.rotate("z", g)
        # the motor axis is tangential: the arm's frame x radial, y tangential
        arm = _revolute(m, 0, f"m{i + 1}", "y", Rz @ np.array([R_BASE, 0, 0]),
                        _inertia(0.3, [UPPER / 2, 0, 0], [1e-4, 2e-3, 2e-3], 11 + i), rot=Rz)
        for side, s in (("a", 1.0), ("b", -1.0)):
            j = m.addJoint(arm, pin.JointModelSpherical(),
                           pin.SE3(np.eye(3), np.array([UPPER, s * HALF, 0.0])),
                           f"ball{i + 1}{side}")
            m.appendBodyToJoint(j, _inertia(0.05, [0.0, 0.0, -0.15], [2e-4, 3e-4, 1.5e-4],
                                            20 + 2 * i + (s > 0)), pin.SE3.Identity())
            m.addFrame(pin.Frame(f"rod{i + 1}{side}", j, pin.SE3.Identity(), pin.FrameType.BODY))
            rods.append((i, s, j))
    q = pin.neutral(m)
    q[:3] = P0
    for i in range(3):
        q[m.joints[m.getJointId(f"m{i + 1}")].idx_q] = MOTORS[i]
    # each rod points (in its own frame, spherical at identity) to its platform point
    data = m.createData()
    pin.forwardKinematics(m, data, q)
    closures = []
    for i, s, j in rods:
        g = 2 * np.pi * i / 3
        Rz = pin.utils.rotate("z", g)
        at_plat = Rz @ np.array([R_PLAT, s * HALF, 0.0])
        world = data.oMi[plat].act(at_plat)
        local = data.oMi[j].actInv(world)
        f1 = m.addFrame(pin.Frame(f"loop_{i}{'ab'[s < 0]}_point_1", j,
                                  pin.SE3(np.eye(3), local), pin.FrameType.OP_FRAME))
        f2 = m.addFrame(pin.Frame(f"loop_{i}{'ab'[s < 0]}_point_2", plat,
                                  pin.SE3(np.eye(3), at_plat), pin.FrameType.OP_FRAME))
        closures.append(noc.Closure(m.frames[f1].name, m.frames[f2].name))
    return m, closures, q, ["m1", "m2", "m3"]


def delta_chain(**kw) -> noc.ClosedChain:
    m, closures, q, actuated = delta()
    return noc.ClosedChain(m, closures, actuated, q_reference=q, **kw)
