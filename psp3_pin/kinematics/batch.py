"""The closed forms of the pose on batches of N samples, without checks: the shared arithmetic.

The direct kinematics (P the generalized isogonic point of S_1 S_2 S_3, then b and R) and the
inverse kinematics from (z, theta, phi) (P from the planar triangle W_1 W_2 W_3) as plain
functions of arrays. :mod:`.pose` checks their inputs and raises on the first bad sample; the
workspace maps (:mod:`psp3_pin.workspace`) keep a mask of the solvable samples instead. Every
array has a leading batch axis of N samples; lengths in m, angles in rad, in {B}.
"""

from __future__ import annotations

import math

import numpy as np

from psp3_pin.model import Psp3Params

from .records import _CLOSURE_TOL, _EZ
from .rotation import _angles, _rotation

__all__ = ["arm_vectors", "closes", "direct_frame", "isogonic_excess", "isogonic_point",
           "opposite_arm_angles", "planar_rails", "rotation_angles", "task_pose", "triangle"]


def opposite_arm_angles(params: Psp3Params) -> np.ndarray:
    """beta_i: the CCW angle between the two arms other than i, shape (3,) [rad]."""
    al = np.asarray(params.arm_angles)
    return np.mod(np.array([al[2] - al[1], al[0] - al[2], al[1] - al[0]]), 2.0 * math.pi)


def arm_vectors(params: Psp3Params, r: np.ndarray) -> np.ndarray:
    """u_i = R e_i, shape (N, 3, 3) with u[:, i] the arm i in {B}, for R (N, 3, 3)."""
    return np.einsum("nkj,ij->nik", r, params.arm_directions)


def triangle(pts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The triangles ``pts[k]`` (N, 3, 3): what their isogonic points need.

    Returns:
        the normal (p2 - p1) x (p3 - p1) (N, 3), twice the area (N,), the longest side
        squared (N,), and the dot products of the sides at the three vertices (N, 3) (the
        cotangent of the interior angle A_i is ``dots[:, i]`` / twice the area).
    """
    d12 = pts[:, 1] - pts[:, 0]
    d13 = pts[:, 2] - pts[:, 0]
    d23 = pts[:, 2] - pts[:, 1]
    cr = np.cross(d12, d13)
    twice_area = np.linalg.norm(cr, axis=1)
    side2 = np.max(np.stack([np.sum(d * d, axis=1) for d in (d12, d13, d23)]), axis=0)
    dots = np.stack([np.sum(d12 * d13, axis=1), -np.sum(d12 * d23, axis=1),
                     np.sum(d13 * d23, axis=1)], axis=1)
    return cr, twice_area, side2, dots


def isogonic_excess(dots: np.ndarray, twice_area: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """The excess cot A_i - cot beta_i, (N, 3): the isogonic point exists iff all are positive."""
    return dots / twice_area[:, None] - np.cos(beta) / np.sin(beta)


def isogonic_point(pts: np.ndarray, excess: np.ndarray) -> np.ndarray:
    """The generalized isogonic point (N, 3): barycentric weights 1 / excess (all positive)."""
    w = 1.0 / excess
    return np.einsum("ni,nij->nj", w, pts) / np.sum(w, axis=1)[:, None]


def direct_frame(params: Psp3Params, s: np.ndarray, p: np.ndarray, normal: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
    """The b (N, 3) and R (N, 3, 3) of the direct kinematics, ``R = [u_1, n x u_1, n] Rz(-a_1)``.

    Args:
        params: the robot.
        s: the spherical-joint centres S_i, (N, 3, 3).
        p: the platform centre P, (N, 3).
        normal: the unit normal n of the triangle S_1 S_2 S_3, (N, 3).
    """
    b = np.linalg.norm(s - p[:, None, :], axis=2)
    u1 = (s[:, 0] - p) / b[:, :1]
    frame = np.stack([u1, np.cross(normal, u1), normal], axis=2)
    al1 = params.arm_angles[0]
    rz = np.array([[math.cos(al1), math.sin(al1), 0.0],
                   [-math.sin(al1), math.cos(al1), 0.0],
                   [0.0, 0.0, 1.0]])
    return b, frame @ rz


def planar_rails(params: Psp3Params, th: np.ndarray, ph: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Q2 (N, 2, 2), the upper-left block of Rx(theta) Ry(phi), and W_i = Q2^-1 V_i,xy.

    Returns:
        Q2 and the planar triangles W (N, 3, 3) (z = 0), for |theta|, |phi| < pi/2.
    """
    ct, st, cp, sp = np.cos(th), np.sin(th), np.cos(ph), np.sin(ph)
    n = th.shape[0]
    q2 = np.zeros((n, 2, 2))
    q2[:, 0, 0], q2[:, 1, 0], q2[:, 1, 1] = cp, st * sp, ct
    q2inv = np.zeros((n, 2, 2))
    q2inv[:, 0, 0], q2inv[:, 1, 0], q2inv[:, 1, 1] = 1.0 / cp, -st * sp / (ct * cp), 1.0 / ct
    w = np.zeros((n, 3, 3))
    w[:, :, :2] = np.einsum("nij,kj->nki", q2inv, params.rail_points[:, :2])
    return q2, w


def task_pose(params: Psp3Params, zz: np.ndarray, th: np.ndarray, ph: np.ndarray,
              q2: np.ndarray, w: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, ...]:
    """The pose of the inverse kinematics from the isogonic point p (N, 3) of the W_i.

    Args:
        params: the robot.
        zz, th, ph: the task coordinates z, theta, phi, each (N,) [m, rad, rad].
        q2, w: as :func:`planar_rails` gives them.
        p: the isogonic point of the triangles W.

    Returns:
        position P (N, 3), R (N, 3, 3), angles (theta, phi, lambda) (N, 3), b (N, 3),
        arms u_i = R e_i (N, 3, 3), a (N, 3) and the centres S_i (N, 3, 3).
    """
    rel = w[:, 0, :2] - p[:, :2]
    lam = np.arctan2(rel[:, 1], rel[:, 0]) - params.arm_angles[0]
    lam = np.arctan2(np.sin(lam), np.cos(lam))
    b = np.linalg.norm(w[:, :, :2] - p[:, None, :2], axis=2)
    xy = np.einsum("nij,nj->ni", q2, p[:, :2])
    pos = np.concatenate([xy, zz[:, None]], axis=1)
    r = _rotation(th, ph, lam)
    u = arm_vectors(params, r)
    a = zz[:, None] + b * u[:, :, 2]
    s = params.rail_points[None] + a[:, :, None] * _EZ
    return pos, r, np.stack([th, ph, lam], axis=1), b, u, a, s


def rotation_angles(r: np.ndarray) -> np.ndarray:
    """(theta, phi, lambda) (N, 3) of R (N, 3, 3) [rad] (:func:`.angles_from_rotation` checks)."""
    return _angles(r)


def closes(p: np.ndarray, u: np.ndarray, b: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Which samples close their loops, (N,): every ``|P + b_i u_i - S_i|`` below 1e-9 m.

    Args:
        p: P (N, 3); u: the arms u_i = R e_i (N, 3, 3); b: (N, 3); s: the S_i (N, 3, 3).
    """
    res = np.linalg.norm(p[:, None, :] + b[:, :, None] * u - s, axis=2)
    return np.max(res, axis=1) < _CLOSURE_TOL
