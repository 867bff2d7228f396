"""The partial derivatives of the closure kinds' rows, for :mod:`noc.dynamics.derivatives`.

For the rows of :mod:`noc.model.kinds` (revolute ... distance, and joint couplings), in their
local convention, this gives what the derivatives' kernel needs of every closure row: the
Jacobian Phi, V_q = d(Phi v)/dq at v = dq, and the partials E_q, E_v of the rows' second time
derivative E(q, dq, ddq) = Phi ddq + gamma, all (rows, nv), and the stiffness term
L^T G (G's column i = Phi_dot(q, L e_i)^T lambda).

The rows are written in {B} (they equal the local ones: t . R1^T (p2 - p1) = t_w . (p2 - p1)
with t_w = R1 t fixed in body 1, n . R1^T R2 b = n_w . s_w with s_w = R2 b fixed in body 2),
and differentiated exactly by the chain rule from Pinocchio's frame velocity and acceleration
derivatives (``getFrameAccelerationDerivatives`` in LOCAL, after
``computeForwardKinematicsDerivatives(q, dq, ddq)``, rotated to {B}; see :class:`_Frame` for
why not WORLD or LOCAL_WORLD_ALIGNED): with omega, v_o the frame's angular
velocity and origin velocity, alpha its angular acceleration and a_c = a_s + omega x v_o the
origin's classical acceleration, a body-fixed world vector x_w moves as d x_w = -[x_w]x J_w dq.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .kinds import CouplingRows, KindRows

__all__ = ["kind_partials", "kind_stiffness", "world_partials"]

_LWA = pin.LOCAL_WORLD_ALIGNED


def _x(v: np.ndarray, M: np.ndarray) -> np.ndarray:
    """The cross product of v (3,) with each column of M (3, k)."""
    return np.cross(v, M, axis=0)


class _Frame:
    """One closure frame's kinematics and their partials in q and in v, each (3, nv)."""

    def __init__(self, model: pin.Model, data: pin.Data, f: int, placement: pin.SE3):
        # LOCAL partials (copies: the next call reuses the buffers), rotated to {B}: for a
        # local vector x_l, d (R x_l) = R d x_l - [R x_l]x J_w dq (Pinocchio 4.1's WORLD
        # q-partials of the acceleration are wrong on a spherical joint below the root, and
        # its LOCAL_WORLD_ALIGNED linear q-partials are not the origin's: both measured)
        v_dq, a_dq, a_dv, _ = (np.array(x) for x in
                               pin.getFrameAccelerationDerivatives(model, data, f, pin.LOCAL))
        J = pin.getFrameJacobian(model, data, f, _LWA)
        V = pin.getFrameVelocity(model, data, f, _LWA)
        A = pin.getFrameAcceleration(model, data, f, _LWA)
        R = placement.rotation
        self.p, self.R = placement.translation, R
        self.w, self.vo, self.al = V.angular, V.linear, A.angular
        self.ac = A.linear + np.cross(V.angular, V.linear)
        self.Jv, self.Jw = np.asarray(J[:3]), np.asarray(J[3:])

        def world(local: np.ndarray, x_w: np.ndarray) -> np.ndarray:
            return R @ local - _x(x_w, self.Jw)

        w_q, vo_q = world(v_dq[3:], self.w), world(v_dq[:3], self.vo)
        al_q, as_q = world(a_dq[3:], self.al), world(a_dq[:3], A.linear)
        al_v, as_v = R @ a_dv[3:], R @ a_dv[:3]
        self.d = {"q": (self.Jv, w_q, vo_q, al_q,
                        as_q - _x(self.vo, w_q) + _x(self.w, vo_q)),
                  "v": (np.zeros_like(self.Jv), self.Jw, self.Jv, al_v,
                        as_v - _x(self.vo, self.Jw) + _x(self.w, self.Jv))}

    def fixed(self, x_w: np.ndarray, by: str) -> np.ndarray:
        """The partial of a body-fixed world vector x_w (3,)."""
        return -_x(x_w, self.Jw) if by == "q" else np.zeros_like(self.Jw)


def _translation(t_w, f1, f2, by):
    """[partial of Phi v, partial of E] of a translation row t_w . (p2 - p1), (2, nv)."""
    dp, dv, dac = f2.p - f1.p, f2.vo - f1.vo, f2.ac - f1.ac
    P1, W1, _, Al1, _ = f1.d[by]
    P2, _, Vo2, _, Ac2 = f2.d[by]
    dP, dVo, dAc = P2 - P1, Vo2 - f1.d[by][2], Ac2 - f1.d[by][4]
    T = f1.fixed(t_w, by)
    w, al = f1.w, f1.al
    Vx = (np.cross(t_w, dp) @ W1 + w @ (-_x(dp, T) + _x(t_w, dP)) + dv @ T + t_w @ dVo)
    a, b, c, d = w @ t_w, w @ dp, w @ w, t_w @ dp
    E = (dac @ T + t_w @ dAc
         + 2.0 * (np.cross(t_w, dv) @ W1 + w @ (-_x(dv, T) + _x(t_w, dVo)))
         + np.cross(t_w, dp) @ Al1 + al @ (-_x(dp, T) + _x(t_w, dP))
         + b * (t_w @ W1 + w @ T) + a * (dp @ W1 + w @ dP) - d * (2.0 * w @ W1)
         - c * (dp @ T + t_w @ dP))
    return np.array([Vx, E])


def _rotation(n_w, s_w, f1, f2, by):
    """[partial of Phi v, partial of E] of a rotation row n_w . s_w, (2, nv)."""
    W1, Al1 = f1.d[by][1], f1.d[by][3]
    W2, Al2 = f2.d[by][1], f2.d[by][3]
    N, S = f1.fixed(n_w, by), f2.fixed(s_w, by)
    m = np.cross(s_w, n_w)
    dM = -_x(n_w, S) + _x(s_w, N)
    dw, dal = f2.w - f1.w, f2.al - f1.al
    dW, dAl = W2 - W1, Al2 - Al1
    Vx = m @ dW + dw @ dM
    u, z = np.cross(f2.w, s_w), np.cross(f1.w, n_w)
    dU = -_x(s_w, W2) + _x(f2.w, S)
    dZ = -_x(n_w, W1) + _x(f1.w, N)
    E = (m @ dAl + dal @ dM + np.cross(u, n_w) @ dW + dw @ (-_x(n_w, dU) + _x(u, N))
         + np.cross(s_w, z) @ dW + dw @ (-_x(z, S) + _x(s_w, dZ)))
    return np.array([Vx, E])


def _distance(f1, f2, by):
    """[partial of Phi v, partial of E] of the distance row L - |p2 - p1|, (2, nv)."""
    dp, dv, dac = f2.p - f1.p, f2.vo - f1.vo, f2.ac - f1.ac
    dP = f2.d[by][0] - f1.d[by][0]
    dVo = f2.d[by][2] - f1.d[by][2]
    dAc = f2.d[by][4] - f1.d[by][4]
    rho = float(np.linalg.norm(dp))
    u = dp / rho
    U = (dP - np.outer(u, u @ dP)) / rho
    Vx = -(dv @ U + u @ dVo)
    uv = float(u @ dv)
    k = float(dv @ dv) - uv * uv
    E = -(dac @ U + u @ dAc + (2.0 * dv @ dVo - 2.0 * uv * (dv @ U + u @ dVo)) / rho
          - k / rho ** 2 * (u @ dP))
    return np.array([Vx, E])


def _closure(ev: KindRows, model: pin.Model, data: pin.Data, q: np.ndarray) -> np.ndarray:
    o1, o2 = ev._placements(data)
    f1, f2 = _Frame(model, data, ev.f1, o1), _Frame(model, data, ev.f2, o2)
    out = np.empty((4, ev.size, model.nv))
    out[3] = ev.jacobian(model, data, q)
    for by in ("q", "v"):
        rows = []
        if ev.distance:
            rows.append(_distance(f1, f2, by))
        for t in ev.T:
            rows.append(_translation(o1.rotation @ t, f1, f2, by))
        for n, b in zip(ev.N, ev.B, strict=True):
            rows.append(_rotation(o1.rotation @ n, o2.rotation @ b, f1, f2, by))
        R = np.array(rows)  # (size, 2, nv): [partial of Phi v, partial of E]
        if by == "q":
            out[0], out[1] = R[:, 0], R[:, 1]
        else:
            out[2] = R[:, 1]
    return out


def _coupling(ev: CouplingRows, model: pin.Model, q: np.ndarray, dq: np.ndarray,
              ddq: np.ndarray) -> np.ndarray:
    out = np.zeros((4, 1, model.nv))
    out[3] = ev.jacobian(model, None, q)
    if ev.iv2 is not None:
        x = ev._x(q)
        P = np.polynomial.polynomial
        d2 = P.polyval(x, ev.ddc)
        d3 = P.polyval(x, P.polyder(ev.ddc)) if ev.ddc.size > 1 else 0.0
        v2, a2 = float(dq[ev.iv2]), float(ddq[ev.iv2])
        out[0, 0, ev.iv2] = -d2 * v2
        out[1, 0, ev.iv2] = -d2 * a2 - d3 * v2 * v2
        out[2, 0, ev.iv2] = -2.0 * d2 * v2
    return out


def kind_partials(chain: object, data: pin.Data, q: np.ndarray, dq: np.ndarray,
                  ddq: np.ndarray) -> np.ndarray:
    """[V_q, E_q, E_v, Phi] of the kinds' and couplings' local rows, (4, rows, nv).

    After ``computeForwardKinematicsDerivatives(q, dq, ddq)`` in ``data``; the rows in the
    order of ``chain._kind_rows``.
    """
    model = chain.model  # type: ignore[attr-defined]
    parts = [(_coupling(ev, model, q, dq, ddq) if isinstance(ev, CouplingRows)
              else _closure(ev, model, data, q)) for ev in chain._kind_rows]  # type: ignore
    return np.concatenate(parts, axis=1)


def kind_stiffness(chain: object, data: pin.Data, q: np.ndarray, L: np.ndarray,
                   lam: np.ndarray) -> np.ndarray:
    """L^T G (na, na) of the kinds' rows, G's column i = Phi_dot(q, L e_i)^T lambda.

    ``lam`` holds the kinds' local rows (in the order of ``chain._kind_rows``); one
    ``computeJointJacobiansTimeVariation`` per actuated direction (it changes ``data``).
    """
    model = chain.model  # type: ignore[attr-defined]
    G = np.empty((model.nv, L.shape[1]))
    for i, u in enumerate(L.T):
        pin.computeJointJacobiansTimeVariation(model, data, q, u)
        pin.updateFramePlacements(model, data)
        rows = [ev.jacobian_rate(model, data, q, u)
                for ev in chain._kind_rows]  # type: ignore[attr-defined]
        G[:, i] = np.vstack(rows).T @ lam
    return L.T @ G


def world_partials(model: pin.Model, data: pin.Data, f: int
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``getFrameAccelerationDerivatives(model, data, f, WORLD)``, from the LOCAL partials.

    (v_dq, a_dq, a_dv, J), each (6, nv), of the frame's spatial velocity and acceleration
    in WORLD: X dV_local - ad(V_world) J_world for the q-partials (X the frame's action).
    Pinocchio 4.1's own WORLD a_dq is wrong in the columns of a spherical joint below the
    root (measured against central differences); its LOCAL partials are right.
    """
    v_dq, a_dq, a_dv, J = (np.array(x) for x in
                           pin.getFrameAccelerationDerivatives(model, data, f, pin.LOCAL))
    X = data.oMi[model.frames[f].parentJoint] * model.frames[f].placement
    Xa = X.toActionMatrix()
    Jw = Xa @ J
    V, A = X.act(pin.getFrameVelocity(model, data, f, pin.LOCAL)), \
        X.act(pin.getFrameAcceleration(model, data, f, pin.LOCAL))

    # M x (each column of Jw), the motion cross product: M.action is its 6x6 matrix
    return Xa @ v_dq - V.action @ Jw, Xa @ a_dq - A.action @ Jw, Xa @ a_dv, Jw
