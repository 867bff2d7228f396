"""Small spatial mechanisms closed by every closure kind, each built twice.

Chain A (two actuated revolutes from the ground) carries body 1 with the closure frame c1;
chain B (m passive revolutes, m = the kind's rows) carries body 2 with c2. So the tree has
2 + m joints, the closure m rows, and two degrees of freedom.

``built(kind)`` gives (a) the chain closed by a closure of that kind, and (b) the same
mechanism with the cut joint put in the tree: body 2 is split into two halves (each half of
its inertia), one at the end of chain B, one hung from body 1 at c1 through the cut joint
(a revolute, a prismatic, a prismatic and a revolute, two revolutes, two prismatics and a
revolute, or a ball and two revolutes at the end of a massless rod of the distance's length),
and the halves are welded (a 6-D frame closure that Pinocchio's constraintDynamics handles).
At the reference pose c2 is placed relative to c1 by a motion the kind allows, so that the
closure holds and its axes in c2 differ from those in c1.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

import noc

ROWS = {"point": 3, "frame": 6, "revolute": 5, "prismatic": 5, "cylindrical": 4,
        "universal": 4, "planar": 3, "distance": 1}
AXIS = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
ACTUATED = ["a1", "a2"]
QA_REF = np.array([0.2, -0.3])
AMPLITUDE = 0.05  # [rad]
COUPLING = (0.1, 0.5)  # follower = 0.1 + 0.5 a1
GRAVITY = np.array([0.0, 0.0, -9.81])


def _inertia(rng: np.random.Generator) -> pin.Inertia:
    m = rng.uniform(0.5, 2.0)
    c = rng.uniform(-0.1, 0.1, 3)
    A = rng.standard_normal((3, 3))
    rot = 0.02 * (A @ A.T) + 0.01 * np.eye(3)
    return pin.Inertia(m, c, rot)


def _rot(axis: np.ndarray, angle: float) -> np.ndarray:
    return pin.exp3(np.asarray(axis, dtype=float) * angle)


def _normals(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    e = np.zeros(3)
    e[int(np.argmin(np.abs(a)))] = 1.0
    n1 = np.cross(a, e)
    n1 /= np.linalg.norm(n1)
    return n1, np.cross(a, n1)


def _relative(kind: str) -> pin.SE3:
    """c1^-1 c2 at the reference: a relative pose the kind allows (not the identity)."""
    a = AXIS
    n1, n2 = _normals(a)
    if kind in ("point", "frame"):
        return pin.SE3(np.eye(3), np.zeros(3)) if kind == "frame" else \
            pin.SE3(_rot(n1, 0.4), np.zeros(3))
    if kind == "revolute":
        return pin.SE3(_rot(a, 0.7), np.zeros(3))
    if kind == "prismatic":
        return pin.SE3(np.eye(3), 0.15 * a)
    if kind == "cylindrical":
        return pin.SE3(_rot(a, -0.5), 0.1 * a)
    if kind == "universal":
        return pin.SE3(_rot(a, 0.6) @ _rot(n1, 0.3), np.zeros(3))
    if kind == "planar":
        return pin.SE3(_rot(a, 0.9), 0.12 * n1 - 0.07 * n2)
    if kind == "distance":
        return pin.SE3(_rot(n2, 0.5), np.array([0.25, 0.1, -0.2]))
    raise ValueError(kind)


def _closure(kind: str, rel: pin.SE3, **kw) -> noc.Closure:
    a = tuple(AXIS)
    if kind == "universal":
        n1, _ = _normals(AXIS)
        # body 2's cross axis: at the reference it is n1 (normal to a) in c1
        return noc.Closure("c1", "c2", "universal", axis=a,
                           axis2=tuple(rel.rotation.T @ _rot(AXIS, 0.6) @ n1), **kw)
    if kind in ("revolute", "prismatic", "cylindrical", "planar"):
        return noc.Closure("c1", "c2", kind, axis=a, **kw)
    return noc.Closure("c1", "c2", kind, **kw)


def _trees(kind: str, seed: int, coupled: bool = False):
    """The common tree (chains A and B), its inertias and the reference q."""
    rng = np.random.default_rng(seed)
    m = ROWS[kind]
    model = pin.Model()
    model.gravity = pin.Motion(GRAVITY, np.zeros(3))
    parent = 0
    for k, name in enumerate(ACTUATED):
        ax = rng.standard_normal(3)
        placement = pin.SE3(_rot(rng.standard_normal(3), 0.5), rng.uniform(-0.3, 0.3, 3))
        if k == 0:
            placement.translation = np.array([0.0, 0.0, 0.5])
        j = model.addJoint(parent, pin.JointModelRevoluteUnaligned(ax / np.linalg.norm(ax)),
                           placement, name)
        model.appendBodyToJoint(j, _inertia(rng), pin.SE3.Identity())
        parent = j
    body1 = parent
    if coupled:  # a leaf on body 1 whose joint follows a1 (a joint coupling)
        j = model.addJoint(body1, pin.JointModelRY(), pin.SE3(np.eye(3), np.array([0.1, 0, 0])),
                           "follower")
        model.appendBodyToJoint(j, _inertia(rng), pin.SE3.Identity())
    parent = 0
    passive = []
    for k in range(m):
        ax = rng.standard_normal(3)
        placement = pin.SE3(_rot(rng.standard_normal(3), 0.6),
                            np.array([0.6, 0.0, 0.3]) if k == 0 else rng.uniform(-0.4, 0.4, 3))
        j = model.addJoint(parent, pin.JointModelRevoluteUnaligned(ax / np.linalg.norm(ax)),
                           placement, f"b{k}")
        model.appendBodyToJoint(j, _inertia(rng), pin.SE3.Identity())
        parent = j
        passive.append(j)
    body2 = parent
    q = np.zeros(model.nq)
    q[:2] = QA_REF
    q[model.nq - m:] = rng.uniform(-0.5, 0.5, m)
    if coupled:
        q[2] = COUPLING[0] + COUPLING[1] * QA_REF[0]
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    return model, body1, body2, q, data, rng


#: a seed per kind whose mechanism moves well clear of singular poses over :func:`motion`
SEEDS = {"revolute": 1, "planar": 2, "frame": 2}


def built(kind: str, seed: int | None = None) -> tuple[noc.ClosedChain, noc.ClosedChain]:
    """(a) the mechanism closed by ``kind``; (b) the same with the cut joint in the tree."""
    seed = SEEDS.get(kind, 7) if seed is None else seed
    model, body1, body2, q, data, rng = _trees(kind, seed)
    return _built(kind, model, body1, body2, q, data, rng)


def coupled(kind: str) -> noc.ClosedChain:
    """(a) of :func:`built` with a follower joint on body 1 coupled to a1."""
    model, body1, body2, q, data, rng = _trees(kind, SEEDS.get(kind, 7), coupled=True)
    rel = _relative(kind)
    M1 = pin.SE3(_rot(rng.standard_normal(3), 0.8), rng.uniform(-0.2, 0.2, 3))
    o_c2 = data.oMi[body1] * M1 * rel
    ma = pin.Model(model)
    ma.addFrame(pin.Frame("c1", body1, M1, pin.FrameType.OP_FRAME))
    ma.addFrame(pin.Frame("c2", body2, data.oMi[body2].inverse() * o_c2,
                          pin.FrameType.OP_FRAME))
    return noc.ClosedChain(ma, [_closure(kind, rel), noc.JointCoupling("follower", "a1",
                                                                       COUPLING)],
                           ACTUATED, q_reference=q)


def _built(kind, model, body1, body2, q, data, rng):
    rel = _relative(kind)
    # c1 on body 1 somewhere; c2 on body 2 where c1 * rel is at the reference
    M1 = pin.SE3(_rot(rng.standard_normal(3), 0.8), rng.uniform(-0.2, 0.2, 3))
    o_c1 = data.oMi[body1] * M1
    o_c2 = o_c1 * rel
    M2 = data.oMi[body2].inverse() * o_c2
    ma = pin.Model(model)
    ma.addFrame(pin.Frame("c1", body1, M1, pin.FrameType.OP_FRAME))
    ma.addFrame(pin.Frame("c2", body2, M2, pin.FrameType.OP_FRAME))
    chain_a = noc.ClosedChain(ma, [_closure(kind, rel)], ACTUATED, q_reference=q)

    # (b): halve body 2's inertia; the other half hangs from c1 through the cut joint. The
    # tree is rebuilt in depth-first order (chain A, the cut joints, chain B), as Pinocchio's
    # crba and constraintDynamics need: each subtree's velocities contiguous.
    I2 = model.inertias[body2]
    half = pin.Inertia(I2.mass / 2, I2.lever, I2.inertia / 2)
    a = AXIS
    n1, n2 = _normals(a)
    joints: list[pin.JointModel] = []
    placements: list[pin.SE3] = []
    if kind in ("revolute", "prismatic"):
        cls = pin.JointModelRevoluteUnaligned if kind == "revolute" else \
            pin.JointModelPrismaticUnaligned
        joints = [cls(a)]
    elif kind == "cylindrical":
        joints = [pin.JointModelPrismaticUnaligned(a), pin.JointModelRevoluteUnaligned(a)]
    elif kind == "universal":
        joints = [pin.JointModelRevoluteUnaligned(a),
                  pin.JointModelRevoluteUnaligned(_rot(AXIS, 0.6) @ n1)]
    elif kind == "planar":
        joints = [pin.JointModelPrismaticUnaligned(n1), pin.JointModelPrismaticUnaligned(n2),
                  pin.JointModelRevoluteUnaligned(a)]
    elif kind == "distance":
        d = rel.translation
        e1, e2 = _normals(d / np.linalg.norm(d))
        joints = [pin.JointModelSpherical(), pin.JointModelRevoluteUnaligned(e1),
                  pin.JointModelRevoluteUnaligned(e2)]
        placements = [M1, pin.SE3(np.eye(3), d), pin.SE3.Identity()]
    elif kind == "point":
        joints = [pin.JointModelSpherical()]
    X = pin.SE3(rel.rotation, np.zeros(3)) if kind == "distance" else rel
    if joints and not placements:
        placements = [M1] + [pin.SE3.Identity()] * (len(joints) - 1)
    if not joints:  # a weld: the half hangs from body 1 directly
        X = M1 * rel
    mb = pin.Model()
    mb.gravity = model.gravity
    new_id = {0: 0}

    def copy(j: int, inertia: pin.Inertia | None = None) -> None:
        jid = mb.addJoint(new_id[model.parents[j]], model.joints[j].extract() if hasattr(
            model.joints[j], "extract") else model.joints[j], model.jointPlacements[j],
            model.names[j])
        mb.appendBodyToJoint(jid, model.inertias[j] if inertia is None else inertia,
                             pin.SE3.Identity())
        new_id[j] = jid

    for j in (1, 2):
        copy(j)
    parent = new_id[body1]
    for k, (jm, pl) in enumerate(zip(joints, placements, strict=True)):
        parent = mb.addJoint(parent, jm, pl, f"cut{k}")
        if k < len(joints) - 1:
            mb.appendBodyToJoint(parent, pin.Inertia.Zero(), pin.SE3.Identity())
    # the half of body 2 in the last cut joint's frame: body 2 = (that frame) X M2^-1
    to_body2 = X * M2.inverse()
    mb.appendBodyToJoint(parent, to_body2.act(half), pin.SE3.Identity())
    mb.addFrame(pin.Frame("w1", parent, to_body2, pin.FrameType.OP_FRAME))
    for j in range(3, model.njoints):
        copy(j, half if j == body2 else None)
    mb.addFrame(pin.Frame("w2", new_id[body2], pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    qb = pin.neutral(mb)
    qb[:2] = q[:2]
    qb[mb.nq - (model.nq - 2):] = q[2:]
    chain_b = noc.ClosedChain(mb, [noc.Closure("w1", "w2", "frame")], ACTUATED,
                              q_reference=qb)
    return chain_a, chain_b


def motion(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """qa, dqa, ddqa of a smooth motion of the two actuated joints near the reference."""
    w, amp = np.array([1.3, 0.9]), AMPLITUDE
    qa = QA_REF + amp * np.sin(w * t)
    return qa, amp * w * np.cos(w * t), -amp * w * w * np.sin(w * t)
