"""Poses of the 3-PSP: direct and inverse kinematics in closed form, and joint limits.

P is the generalized isogonic point of the triangle S_1 S_2 S_3 (see the package
docstring, :mod:`psp3_pin.kinematics`). This module holds the pose records, the rotation
helpers, the direct kinematics, the inverse kinematics from (z, theta, phi) and the
limit checks; :mod:`.position` and :mod:`.rates` build on it.
"""

from __future__ import annotations

import math

import numpy as np

from noc.validation import as_batch
from psp3_pin.errors import WorkspaceError
from psp3_pin.model import Psp3Params

from .batch import (
    arm_vectors,
    direct_frame,
    isogonic_excess,
    isogonic_point,
    opposite_arm_angles,
    planar_rails,
    task_pose,
    triangle,
)
from .records import (
    _CLOSURE_TOL,
    _EZ,
    LIMIT_TOL,
    MAX_POSITION,
    Pose,
    _check_magnitude,
    _make_pose,
    _out,
    _pose_arrays,
    _sample,
    _scalars,
)
from .rotation import _angles

__all__ = ["check_limits", "closure_residual", "direct_kinematics", "inverse_kinematics"]




# ------------------------------------------------------------------- isogonic point core


def _isogonic(pts: np.ndarray, beta: np.ndarray, label: str, single: bool,
              values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Generalized isogonic point of each triangle ``pts[k]`` (N, 3, 3).

    Returns the point (N, 3) and the unit normal (N, 3) of the triangle (vertices CCW about it).
    Raises WorkspaceError for a degenerate triangle or when the point does not exist.
    """
    cr, twice_area, side2, dots = triangle(pts)
    flat = ~(twice_area > 1e-12 * side2)
    if np.any(flat):
        k = int(np.argmax(flat))
        raise WorkspaceError(f"the triangle {label}_1 {label}_2 {label}_3 is degenerate "
                             "(its vertices are collinear)", _sample(k, single), values[k])
    diff = isogonic_excess(dots, twice_area, beta)
    bad = ~(diff > 1e-12)
    if np.any(bad):
        k = int(np.argmax(np.any(bad, axis=1)))
        i = int(np.argmax(bad[k]))
        angle = math.degrees(math.atan2(twice_area[k], dots[k, i]))
        j, m = [x + 1 for x in range(3) if x != i]
        raise WorkspaceError(
            f"the generalized isogonic (Fermat) point of the triangle {label}_1 {label}_2 "
            f"{label}_3 does not exist: triangle angle at {label}_{i + 1} is {angle:.4g} deg "
            f">= {math.degrees(beta[i]):.4g} deg, the angle between arms {j} and {m}",
            _sample(k, single), values[k])
    return isogonic_point(pts, diff), cr / twice_area[:, None]


def _residual(p: np.ndarray, r: np.ndarray, b: np.ndarray, s: np.ndarray,
              params: Psp3Params) -> np.ndarray:
    """|P + b_i R e_i - S_i| per sample and leg, shape (N, 3) [m]."""
    u = arm_vectors(params, r)
    return np.linalg.norm(p[:, None, :] + b[:, :, None] * u - s, axis=2)


def _check_residual(res: np.ndarray, single: bool, values: np.ndarray, what: str) -> None:
    bad = ~(np.max(res, axis=1) < _CLOSURE_TOL)
    if np.any(bad):
        k = int(np.argmax(bad))
        raise WorkspaceError(f"the closed-form {what} does not close the loops (residual "
                             f"{np.max(res[k]):.3g} m): the configuration is at the edge of the "
                             "workspace", _sample(k, single), values[k])


# ------------------------------------------------------------------------------ limits


def _check_limits(params: Psp3Params, pose: Pose) -> None:
    check_limits(params, pose)


def check_limits(params: Psp3Params, pose: Pose) -> None:
    """Check a pose (or a batch) against the joint limits of ``params``.

    The limits are ``a_limits`` on each a_i, ``b_limits`` on each b_i and
    ``|angle| <= angle_limit`` on theta, phi and lambda (the angles of every spherical joint).

    Args:
        params: the robot.
        pose: a single pose or a batch.

    Raises:
        WorkspaceError: naming the first offending sample (``None`` for a single pose) and the
            limit exceeded.
        ShapeError: ``pose`` is not a consistent :class:`Pose`.
    """
    arrs, single = _pose_arrays(pose)
    a, b, ang = arrs["a"], arrs["b"], arrs["angles"]
    (alo, ahi), (blo, bhi), lim = params.a_limits, params.b_limits, params.angle_limit
    bad_a = (a < alo - LIMIT_TOL) | (a > ahi + LIMIT_TOL)
    bad_b = (b < blo - LIMIT_TOL) | (b > bhi + LIMIT_TOL)
    bad_ang = np.abs(ang) > lim + LIMIT_TOL
    bad = np.any(bad_a, axis=1) | np.any(bad_b, axis=1) | np.any(bad_ang, axis=1)
    if not np.any(bad):
        return
    k = int(np.argmax(bad))
    where = _sample(k, single)
    if np.any(bad_a[k]):
        i = int(np.argmax(bad_a[k]))
        raise WorkspaceError(f"a{i + 1} = {a[k, i]:.6g} m is outside a_limits "
                             f"[{alo:g}, {ahi:g}] m", where, a[k])
    if np.any(bad_b[k]):
        i = int(np.argmax(bad_b[k]))
        raise WorkspaceError(f"b{i + 1} = {b[k, i]:.6g} m is outside b_limits "
                             f"[{blo:g}, {bhi:g}] m", where, b[k])
    i = int(np.argmax(bad_ang[k]))
    name = ("theta", "phi", "lambda")[i]
    raise WorkspaceError(f"|{name}| = {math.degrees(abs(ang[k, i])):.6g} deg exceeds "
                         f"angle_limit {math.degrees(lim):.6g} deg (spherical joints)",
                         where, ang[k])


def closure_residual(params: Psp3Params, pose: Pose) -> np.ndarray:
    """The loop-closure residual ``|P + b_i R e_i - S_i|`` of each leg, with S_i = V_i + a_i z.

    Args:
        params: the robot.
        pose: a single pose or a batch.

    Returns:
        shape (3,) or (N, 3) [m].

    Raises:
        ShapeError: ``pose`` is not a consistent :class:`Pose`.
    """
    arrs, single = _pose_arrays(pose)
    s = params.rail_points[None] + arrs["a"][:, :, None] * _EZ
    return _out(_residual(arrs["position"], arrs["rotation"], arrs["b"], s, params), single)


# -------------------------------------------------------------------- direct kinematics


def direct_kinematics(params: Psp3Params, a: object, *, check_limits: bool = True) -> Pose:
    """The pose of the robot for given actuated heights (closed form, unique).

    P is the generalized isogonic point of the triangle S_1 S_2 S_3: it lies in the triangle's
    plane and sees the side S_j S_k under beta_i, the angle between arms j and k. With A_i the
    interior angle at S_i, its barycentric weights are ``w_i = 1 / (cot A_i - cot beta_i)``;
    it exists iff ``A_i < beta_i`` for every i. Then ``b_i = |S_i - P|``, the plane normal is the
    platform's z axis, and ``R = [u_1, n x u_1, n] Rz(-alpha_1)`` with ``u_1 = (S_1 - P) / b_1``.

    Args:
        params: the robot.
        a: actuated heights, shape (3,) or (N, 3) [m].
        check_limits: also check the joint limits (:func:`check_limits`).

    Returns:
        the pose, unbatched for ``a`` of shape (3,).

    Raises:
        ShapeError: ``a`` is not (3,) or (N, 3), or has a NaN/inf (the error names the row).
        WorkspaceError: the isogonic point does not exist (a triangle angle is too large), the
            triangle is degenerate or flipped, the closure check fails, or (with
            ``check_limits``) a joint limit is exceeded; the error names the first bad sample.
    """
    a_b, single = as_batch(a, 3, "a")
    _check_magnitude(a_b, "a", MAX_POSITION, "m", single)
    s = params.rail_points[None] + a_b[:, :, None] * _EZ
    beta = opposite_arm_angles(params)
    p, n = _isogonic(s, beta, "S", single, a_b)
    flipped = ~(n[:, 2] > 0.0)
    if np.any(flipped):
        k = int(np.argmax(flipped))
        raise WorkspaceError("the platform would be flipped (the triangle S_1 S_2 S_3 is not "
                             "counter-clockwise seen from above)", _sample(k, single), a_b[k])
    b, r = direct_frame(params, s, p, n)
    angles = _angles(r)
    _check_residual(_residual(p, r, b, s, params), single, a_b, "direct kinematics")
    pose = _make_pose(a_b, p, r, angles, b, s, single)
    if check_limits:
        _check_limits(params, pose)
    return pose


# ------------------------------------------------------------------- inverse kinematics


def inverse_kinematics(params: Psp3Params, z: object, theta: object, phi: object, *,
                       check_limits: bool = True) -> Pose:
    """The pose for given independent coordinates (z, theta, phi) (closed form, unique).

    With ``Q2`` the upper-left 2x2 block of ``Rx(theta) Ry(phi)`` (det = cos theta cos phi), the
    horizontal part of the closure becomes ``p + b_i (cos(alpha_i + lambda),
    sin(alpha_i + lambda)) = W_i`` with ``W_i = Q2^-1 V_i,xy`` and ``p = Q2^-1 (x, y)``: p is the
    generalized isogonic point of the planar triangle W_1 W_2 W_3. It gives b_i, lambda and
    (x, y) = Q2 p; then ``a_i = z + b_i (R e_i)_z``. The parasitic x, y, lambda are kept.

    Args:
        params: the robot.
        z: height of the platform centre P, a scalar or shape (N,) [m].
        theta: rotation about x, a scalar or shape (N,) [rad].
        phi: rotation about the rotated y axis, a scalar or shape (N,) [rad].
            Scalars are broadcast against arrays.
        check_limits: also check the joint limits (:func:`check_limits`).

    Returns:
        the full pose (including x, y, lambda), unbatched if all inputs are scalars.

    Raises:
        ShapeError: an input is not a finite scalar or (N,) array (the error names the row), or
            the lengths differ.
        WorkspaceError: ``|theta|`` or ``|phi|`` >= pi/2, the isogonic point does not exist, the
            closure check fails, or (with ``check_limits``) a joint limit is exceeded; the error
            names the first bad sample.
    """
    (zz, th, ph), single = _scalars({"z": z, "theta": theta, "phi": phi})
    values = np.stack([zz, th, ph], axis=1)
    _check_magnitude(values, "z, theta, phi", MAX_POSITION, "m or rad", single)
    steep = ~((np.abs(th) < 0.5 * math.pi) & (np.abs(ph) < 0.5 * math.pi))
    if np.any(steep):
        k = int(np.argmax(steep))
        raise WorkspaceError("|theta| and |phi| must be below 90 deg (gimbal singularity)",
                             _sample(k, single), values[k])
    q2, w = planar_rails(params, th, ph)
    p, _ = _isogonic(w, opposite_arm_angles(params), "W", single, values)
    pos, r, angles, b, _, a, s = task_pose(params, zz, th, ph, q2, w, p)
    _check_residual(_residual(pos, r, b, s, params), single, values, "inverse kinematics")
    pose = _make_pose(a, pos, r, angles, b, s, single)
    if check_limits:
        _check_limits(params, pose)
    return pose
