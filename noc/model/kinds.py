"""The rows of the closure kinds beyond point and weld, and of joint couplings, in c1.

:mod:`noc.model.equations` evaluates point and weld closures with Pinocchio's anchor
constraints; the other kinds of :data:`noc.CLOSURE_KINDS` (revolute, prismatic, cylindrical,
universal, planar, distance) and :class:`noc.JointCoupling` are evaluated here, by
:class:`KindRows`, from the frame placements, LOCAL_WORLD_ALIGNED frame Jacobians, velocities
and classical accelerations of the two frames.

Notation: c1, c2 the closure's frames (rotations R1, R2 and origins p1, p2 in {B});
d = R1^T (p2 - p1) the origin of c2 in c1; R = R1^T R2 the relative rotation;
w = R1^T (w2 - w1) the relative angular velocity in c1 (dR/dt = [w]x R). The kind's axis a is
fixed in c1; n1, n2 complete it to a right-handed orthonormal basis (n1, n2, a) of c1:
n1 = (a x e) / |a x e| with e the unit vector of c1 least aligned with a (x first, then y, z),
n2 = a x n1. An axis fixed in body 2 is the vector b in c2's coordinates that the closure
maps to a at the chain's reference pose, b = R_ref^T a (for universal, ``axis2`` is given in
c2's coordinates directly). Three primitives make every kind:

* a *translation row* t . d for a fixed t in c1 (the relative position along t);
* a *rotation row* n . (R b) for fixed n in c1 and b in c2 (zero while R b stays normal to n);
* the *distance row* L - |p2 - p1|.

Each is exact: the Jacobian row is its exact derivative (t^T (R1^T (J2 - J1)_v + [d]x R1^T
J1_w), (R b x n)^T R1^T (J2 - J1)_w, -u^T (J2 - J1)_v with u = (p2 - p1) / |p2 - p1|), so
Newton converges quadratically, and :meth:`KindRows.acceleration` is the exact second time
derivative (Phi ddq + gamma; at ddq = 0, the drift). The rotation rows are chosen so that on
the joint's manifold their Jacobian is the relative angular velocity about an axis:

=============  ==================================================  ==========================
kind           rows (local: c2 relative to c1, in c1)              named (on body 1)
=============  ==================================================  ==========================
revolute       d; -n2 . R b_a, n1 . R b_a                          force x y z, moment n1 n2
prismatic      n1 . d, n2 . d; a . R b_n2, n1 . R b_a, n2 . R b_n1  force n1 n2, moment n1 n2 a
cylindrical    n1 . d, n2 . d; -n2 . R b_a, n1 . R b_a              force n1 n2, moment n1 n2
universal      d; -a . R a2                                        force x y z, moment a x a2
planar         a . d; -n2 . R b_a, n1 . R b_a                       force a, moment n1 n2
distance       L - |p2 - p1|                                       force along p1 - p2
=============  ==================================================  ==========================

The public rows (:meth:`noc.ClosedChain.residual`, :func:`noc.Phi`, the drift, the closure
forces) of these kinds are the local rows negated (relative position of c1 with respect to c2,
in c1): their closure force is then the force (along t, components in c1) and moment that
closure exerts on body 1, the force applied at c2's origin, like a point's or a weld's
(which stay in {B}). The distance row is |p1 - p2| - L and its force acts on body 1 along
(p1 - p2) / |p1 - p2| (positive: the rod pushes the bodies apart).

The rotation rows vanish on the joint's manifold and at isolated rotations far from it (for a
revolute, R b_a = -a: the axis flipped), which a solution tracked from the reference pose does
not reach.

A joint coupling's row is q1 - offset1 - poly(q2 - offset2), the same in public; its Jacobian
row is e1 - poly'(x) e2 and its drift -poly''(x) dq2^2 (x = q2 - offset2); its force is the
generalized force on joint1 [N or N m].
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..errors import InvalidChain, UnknownName
from .closures import Closure, JointCoupling

__all__ = ["KindRows", "kind_rows", "normal_basis", "row_names"]

_LWA = pin.LOCAL_WORLD_ALIGNED


def normal_basis(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """n1, n2 (3,) with (n1, n2, a) a right-handed orthonormal basis (see the module notes)."""
    e = np.zeros(3)
    e[int(np.argmin(np.abs(a)))] = 1.0
    n1 = np.cross(a, e)
    n1 /= np.linalg.norm(n1)
    return n1, np.cross(a, n1)


def _cross_rows(v: np.ndarray, M: np.ndarray) -> np.ndarray:
    """[v]x M for v (3,) and M (3, k): v x each column of M."""
    return np.cross(v, M, axis=0)


class KindRows:
    """The rows of one closure of a new kind (or a joint coupling), in the local convention.

    Built by :func:`kind_rows`. Every method reads a ``pin.Data`` already computed at the q
    given (see each method) and returns the closure's local rows; the public rows are these
    times :attr:`sign` (-1 for a closure, +1 for a coupling).

    Attributes:
        rows: the closure's rows in phi and Phi (a slice).
        size: the number of rows.
        sign: public rows = sign * local rows.
    """

    def __init__(self, model: pin.Model, closure: Closure, rows: slice, frames: tuple[int, int],
                 q_reference: np.ndarray):
        self.rows, self.size, self.sign = rows, closure.size, -1.0
        f1, f2 = frames
        self.f1, self.f2 = f1, f2
        F1, F2 = model.frames[f1], model.frames[f2]
        self.j1, self.M1, self.j2, self.M2 = (F1.parentJoint, F1.placement, F2.parentJoint,
                                              F2.placement)
        kind = closure.kind
        data = model.createData()
        pin.framesForwardKinematics(model, data, q_reference)
        o1, o2 = data.oMf[f1], data.oMf[f2]
        R_ref = o1.rotation.T @ o2.rotation
        self.distance = kind == "distance"
        self.T = np.zeros((0, 3))  # translation rows t (k, 3) in c1
        self.N = np.zeros((0, 3))  # rotation rows: n (m, 3) in c1 ...
        self.B = np.zeros((0, 3))  # ... and b (m, 3) in c2
        if self.distance:
            gap = float(np.linalg.norm(o2.translation - o1.translation))
            self.length = gap if closure.length is None else closure.length
            if not self.length > 1e-9:
                raise InvalidChain(
                    f'the distance closure "{closure.frame1}" -- "{closure.frame2}" has length '
                    f"{self.length:.3g} m: a rod of zero length is a point closure; use "
                    'kind="point"')
            return
        a = np.asarray(closure.axis, dtype=float) if closure.axis is not None else None
        if kind == "universal":
            self.T = np.eye(3)
            self.N = -a[None, :]
            self.B = np.asarray(closure.axis2, dtype=float)[None, :]
            return
        n1, n2 = normal_basis(a)
        b_a = R_ref.T @ a
        about_normals_N = np.array([-n2, n1])
        about_normals_B = np.array([b_a, b_a])
        if kind == "revolute":
            self.T = np.eye(3)
            self.N, self.B = about_normals_N, about_normals_B
        elif kind == "cylindrical":
            self.T = np.array([n1, n2])
            self.N, self.B = about_normals_N, about_normals_B
        elif kind == "planar":
            self.T = a[None, :]
            self.N, self.B = about_normals_N, about_normals_B
        elif kind == "prismatic":
            self.T = np.array([n1, n2])
            # moment about n1: a . R b_n2; about n2: n1 . R b_a; about a: n2 . R b_n1
            self.N = np.array([a, n1, n2])
            self.B = np.array([R_ref.T @ n2, b_a, R_ref.T @ n1])
        else:  # pragma: no cover - the equations dispatch point and frame elsewhere
            raise InvalidChain(f"closure kind {kind!r} has no rows here")

    # ---------------------------------------------------------------- geometry of the pass

    def _placements(self, data: pin.Data) -> tuple[pin.SE3, pin.SE3]:
        return data.oMi[self.j1] * self.M1, data.oMi[self.j2] * self.M2

    def residual(self, data: pin.Data, q: np.ndarray) -> np.ndarray:
        """The local rows of phi, (size,) [m, 1]; ``data.oMi`` at q (any kinematics pass)."""
        o1, o2 = self._placements(data)
        dp = o2.translation - o1.translation
        if self.distance:
            return np.array([self.length - float(np.linalg.norm(dp))])
        R1 = o1.rotation
        R = R1.T @ o2.rotation
        d = R1.T @ dp
        return np.concatenate([self.T @ d, np.einsum("ij,ij->i", self.N, self.B @ R.T)])

    def jacobian(self, model: pin.Model, data: pin.Data, q: np.ndarray) -> np.ndarray:
        """The local rows of Phi, (size, nv); ``computeJointJacobians(q)`` done in ``data``."""
        J1 = pin.getFrameJacobian(model, data, self.j1, self.M1, _LWA)
        J2 = pin.getFrameJacobian(model, data, self.j2, self.M2, _LWA)
        o1, o2 = self._placements(data)
        dp = o2.translation - o1.translation
        if self.distance:
            u = dp / np.linalg.norm(dp)
            return -(u @ (J2[:3] - J1[:3]))[None, :]
        R1 = o1.rotation
        d = R1.T @ dp
        S = self.B @ (R1.T @ o2.rotation).T  # R b per rotation row, (m, 3)
        lin = R1.T @ (J2[:3] - J1[:3]) + _cross_rows(d, R1.T @ J1[3:])
        ang = R1.T @ (J2[3:] - J1[3:])
        return np.vstack([self.T @ lin, np.cross(S, self.N) @ ang])

    def acceleration(self, model: pin.Model, data: pin.Data, q: np.ndarray, dq: np.ndarray,
                     ddq: np.ndarray) -> np.ndarray:
        """The second time derivative of the local rows, Phi ddq + gamma, (size,).

        ``forwardKinematics(q, dq, ddq)`` done in ``data``; with ddq = 0 it is the drift.
        """
        o1, o2 = self._placements(data)
        v1 = pin.getFrameVelocity(model, data, self.j1, self.M1, _LWA)
        v2 = pin.getFrameVelocity(model, data, self.j2, self.M2, _LWA)
        a1 = pin.getFrameClassicalAcceleration(model, data, self.j1, self.M1, _LWA)
        a2 = pin.getFrameClassicalAcceleration(model, data, self.j2, self.M2, _LWA)
        dp = o2.translation - o1.translation
        dv = v2.linear - v1.linear
        da = a2.linear - a1.linear
        if self.distance:
            dist = float(np.linalg.norm(dp))
            u = dp / dist
            udv = float(u @ dv)
            return np.array([-(float(u @ da) + (float(dv @ dv) - udv * udv) / dist)])
        R1t = o1.rotation.T
        w1 = R1t @ v1.angular
        al1 = R1t @ a1.angular
        d = R1t @ dp
        dd = (R1t @ da - 2.0 * np.cross(w1, R1t @ dv) - np.cross(al1, d)
              + np.cross(w1, np.cross(w1, d)))
        w = R1t @ (v2.angular - v1.angular)
        dw = R1t @ (a2.angular - a1.angular) - np.cross(w1, w)
        S = self.B @ (R1t @ o2.rotation).T
        S_dd = np.cross(dw, S) + np.cross(w, np.cross(w, S))
        return np.concatenate([self.T @ dd, np.einsum("ij,ij->i", self.N, S_dd)])

    def jacobian_rate(self, model: pin.Model, data: pin.Data, q: np.ndarray,
                      dq: np.ndarray) -> np.ndarray:
        """The time derivative of the local rows of Phi along dq, (size, nv).

        ``computeJointJacobiansTimeVariation(q, dq)`` and ``updateFramePlacements`` done in
        ``data``.
        """
        J1 = pin.getFrameJacobian(model, data, self.j1, self.M1, _LWA)
        J2 = pin.getFrameJacobian(model, data, self.j2, self.M2, _LWA)
        dJ1 = pin.getFrameJacobianTimeVariation(model, data, self.f1, _LWA)
        dJ2 = pin.getFrameJacobianTimeVariation(model, data, self.f2, _LWA)
        o1, o2 = self._placements(data)
        dp = o2.translation - o1.translation
        dJv = J2[:3] - J1[:3]
        v = dJv @ dq  # relative velocity of the origins in {B}
        if self.distance:
            dist = float(np.linalg.norm(dp))
            u = dp / dist
            du = (v - u * float(u @ v)) / dist
            return -(du @ dJv + u @ (dJ2[:3] - dJ1[:3]))[None, :]
        R1t = o1.rotation.T
        w1 = R1t @ (J1[3:] @ dq)
        d = R1t @ dp
        d_dot = R1t @ v - np.cross(w1, d)
        A = R1t @ dJv
        Bw = R1t @ J1[3:]
        lin = (-_cross_rows(w1, A) + R1t @ (dJ2[:3] - dJ1[:3]) + _cross_rows(d_dot, Bw)
               + _cross_rows(d, -_cross_rows(w1, Bw) + R1t @ dJ1[3:]))
        C = R1t @ (J2[3:] - J1[3:])
        w = C @ dq
        S = self.B @ (R1t @ o2.rotation).T
        S_dot = np.cross(w, S)
        dC = -_cross_rows(w1, C) + R1t @ (dJ2[3:] - dJ1[3:])
        ang = np.cross(S_dot, self.N) @ C + np.cross(S, self.N) @ dC
        return np.vstack([self.T @ lin, ang])


class CouplingRows:
    """The one row of a :class:`noc.JointCoupling` (same attributes and methods as KindRows)."""

    def __init__(self, model: pin.Model, coupling: JointCoupling, rows: slice):
        self.rows, self.size, self.sign = rows, 1, 1.0
        self.c = np.asarray(coupling.polycoef, dtype=float)
        self.offset1, self.offset2 = coupling.offset1, coupling.offset2
        self.iq1, self.iv1 = self._index(model, coupling.joint1)
        self.iq2 = self.iv2 = None
        if coupling.joint2 is not None:
            self.iq2, self.iv2 = self._index(model, coupling.joint2)
        self.dc = np.polynomial.polynomial.polyder(self.c) if self.c.size > 1 else np.zeros(1)
        self.ddc = np.polynomial.polynomial.polyder(self.dc) if self.dc.size > 1 \
            else np.zeros(1)

    @staticmethod
    def _index(model: pin.Model, name: str) -> tuple[int, int]:
        if not model.existJointName(name):
            raise UnknownName(name, "joint", list(model.names)[1:])
        joint = model.joints[model.getJointId(name)]
        if joint.nq != 1 or joint.nv != 1:
            raise InvalidChain(f'coupled joint "{name}" has nq={joint.nq}, nv={joint.nv}: a '
                               "joint coupling ties one-dof joints (prismatic or bounded "
                               "revolute)")
        return joint.idx_q, joint.idx_v

    def _x(self, q: np.ndarray) -> float:
        return 0.0 if self.iq2 is None else float(q[self.iq2]) - self.offset2

    def residual(self, data: pin.Data, q: np.ndarray) -> np.ndarray:
        """The row q1 - offset1 - poly(q2 - offset2), (1,) [rad or m]."""
        poly = np.polynomial.polynomial.polyval(self._x(q), self.c)
        return np.array([float(q[self.iq1]) - self.offset1 - poly])

    def jacobian(self, model: pin.Model, data: pin.Data, q: np.ndarray) -> np.ndarray:
        """The row e1 - poly'(x) e2, (1, nv)."""
        out = np.zeros((1, model.nv))
        out[0, self.iv1] = 1.0
        if self.iv2 is not None:
            out[0, self.iv2] -= np.polynomial.polynomial.polyval(self._x(q), self.dc)
        return out

    def acceleration(self, model: pin.Model, data: pin.Data, q: np.ndarray, dq: np.ndarray,
                     ddq: np.ndarray) -> np.ndarray:
        """ddq1 - poly'(x) ddq2 - poly''(x) dq2^2, (1,)."""
        out = float(ddq[self.iv1])
        if self.iv2 is not None:
            x = self._x(q)
            out -= (np.polynomial.polynomial.polyval(x, self.dc) * float(ddq[self.iv2])
                    + np.polynomial.polynomial.polyval(x, self.ddc) * float(dq[self.iv2]) ** 2)
        return np.array([out])

    def jacobian_rate(self, model: pin.Model, data: pin.Data, q: np.ndarray,
                      dq: np.ndarray) -> np.ndarray:
        """-poly''(x) dq2 e2, (1, nv)."""
        out = np.zeros((1, model.nv))
        if self.iv2 is not None:
            out[0, self.iv2] = -(np.polynomial.polynomial.polyval(self._x(q), self.ddc)
                                 * float(dq[self.iv2]))
        return out


def kind_rows(model: pin.Model, closure: Closure | JointCoupling, rows: slice,
              frames: tuple[int, int], q_reference: np.ndarray) -> KindRows | CouplingRows:
    """The evaluator of a closure of a new kind or of a joint coupling."""
    if isinstance(closure, JointCoupling):
        return CouplingRows(model, closure, rows)
    return KindRows(model, closure, rows, frames, q_reference)


_NAMES = {
    "point": ["force x", "force y", "force z"],
    "frame": ["force x", "force y", "force z", "moment x", "moment y", "moment z"],
    "revolute": ["force x", "force y", "force z", "moment about n1", "moment about n2"],
    "prismatic": ["force along n1", "force along n2", "moment about n1", "moment about n2",
                  "moment about a"],
    "cylindrical": ["force along n1", "force along n2", "moment about n1", "moment about n2"],
    "universal": ["force x", "force y", "force z", "moment about a x a2"],
    "planar": ["force along a", "moment about n1", "moment about n2"],
    "distance": ["force along p1 - p2"],
    "coupling": ["coupling force"],
}


def row_names(closures: tuple[Closure | JointCoupling, ...]) -> list[str]:
    """A name for every closure row, "c<k> <component>" (k from 0; see the module notes)."""
    return [f"c{k} {name}" for k, c in enumerate(closures) for name in _NAMES[c.kind]]

