"""Poses of the 3-PSP: direct and inverse kinematics in closed form, and joint limits.

P is the generalized isogonic point of the triangle S_1 S_2 S_3 (see the package
docstring, :mod:`psp3_pin.kinematics`). This module holds the pose records, the rotation
helpers, the direct kinematics, the inverse kinematics from (z, theta, phi) and the
limit checks; :mod:`.position` and :mod:`.rates` build on it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from noc.validation import as_batch, as_float_array
from psp3_pin.errors import ShapeError, WorkspaceError
from psp3_pin.model import Psp3Params

#: Largest condition number of the 9x9 rate systems accepted before SingularConfiguration.
CONDITION_THRESHOLD = 1e10

__all__ = [
    "CONDITION_THRESHOLD",
    "Pose",
    "PoseRates",
    "angles_from_rotation",
    "angular_velocity_matrix",
    "check_limits",
    "closure_residual",
    "direct_kinematics",
    "inverse_kinematics",
    "rotation",
]


_CLOSURE_TOL = 1e-9  # [m] largest closure residual accepted by the closed forms
_POSITION_IK_TOL = 1e-10  # [m] closure / position residual accepted by the position IK
_LIMIT_TOL = 1e-12  # slack on the joint limits against round-off [m] / [rad]
_EZ = np.array([0.0, 0.0, 1.0])


# ------------------------------------------------------------------------------ data classes


@dataclass(frozen=True, eq=False)
class Pose:
    """A complete configuration of the 3-PSP: actuated, platform and passive coordinates.

    Every array has a leading batch axis ``...`` (absent for a single pose).

    Attributes:
        a: actuated heights a_i of the spherical-joint centres, shape (..., 3) [m].
        position: platform centre P in {B}, shape (..., 3) [m].
        rotation: platform orientation R = Rx(theta) Ry(phi) Rz(lambda), {T} to {B},
            shape (..., 3, 3).
        angles: (theta, phi, lambda), shape (..., 3) [rad]. They are also the three angles of
            every spherical joint (each collar has the platform's orientation).
        b: passive prismatic coordinates b_i = |S_i - P|, shape (..., 3) [m].
        spheres: spherical-joint centres, ``spheres[..., i, :] = S_i``, in {B},
            shape (..., 3, 3) [m].
    """

    a: np.ndarray
    position: np.ndarray
    rotation: np.ndarray
    angles: np.ndarray
    b: np.ndarray
    spheres: np.ndarray

    @property
    def batched(self) -> bool:
        """Whether this is a batch of poses (leading axis) rather than a single pose."""
        return np.ndim(self.a) == 2

    @property
    def z(self) -> float | np.ndarray:
        """Height of the platform centre P, shape (...) [m]."""
        return self.position[..., 2]

    @property
    def tilt(self) -> np.ndarray:
        """The two independent angles (theta, phi), shape (..., 2) [rad]."""
        return self.angles[..., :2]

    @property
    def parasitic(self) -> np.ndarray:
        """The parasitic motion (x, y, lambda), shape (..., 3) [m, m, rad]."""
        return np.concatenate([self.position[..., :2], self.angles[..., 2:]], axis=-1)


@dataclass(frozen=True, eq=False)
class PoseRates:
    """First and second time derivatives of a :class:`Pose`.

    Every array has shape (..., 3), with the batch axis of the pose.

    Attributes:
        da: actuated velocities [m/s].
        velocity: dP/dt in {B} [m/s].
        angular_velocity: platform angular velocity omega in {B} [rad/s].
        angle_rates: (dtheta, dphi, dlambda) [rad/s]; ``omega = E(theta, phi) angle_rates``.
        db: passive prismatic velocities [m/s].
        dda: actuated accelerations [m/s^2].
        acceleration: d^2P/dt^2 in {B} [m/s^2].
        angular_acceleration: d omega/dt in {B} [rad/s^2].
        angle_accelerations: second derivatives of (theta, phi, lambda) [rad/s^2].
        ddb: passive prismatic accelerations [m/s^2].
    """

    da: np.ndarray
    velocity: np.ndarray
    angular_velocity: np.ndarray
    angle_rates: np.ndarray
    db: np.ndarray
    dda: np.ndarray
    acceleration: np.ndarray
    angular_acceleration: np.ndarray
    angle_accelerations: np.ndarray
    ddb: np.ndarray

    @property
    def batched(self) -> bool:
        """Whether these are the rates of a batch of poses."""
        return np.ndim(self.da) == 2


# ------------------------------------------------------------------------- input helpers


def _scalars(values: dict[str, object]) -> tuple[list[np.ndarray], bool]:
    """Validate scalars or 1-D arrays of one length N; return them as (N,) and ``single``."""
    arrays = []
    for name, value in values.items():
        arr = as_float_array(value, name)
        expected = "a scalar or an array of shape (N,)"
        if arr.ndim > 1 or (arr.ndim == 1 and arr.shape[0] == 0):
            raise ShapeError(name, f"{expected} (non-empty)", arr.shape)
        if not np.all(np.isfinite(arr)):
            row = int(np.argwhere(~np.isfinite(arr))[0][0]) if arr.ndim == 1 else None
            raise ShapeError(name, f"{expected} with finite entries", "NaN or inf", row=row)
        arrays.append(arr)
    sizes = {arr.shape[0] for arr in arrays if arr.ndim == 1}
    if len(sizes) > 1:
        got = ", ".join(f"{n}: {a.shape}" for n, a in zip(values, arrays, strict=True))
        raise ShapeError(" and ".join(values), "scalars or arrays of one length N", got)
    single = not sizes
    n = sizes.pop() if sizes else 1
    return [np.broadcast_to(arr, (n,)).astype(float) for arr in arrays], single


def _out(arr: np.ndarray, single: bool) -> np.ndarray:
    return arr[0] if single else arr


def _sample(k: int, single: bool) -> int | None:
    return None if single else int(k)


#: Magnitudes beyond any physical 3-PSP, refused before they can overflow [m, m/s, m/s^2].
MAX_POSITION, MAX_VELOCITY, MAX_ACCELERATION = 1e3, 1e4, 1e7


def _check_magnitude(arr: np.ndarray, name: str, limit: float, unit: str, single: bool
                     ) -> None:
    """Refuse absurd magnitudes (they would overflow to inf or NaN further on)."""
    big = np.abs(arr) > limit
    if np.any(big):
        k = int(np.argwhere(big)[0][0]) if arr.ndim > 1 else 0
        raise WorkspaceError(f"|{name}| must be at most {limit:g} {unit}; got "
                             f"{float(np.max(np.abs(arr))):.3g}", _sample(k, single), arr[k]
                             if arr.ndim > 1 else arr)


def _pose_arrays(pose: object) -> tuple[dict[str, np.ndarray], bool]:
    """The arrays of a Pose as batches (N, ...), and whether it is a single pose."""
    if not isinstance(pose, Pose):
        raise ShapeError("pose", "a psp3_pin.kinematics.Pose", type(pose).__name__)
    a, single = as_batch(pose.a, 3, "pose.a")
    n = a.shape[0]
    shapes = {"position": (3,), "rotation": (3, 3), "angles": (3,), "b": (3,), "spheres": (3, 3)}
    out = {"a": a}
    for name, shape in shapes.items():
        arr = as_float_array(getattr(pose, name), f"pose.{name}")
        want = shape if single else (n, *shape)
        if arr.shape != want:
            raise ShapeError(f"pose.{name}", f"of shape {want} (like pose.a)", arr.shape)
        if not np.all(np.isfinite(arr)):
            raise ShapeError(f"pose.{name}", "finite", "NaN or inf")
        out[name] = arr.reshape(n, *shape)
    return out, single


def _frozen(arr: np.ndarray) -> np.ndarray:
    arr = np.ascontiguousarray(arr, dtype=float)
    arr.setflags(write=False)
    return arr


def _make_pose(a: np.ndarray, p: np.ndarray, r: np.ndarray, angles: np.ndarray, b: np.ndarray,
               s: np.ndarray, single: bool) -> Pose:
    return Pose(*(_frozen(_out(x, single)) for x in (a, p, r, angles, b, s)))


# ---------------------------------------------------------------------------- rotations


def _rotation(theta: np.ndarray, phi: np.ndarray, lam: np.ndarray) -> np.ndarray:
    ct, st, cp, sp = np.cos(theta), np.sin(theta), np.cos(phi), np.sin(phi)
    cl, sl = np.cos(lam), np.sin(lam)
    r = np.empty((*np.shape(theta), 3, 3))
    r[..., 0, 0] = cp * cl
    r[..., 0, 1] = -cp * sl
    r[..., 0, 2] = sp
    r[..., 1, 0] = ct * sl + st * sp * cl
    r[..., 1, 1] = ct * cl - st * sp * sl
    r[..., 1, 2] = -st * cp
    r[..., 2, 0] = st * sl - ct * sp * cl
    r[..., 2, 1] = st * cl + ct * sp * sl
    r[..., 2, 2] = ct * cp
    return r


def _angles(r: np.ndarray) -> np.ndarray:
    phi = np.arcsin(np.clip(r[..., 0, 2], -1.0, 1.0))
    theta = np.arctan2(-r[..., 1, 2], r[..., 2, 2])
    lam = np.arctan2(-r[..., 0, 1], r[..., 0, 0])
    return np.stack([theta, phi, lam], axis=-1)


def _e_matrix(theta: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """E(theta, phi) with omega = E (dtheta, dphi, dlambda), shape (N, 3, 3)."""
    ct, st, cp, sp = np.cos(theta), np.sin(theta), np.cos(phi), np.sin(phi)
    e = np.zeros((*np.shape(theta), 3, 3))
    e[..., 0, 0] = 1.0
    e[..., 1, 1] = ct
    e[..., 2, 1] = st
    e[..., 0, 2] = sp
    e[..., 1, 2] = -st * cp
    e[..., 2, 2] = ct * cp
    return e


def _e_dot(theta: np.ndarray, phi: np.ndarray, dtheta: np.ndarray, dphi: np.ndarray
           ) -> np.ndarray:
    """dE/dt for the angle rates (dtheta, dphi), shape (N, 3, 3)."""
    ct, st, cp, sp = np.cos(theta), np.sin(theta), np.cos(phi), np.sin(phi)
    de = np.zeros((*np.shape(theta), 3, 3))
    de[..., 1, 1] = -st * dtheta
    de[..., 2, 1] = ct * dtheta
    de[..., 0, 2] = cp * dphi
    de[..., 1, 2] = -ct * cp * dtheta + st * sp * dphi
    de[..., 2, 2] = -st * cp * dtheta - ct * sp * dphi
    return de


def rotation(theta: object, phi: object, lam: object) -> np.ndarray:
    """The platform orientation R = Rx(theta) Ry(phi) Rz(lambda).

    Args:
        theta: rotation about x of {B}, a scalar or shape (N,) [rad].
        phi: rotation about the rotated y axis, a scalar or shape (N,) [rad].
        lam: rotation about the rotated z axis, a scalar or shape (N,) [rad].

    Returns:
        R, mapping {T} to {B}, shape (3, 3) for scalars or (N, 3, 3).

    Raises:
        ShapeError: an argument is not a finite scalar or (N,) array, or the lengths differ.
    """
    (t, p, lam_), single = _scalars({"theta": theta, "phi": phi, "lam": lam})
    return _out(_rotation(t, p, lam_), single)


def angles_from_rotation(r: object) -> np.ndarray:
    """The angles (theta, phi, lambda) of R = Rx(theta) Ry(phi) Rz(lambda), |phi| <= pi/2.

    Args:
        r: rotation matrix (or matrices), shape (3, 3) or (N, 3, 3).

    Returns:
        (theta, phi, lambda), shape (3,) or (N, 3) [rad].

    Raises:
        ShapeError: ``r`` does not have shape (3, 3) or (N, 3, 3), or is not finite.
    """
    arr = as_float_array(r, "r")
    if arr.shape[-2:] != (3, 3) or arr.ndim not in (2, 3) or arr.size == 0:
        raise ShapeError("r", "of shape (3, 3) or (N, 3, 3)", arr.shape)
    if not np.all(np.isfinite(arr)):
        row = int(np.argwhere(~np.isfinite(arr))[0][0]) if arr.ndim == 3 else None
        raise ShapeError("r", "finite", "NaN or inf", row=row)
    return _angles(arr)


def angular_velocity_matrix(theta: object, phi: object) -> np.ndarray:
    """E(theta, phi), the map omega = E (dtheta, dphi, dlambda) of the angle rates.

    Its columns are x, Rx(theta) y and Rx(theta) Ry(phi) z of {B}; det E = cos(phi).

    Args:
        theta: a scalar or shape (N,) [rad].
        phi: a scalar or shape (N,) [rad].

    Returns:
        E, shape (3, 3) or (N, 3, 3) (omega in {B}).

    Raises:
        ShapeError: an argument is not a finite scalar or (N,) array, or the lengths differ.
    """
    (t, p), single = _scalars({"theta": theta, "phi": phi})
    return _out(_e_matrix(t, p), single)


# ------------------------------------------------------------------- isogonic point core


def _opposite_arm_angles(params: Psp3Params) -> np.ndarray:
    """beta_i: the CCW angle between the two arms other than i, shape (3,) [rad]."""
    al = np.asarray(params.arm_angles)
    return np.mod(np.array([al[2] - al[1], al[0] - al[2], al[1] - al[0]]), 2.0 * math.pi)


def _isogonic(pts: np.ndarray, beta: np.ndarray, label: str, single: bool,
              values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Generalized isogonic point of each triangle ``pts[k]`` (N, 3, 3).

    Returns the point (N, 3) and the unit normal (N, 3) of the triangle (vertices CCW about it).
    Raises WorkspaceError for a degenerate triangle or when the point does not exist.
    """
    d12 = pts[:, 1] - pts[:, 0]
    d13 = pts[:, 2] - pts[:, 0]
    d23 = pts[:, 2] - pts[:, 1]
    cr = np.cross(d12, d13)
    twice_area = np.linalg.norm(cr, axis=1)
    side2 = np.max(np.stack([np.sum(d * d, axis=1) for d in (d12, d13, d23)]), axis=0)
    flat = ~(twice_area > 1e-12 * side2)
    if np.any(flat):
        k = int(np.argmax(flat))
        raise WorkspaceError(f"the triangle {label}_1 {label}_2 {label}_3 is degenerate "
                             "(its vertices are collinear)", _sample(k, single), values[k])
    dots = np.stack([np.sum(d12 * d13, axis=1), -np.sum(d12 * d23, axis=1),
                     np.sum(d13 * d23, axis=1)], axis=1)
    cot_a = dots / twice_area[:, None]
    diff = cot_a - np.cos(beta) / np.sin(beta)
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
    w = 1.0 / diff
    point = np.einsum("ni,nij->nj", w, pts) / np.sum(w, axis=1)[:, None]
    return point, cr / twice_area[:, None]


def _arm_vectors(params: Psp3Params, r: np.ndarray) -> np.ndarray:
    """u_i = R e_i, shape (N, 3, 3) with u[:, i] the arm i in {B}."""
    return np.einsum("nkj,ij->nik", r, params.arm_directions)


def _residual(p: np.ndarray, r: np.ndarray, b: np.ndarray, s: np.ndarray,
              params: Psp3Params) -> np.ndarray:
    """|P + b_i R e_i - S_i| per sample and leg, shape (N, 3) [m]."""
    u = _arm_vectors(params, r)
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
    bad_a = (a < alo - _LIMIT_TOL) | (a > ahi + _LIMIT_TOL)
    bad_b = (b < blo - _LIMIT_TOL) | (b > bhi + _LIMIT_TOL)
    bad_ang = np.abs(ang) > lim + _LIMIT_TOL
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
    """The loop-closure residual |P + b_i R e_i - S_i| of each leg, with S_i = V_i + a_i z.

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
    beta = _opposite_arm_angles(params)
    p, n = _isogonic(s, beta, "S", single, a_b)
    flipped = ~(n[:, 2] > 0.0)
    if np.any(flipped):
        k = int(np.argmax(flipped))
        raise WorkspaceError("the platform would be flipped (the triangle S_1 S_2 S_3 is not "
                             "counter-clockwise seen from above)", _sample(k, single), a_b[k])
    b = np.linalg.norm(s - p[:, None, :], axis=2)
    u1 = (s[:, 0] - p) / b[:, :1]
    frame = np.stack([u1, np.cross(n, u1), n], axis=2)
    al1 = params.arm_angles[0]
    rz = np.array([[math.cos(al1), math.sin(al1), 0.0],
                   [-math.sin(al1), math.cos(al1), 0.0],
                   [0.0, 0.0, 1.0]])
    r = frame @ rz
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
        WorkspaceError: |theta| or |phi| >= pi/2, the isogonic point does not exist, the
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
    ct, st, cp, sp = np.cos(th), np.sin(th), np.cos(ph), np.sin(ph)
    n = zz.shape[0]
    q2 = np.zeros((n, 2, 2))
    q2[:, 0, 0], q2[:, 1, 0], q2[:, 1, 1] = cp, st * sp, ct
    q2inv = np.zeros((n, 2, 2))
    q2inv[:, 0, 0], q2inv[:, 1, 0], q2inv[:, 1, 1] = 1.0 / cp, -st * sp / (ct * cp), 1.0 / ct
    v = params.rail_points
    w = np.zeros((n, 3, 3))
    w[:, :, :2] = np.einsum("nij,kj->nki", q2inv, v[:, :2])
    p, _ = _isogonic(w, _opposite_arm_angles(params), "W", single, values)
    rel = w[:, 0, :2] - p[:, :2]
    lam = np.arctan2(rel[:, 1], rel[:, 0]) - params.arm_angles[0]
    lam = np.arctan2(np.sin(lam), np.cos(lam))
    b = np.linalg.norm(w[:, :, :2] - p[:, None, :2], axis=2)
    xy = np.einsum("nij,nj->ni", q2, p[:, :2])
    pos = np.concatenate([xy, zz[:, None]], axis=1)
    r = _rotation(th, ph, lam)
    u = _arm_vectors(params, r)
    a = zz[:, None] + b * u[:, :, 2]
    s = v[None] + a[:, :, None] * _EZ
    _check_residual(_residual(pos, r, b, s, params), single, values, "inverse kinematics")
    angles = np.stack([th, ph, lam], axis=1)
    pose = _make_pose(a, pos, r, angles, b, s, single)
    if check_limits:
        _check_limits(params, pose)
    return pose
