"""The closure equations of a tree: the residual phi(q) (eq. 2) and its Jacobian Phi (eq. 5-6).

:class:`ClosureEquations` is the part of :class:`noc.ClosedChain` that evaluates its closures
(a base class: the chain supplies the model, its ``pin.Data`` and the closures). Each closure
is a Pinocchio 4 anchor constraint (``PointAnchorConstraintModel`` for a point,
``FrameAnchorConstraintModel`` for a weld), so that one ``computeJointJacobians`` and, per
closure, the anchor's ``calc`` and ``jacobian`` give the residual and Phi together, in each
closure's frame c1; :meth:`ClosureEquations.residual` gives the rows in {B}.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..errors import InvalidChain
from .closures import Closure

__all__ = ["ClosureEquations"]


class ClosureEquations:
    """The residual and Jacobian of a tree's closures (a base of :class:`noc.ClosedChain`).

    Attributes (set by :meth:`_index_closures`):
        closure_frames: the frame ids (frame1, frame2) of every closure.
        closure_rows: the rows (a slice) of every closure in phi and Phi.
        nc: the number of closure rows (3 per point, 6 per weld).
    """

    model: pin.Model
    data: pin.Data
    closures: tuple[Closure, ...]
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
        row = 0
        for c in self.closures:
            if c.kind not in ("point", "frame"):
                raise InvalidChain(f"closure kind {c.kind!r} is declared but not computed yet; "
                                   "use point or frame closures")
            f1, f2 = c.frame_ids(self.model)
            self.closure_frames.append((f1, f2))
            rows = slice(row, row + c.size)
            self.closure_rows.append(rows)
            F1, F2 = self.model.frames[f1], self.model.frames[f2]
            kind = (pin.PointAnchorConstraintModel if c.kind == "point"
                    else pin.FrameAnchorConstraintModel)
            cm = kind(self.model, F1.parentJoint, F1.placement, F2.parentJoint, F2.placement)
            self._anchors.append((cm, cm.createData(), rows, c.kind == "frame"))
            row += c.size
        self.nc = row
        self._has_weld = any(c.kind == "frame" for c in self.closures)
        #: the closure of every 3-row block of Phi (a weld has two blocks)
        self._block_owner = np.array([k for k, c in enumerate(self.closures)
                                      for _ in range(c.size // 3)], dtype=int)

    def residual(self, q: np.ndarray) -> np.ndarray:
        """The closure residual phi(q) (eq. 2), shape (nc,) [m, rad].

        Rows of closure k are ``chain.closure_rows[k]``. A point closure gives p1 - p2 in {B};
        a weld gives [p1 - p2; log3(R1 R2^T)] in {B}.

        Raises:
            ShapeError: q is not a finite configuration of shape (nq,).
        """
        q = self._normalized(q, "q")
        pin.framesForwardKinematics(self.model, self.data, q)
        return self._residual_from_data()

    def _residual_from_data(self) -> np.ndarray:
        r = np.empty(self.nc)
        for c, (f1, f2), rows in zip(self.closures, self.closure_frames, self.closure_rows,
                                     strict=True):
            o1, o2 = self.data.oMf[f1], self.data.oMf[f2]
            r[rows.start:rows.start + 3] = o1.translation - o2.translation
            if c.kind == "frame":
                r[rows.start + 3:rows.stop] = pin.log3(o1.rotation @ o2.rotation.T)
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
        return r, P

    def _rotations(self) -> list[np.ndarray]:
        """R1 of every closure (c1 to {B}) from the anchors' datas of the last pass."""
        return [cd.oMc1.rotation for _, cd, _, _ in self._anchors]
