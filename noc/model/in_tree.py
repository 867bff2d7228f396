"""The in-tree formulation of a chain's closures: what :mod:`noc.verify` checks new kinds with.

Pinocchio 4.1's ``constraintDynamics`` accepts 3-D and 6-D constraints only. A closure of
another kind (revolute, prismatic, cylindrical, universal, planar, distance) is the joint that
was cut; :func:`in_tree_chain` puts that joint back in the tree and closes the loop by a weld
instead, so that Pinocchio can check the mechanism:

* body 2 (the body of the closure's frame2) is split in two halves, each with half of its
  inertia (the halves together are the same rigid body); one half stays where it is, the
  other hangs from frame1 through the cut joint: a revolute about a (revolute), a prismatic
  along a (prismatic), a prismatic and a revolute along and about a (cylindrical), revolutes
  about a and about body 2's cross axis (universal), prismatics along n1, n2 and a revolute
  about a (planar), or a ball joint at frame1, a massless rod of the closure's length and two
  revolutes normal to the rod at its end (distance: a ball and a universal joint, so that the
  rod cannot spin idle);
* the moved half is welded (a 6-D frame closure) to the half that stayed, at frame2.

The cut joints' bodies between frame1 and the moved half are massless (Pinocchio handles
massless intermediate bodies). The geometry is taken at the chain's closed reference pose
(:attr:`noc.ClosedChain.reference_start`), where every cut joint is at zero. The tree is
rebuilt depth first (each cut chain right after the joint of its frame1), as Pinocchio's
``crba`` and ``constraintDynamics`` need. Point and weld closures and joint couplings (which
have no in-tree form) are kept as they are.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..errors import INTERNAL_FRAME_PREFIX, InvalidChain
from .chain import ClosedChain, check_chain
from .closures import Closure
from .kinds import normal_basis

__all__ = ["InTree", "in_tree_chain"]


class InTree:
    """The in-tree chain of :func:`in_tree_chain` and how its coordinates map to the chain's.

    Attributes:
        chain: the in-tree :class:`noc.ClosedChain` (point and weld closures, and the
            original chain's joint couplings).
        iq: the entries of the in-tree q that are the original q, (nq,) indices.
        iv: the entries of the in-tree dq that are the original dq, (nv,) indices.
    """

    def __init__(self, chain: ClosedChain, iq: np.ndarray, iv: np.ndarray):
        self.chain, self.iq, self.iv = chain, iq, iv

    def q_of(self, q: np.ndarray) -> np.ndarray:
        """An in-tree configuration (its nq,) with the original q (nq,) and the cut joints at 0."""
        out = pin.neutral(self.chain.model)
        out[self.iq] = q
        return out


def _cut_joints(c: Closure, rel: pin.SE3, length: float | None
                ) -> tuple[list[pin.JointModel], list[pin.SE3]]:
    """The cut joint(s) of closure c and their placements after the first (at frame1)."""
    if c.kind == "distance":
        d = rel.translation
        e1, e2 = normal_basis(d / np.linalg.norm(d))
        rod = (length if length is not None else np.linalg.norm(d)) * d / np.linalg.norm(d)
        return ([pin.JointModelSpherical(), pin.JointModelRevoluteUnaligned(e1),
                 pin.JointModelRevoluteUnaligned(e2)], [pin.SE3(np.eye(3), rod),
                                                        pin.SE3.Identity()])
    a = np.asarray(c.axis, dtype=float)
    n1, n2 = normal_basis(a)
    rev, pri = pin.JointModelRevoluteUnaligned, pin.JointModelPrismaticUnaligned
    joints = {"revolute": [rev(a)], "prismatic": [pri(a)], "cylindrical": [pri(a), rev(a)],
              "planar": [pri(n1), pri(n2), rev(a)]}.get(c.kind)
    if c.kind == "universal":
        joints = [rev(a), rev(rel.rotation @ np.asarray(c.axis2, dtype=float))]
    if joints is None:  # pragma: no cover - point and frame are not cut
        raise InvalidChain(f"closure kind {c.kind!r} has no in-tree form")
    return joints, [pin.SE3.Identity()] * (len(joints) - 1)


def in_tree_chain(chain: ClosedChain) -> InTree:
    """The chain with every closure of a new kind replaced by its joint in the tree and a weld.

    See the module notes. The in-tree chain has the same actuated joints, the original
    closures of kind point and frame and joint couplings, and one weld ``frame`` closure per
    replaced closure.

    Raises:
        InvalidChain: ``chain`` is not a :class:`noc.ClosedChain`.
        NotConverged: the chain's reference pose cannot be closed.
    """
    check_chain(chain)
    model = chain.model
    q_ref = chain.reference_start.q
    data = model.createData()
    pin.framesForwardKinematics(model, data, q_ref)
    lengths = {ev.rows.start: getattr(ev, "length", None) for ev in chain._kind_rows}
    cuts: dict[int, list[tuple[int, Closure, slice]]] = {}
    for k, (c, (f1, _), rows) in enumerate(zip(chain.closures, chain.closure_frames,
                                                chain.closure_rows, strict=True)):
        if c.kind not in ("point", "frame", "coupling"):
            cuts.setdefault(model.frames[f1].parentJoint, []).append((k, c, rows))
    inertias = [pin.Inertia(inertia) for inertia in model.inertias]
    out = pin.Model()
    out.gravity = model.gravity
    new_id = {0: 0}
    welds: list[tuple[int, pin.SE3, str]] = []  # (joint, placement, frame2's name)
    children: dict[int, list[int]] = {}
    for j in range(1, model.njoints):
        children.setdefault(model.parents[j], []).append(j)

    def add_cuts(j: int) -> None:
        for k, c, rows in cuts.get(j, []):
            f1, f2 = chain.closure_frames[k]
            o1, o2 = data.oMf[f1], data.oMf[f2]
            joints, after = _cut_joints(c, o1.actInv(o2), lengths.get(rows.start))
            parent = new_id[j]
            placements = [model.frames[f1].placement, *after]
            for i, (jm, pl) in enumerate(zip(joints, placements, strict=True)):
                parent = out.addJoint(parent, jm, pl, f"noc_in_tree_cut{k}_{i}")
                if i < len(joints) - 1:
                    out.appendBodyToJoint(parent, pin.Inertia.Zero(), pin.SE3.Identity())
            # the last cut frame at the reference: frame1 (and the rod, for a distance)
            end = o1
            for pl in after:
                end = end * pl
            j2 = model.frames[f2].parentJoint
            half = pin.Inertia(inertias[j2].mass / 2, inertias[j2].lever,
                               inertias[j2].inertia / 2)
            inertias[j2] = half
            out.appendBodyToJoint(parent, end.actInv(data.oMi[j2]).act(half),
                                  pin.SE3.Identity())
            welds.append((parent, end.actInv(o2), model.frames[f2].name))

    def visit(j: int) -> None:
        if j:
            new_id[j] = out.addJoint(new_id[model.parents[j]], model.joints[j],
                                     model.jointPlacements[j], model.names[j])
        add_cuts(j)
        for child in children.get(j, []):
            visit(child)

    order: list[int] = []
    visit(0)
    for j in range(1, model.njoints):
        out.appendBodyToJoint(new_id[j], inertias[j], pin.SE3.Identity())
        order.append(j)
    for f in list(model.frames)[1:]:
        if f.name.startswith(INTERNAL_FRAME_PREFIX) or f.type == pin.FrameType.JOINT:
            continue
        out.addFrame(pin.Frame(f.name, new_id[f.parentJoint], f.placement, f.type), False)
    closures: list[Closure] = []
    for k, (joint, placement, name2) in enumerate(welds):
        name1 = f"noc_in_tree_weld{k}"
        out.addFrame(pin.Frame(name1, joint, placement, pin.FrameType.OP_FRAME), False)
        closures.append(Closure(name1, name2, "frame"))
    kept = [c for c in chain.closures if c.kind in ("point", "frame", "coupling")]
    iq = np.concatenate([np.arange(out.idx_qs[new_id[j]], out.idx_qs[new_id[j]] + out.nqs[
        new_id[j]]) for j in order]).astype(int) if order else np.zeros(0, int)
    iv = np.concatenate([np.arange(out.idx_vs[new_id[j]], out.idx_vs[new_id[j]] + out.nvs[
        new_id[j]]) for j in order]).astype(int) if order else np.zeros(0, int)
    q0 = pin.neutral(out)
    q0[iq] = q_ref
    tree = ClosedChain(out, kept + closures, chain.actuated, q_reference=q0,
                       singular_threshold=chain.singular_threshold, tol=chain.tol,
                       max_iter=chain.max_iter)
    return InTree(tree, iq, iv)
