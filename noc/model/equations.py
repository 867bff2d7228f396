"""The closure equations of a tree: the residual phi(q) (eq. 2) and its Jacobian Phi (eq. 5-6).

:class:`ClosureEquations` is the part of :class:`noc.ClosedChain` that evaluates its closures
(a base class: the chain supplies the model, its ``pin.Data`` and the closures). A point or a
weld is a Pinocchio 4 anchor constraint (``PointAnchorConstraintModel`` for a point,
``FrameAnchorConstraintModel`` for a weld), so that one ``computeJointJacobians`` and, per
closure, the anchor's ``calc`` and ``jacobian`` give the residual and Phi together, in each
closure's frame c1; :meth:`ClosureEquations.residual` gives their rows in {B}. The other kinds
(revolute, prismatic, cylindrical, universal, planar, distance) and the joint couplings are
evaluated by :mod:`noc.model.kinds` from the same pass; their public rows are in c1 (see
there), so a chain with one of them maps its rows to the public ones by one orthogonal
(nc, nc) matrix (:meth:`ClosureEquations._row_map`) instead of per-block rotations.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..errors import UnknownName
from .closures import Closure, JointCoupling
from .kinds import CouplingRows, KindRows, kind_rows, row_names

__all__ = ["ClosureEquations", "rows_to_local", "rows_to_public"]


class ClosureEquations:
    """The residual and Jacobian of a tree's closures (a base of :class:`noc.ClosedChain`).

    Attributes (set by :meth:`_index_closures`):
        closure_frames: the frame ids (frame1, frame2) of every closure (for a joint
            coupling, the frames of its two joints; the universe's for a missing joint2).
        closure_rows: the rows (a slice) of every closure in phi and Phi.
        nc: the number of closure rows (:data:`noc.CLOSURE_KINDS`; 1 per coupling).
    """

    model: pin.Model
    data: pin.Data
    closures: tuple[Closure | JointCoupling, ...]
    q_reference: np.ndarray
    _state_owner: object

    @property
    def nv(self) -> int:
        """Size of the velocity vector dq (the tangent space)."""
        return self.model.nv

    def _index_closures(self) -> None:
        self.closure_frames: list[tuple[int, int]] = []
        self.closure_rows: list[slice] = []
        #: Pinocchio 4 anchor constraints of the closures (PointAnchor / FrameAnchor), with
        #: their datas: residual and Jacobian in one pass (see :meth:`_evaluate`).
        self._anchors: list[tuple[object, object, slice, bool]] = []
        #: the evaluators of the other kinds and of the couplings (:mod:`noc.model.kinds`)
        self._kind_rows: list[KindRows | CouplingRows] = []
        row = 0
        for c in self.closures:
            rows = slice(row, row + c.size)
            self.closure_rows.append(rows)
            row += c.size
            if isinstance(c, JointCoupling):
                f1 = self._joint_frame(c.joint1)
                f2 = 0 if c.joint2 is None else self._joint_frame(c.joint2)
                self.closure_frames.append((f1, f2))
                self._kind_rows.append(kind_rows(self.model, c, rows, (f1, f2),
                                                 self.q_reference))
                continue
            f1, f2 = c.frame_ids(self.model)
            self.closure_frames.append((f1, f2))
            if c.kind not in ("point", "frame"):
                self._kind_rows.append(kind_rows(self.model, c, rows, (f1, f2),
                                                 self.q_reference))
                continue
            F1, F2 = self.model.frames[f1], self.model.frames[f2]
            kind = (pin.PointAnchorConstraintModel if c.kind == "point"
                    else pin.FrameAnchorConstraintModel)
            cm = kind(self.model, F1.parentJoint, F1.placement, F2.parentJoint, F2.placement)
            self._anchors.append((cm, cm.createData(), rows, c.kind == "frame"))
        self.nc = row
        self._has_weld = any(c.kind == "frame" for c in self.closures)
        #: a closure of another kind than point and weld, or a coupling: rows map by _row_map
        self._general = bool(self._kind_rows)
        #: the closure of every 3-row block of Phi (a weld has two blocks; point/weld only)
        self._block_owner = np.array([k for k, c in enumerate(self.closures)
                                      for _ in range(c.size // 3)], dtype=int)

    def _joint_frame(self, name: str) -> int:
        """The id of the frame of joint ``name`` (a coupling's, for what loops over frames)."""
        if not self.model.existJointName(name):
            raise UnknownName(name, "joint", list(self.model.names)[1:])
        joint = self.model.getJointId(name)
        for i, frame in enumerate(self.model.frames):
            if frame.parentJoint == joint and frame.type == pin.FrameType.JOINT:
                return i
        return 0  # pragma: no cover - every Pinocchio joint has its frame

    @property
    def closure_row_names(self) -> list[str]:
        """A name for each closure row, in the order of phi, Phi and the closure forces.

        ``"c<k> <component>"`` with k the closure's index from 0: ``force x`` ... ``moment z``
        for a point or a weld (in {B}); for the other kinds the components in c1 of
        :mod:`noc.model.kinds` (``force along n1``, ``moment about n2``, ``moment about a x
        a2``, ``force along p1 - p2``, ...), ``coupling force`` for a joint coupling.
        """
        return row_names(self.closures)

    def residual(self, q: np.ndarray) -> np.ndarray:
        """The closure residual phi(q) (eq. 2), shape (nc,) [m, rad].

        Rows of closure k are ``chain.closure_rows[k]``. A point closure gives p1 - p2 in {B};
        a weld gives [p1 - p2; log3(R1 R2^T)] in {B}; the other kinds their rows in c1 and a
        joint coupling q1 - offset1 - poly(q2 - offset2) (:mod:`noc.model.kinds`).

        Raises:
            ShapeError: q is not a finite configuration of shape (nq,).
        """
        q = self._normalized(q, "q")
        pin.framesForwardKinematics(self.model, self.data, q)
        return self._residual_from_data(q)

    def _residual_from_data(self, q: np.ndarray) -> np.ndarray:
        r = np.empty(self.nc)
        for c, (f1, f2), rows in zip(self.closures, self.closure_frames, self.closure_rows,
                                     strict=True):
            if c.kind not in ("point", "frame"):
                continue
            o1, o2 = self.data.oMf[f1], self.data.oMf[f2]
            r[rows.start:rows.start + 3] = o1.translation - o2.translation
            if c.kind == "frame":
                r[rows.start + 3:rows.stop] = pin.log3(o1.rotation @ o2.rotation.T)
        for ev in self._kind_rows:
            r[ev.rows] = ev.sign * ev.residual(self.data, q)
        return r

    def _evaluate(self, q: np.ndarray, data: pin.Data | None = None, exact: bool = True
                  ) -> tuple[np.ndarray, np.ndarray]:
        """The closure residual and Jacobian in the closures' own frames, from one pass.

        One ``computeJointJacobians`` and, per closure, the anchor constraint's ``calc`` and
        ``jacobian``. Closure k's rows are expressed in the frame c1 of its ``frame1``, with the
        sign p2 - p1: the residual is [c1Mc2.translation; log3(c1Mc2.rotation)] (a point: the
        translation only) and the Jacobian the matching velocity rows. Both are the {B} rows of
        :meth:`residual` and :func:`noc.Phi` premultiplied by -diag(R1^T, R1^T), an orthogonal
        change of the rows: their norms, least-squares solutions and L are the same. q (nq,)
        must be normalized. The datas of the anchors then hold this pass. With ``exact``
        False, a weld's residual is the anchor's own error (its translation part differs at
        second order): enough to check a closed form, not for Newton's steps.

        Returns:
            r_local (nc,) [m, rad] and Phi_local (nc, nv).
        """
        model = self.model
        data = self.data if data is None else data
        self._state_owner = None
        pin.computeJointJacobians(model, data, q)
        r = np.empty(self.nc)
        P = np.empty((self.nc, self.nv))
        for cm, cd, rows, weld in self._anchors:
            cm.calc(model, data, cd)
            P[rows] = cm.jacobian(model, data, cd)
            if weld and exact:
                c1Mc2 = cd.c1Mc2
                r[rows.start:rows.start + 3] = c1Mc2.translation
                r[rows.start + 3:rows.stop] = pin.log3(c1Mc2.rotation)
            else:
                r[rows] = cd.constraint_position_error
        for ev in self._kind_rows:
            r[ev.rows] = ev.residual(data, q)
            P[ev.rows] = ev.jacobian(model, data, q)
        return r, P

    def _accelerations(self, data: pin.Data, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray,
                       out: np.ndarray) -> None:
        """The other kinds' local Phi ddq + gamma into ``out`` (nc,); forwardKinematics done.

        (The anchors' rows are their ``constraint_acceleration_error``.)
        """
        for ev in self._kind_rows:
            out[ev.rows] = ev.acceleration(self.model, data, q, dq, ddq)

    def _rotations(self) -> list[np.ndarray]:
        """R1 of every closure (c1 to {B}) from the anchors' datas of the last pass."""
        return [cd.oMc1.rotation for _, cd, _, _ in self._anchors]

    def _row_map(self) -> np.ndarray:
        """W (nc, nc), orthogonal: public rows = W local rows, from the last pass.

        -R1 on every 3-row block of a point or a weld (the anchors' datas), and each other
        closure's sign (-1; +1 for a coupling) on its rows (:mod:`noc.model.kinds`).
        """
        W = np.zeros((self.nc, self.nc))
        for _, cd, rows, _ in self._anchors:
            R = -cd.oMc1.rotation
            for start in range(rows.start, rows.stop, 3):
                W[start:start + 3, start:start + 3] = R
        for ev in self._kind_rows:
            idx = np.arange(ev.rows.start, ev.rows.stop)
            W[idx, idx] = ev.sign
        return W


def rows_to_public(R: np.ndarray, local: np.ndarray) -> np.ndarray:
    """Closure rows (nc,) or (nc, k) from the local convention (c1, p2 - p1) to the public one.

    ``R`` is R1 (c1 to {B}) per 3-row block, (nc / 3, 3, 3), for point and weld closures only,
    or the row map W (nc, nc) of :meth:`ClosureEquations._row_map`.
    """
    if R.ndim == 2:
        return R @ local
    shape = local.shape
    return -(R @ local.reshape(shape[0] // 3, 3, -1)).reshape(shape)


def rows_to_local(R: np.ndarray, public: np.ndarray) -> np.ndarray:
    """The inverse of :func:`rows_to_public` (R orthogonal: its transpose)."""
    if R.ndim == 2:
        return R.T @ public
    shape = public.shape
    return -(R.transpose(0, 2, 1) @ public.reshape(shape[0] // 3, 3, -1)).reshape(shape)
