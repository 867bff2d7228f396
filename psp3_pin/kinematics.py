"""Closed-form kinematics of the 3-PSP parallel manipulator (pure numpy).

The loop closure of leg i is ``P + b_i R e_i = S_i`` with ``S_i = V_i + a_i z`` (``V_i`` the foot
of rail i, ``a_i`` the actuated height, ``e_i`` the platform arm in {T}, ``b_i > 0`` the passive
prismatic coordinate, ``R = Rx(theta) Ry(phi) Rz(lambda)``). The robot has three degrees of
freedom (z, theta, phi); x, y and lambda are the small parasitic motions, which are never
neglected here.

The key concept is the *generalized isogonic point* of a triangle: the point inside the
triangle that sees each side under a prescribed angle. Since all three arms lie in the platform
plane, P is the generalized isogonic point of the triangle S_1 S_2 S_3 for the angles between the
arms (the Fermat point for the paper's 120 deg star). This gives the direct kinematics in closed
form, and, after the affine change of variables ``W_i = Q2^-1 V_i,xy``, the inverse kinematics
from (z, theta, phi) too. The inverse kinematics from the tool position (x, y, z) has several
solutions; they are all found from the roots of a degree-6 polynomial.

Velocities and accelerations follow from the closure differentiated once and twice (a 9x9
linear system per sample).

All quantities are SI (metres, radians, seconds), expressed in the base frame {B} unless said
otherwise. Batches are a leading axis: a single input gives unbatched outputs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from noc._validate import as_batch, as_float_array
from psp3_pin.errors import ShapeError, SingularConfiguration, WorkspaceError
from psp3_pin.params import Psp3Params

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
    "inverse_kinematics_position",
    "rates_from_actuated",
    "rates_from_task",
    "rotation",
]

#: Largest condition number of the 9x9 rate systems accepted before SingularConfiguration.
CONDITION_THRESHOLD = 1e10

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


def _det_rows(d: np.ndarray, c: np.ndarray) -> np.ndarray:
    """The rows [c_x D_y, -c_x D_x, -c_y D_x] of A(lambda); c (..., 3, 2), d (3, 2)."""
    return np.stack([c[..., 0] * d[:, 1], -c[..., 0] * d[:, 0], -c[..., 1] * d[:, 0]], axis=-1)


def _arm_dirs_2d(params: Psp3Params, lam: np.ndarray) -> np.ndarray:
    ang = np.asarray(params.arm_angles) + np.asarray(lam)[..., None]
    return np.stack([np.cos(ang), np.sin(ang)], axis=-1)


def _polish(params: Psp3Params, xy: np.ndarray, q: np.ndarray, b: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray]:
    """Newton on the six horizontal closure equations, unknowns (theta, phi, lambda, b)."""
    v = params.rail_points[:, :2]
    for _ in range(60):
        r = _rotation(q[0], q[1], q[2])
        u = params.arm_directions @ r.T
        res = (xy[None, :] + b[:, None] * u[:, :2] - v).ravel()
        e = _e_matrix(q[0], q[1])
        jac = np.zeros((6, 6))
        for k in range(3):
            jac[:, k] = (b[:, None] * np.cross(e[:, k], u)[:, :2]).ravel()
        for i in range(3):
            jac[2 * i:2 * i + 2, 3 + i] = u[i, :2]
        try:
            step = np.linalg.lstsq(jac, -res, rcond=None)[0]
        except np.linalg.LinAlgError:
            break
        q, b = q + step[:3], b + step[3:]
        if np.max(np.abs(step)) < 1e-15:
            break
    return q, b


def inverse_kinematics_position(params: Psp3Params, x: float, y: float, z: float, *,
                                check_limits: bool = True) -> list[Pose]:
    """All poses that put the platform centre P at the tool position (x, y, z).

    The horizontal closure needs ``D_i = V_i,xy - (x, y)`` parallel, with a positive scale, to
    the horizontal part of ``u_i = R e_i = Q (c_i, 0)``, ``c_i = (cos(alpha_i + lambda),
    sin(alpha_i + lambda))``. With ``Q2 = [[cos phi, 0], [sin theta sin phi, cos theta]]``,
    ``cross2(Q2 c_i, D_i) = 0`` is linear and homogeneous in
    ``w = (cos phi, sin theta sin phi, cos theta)``: ``A(lambda) w = 0``. Hence
    ``det A(lambda) = 0``, a trigonometric polynomial of degree 3 in lambda, i.e. a polynomial
    of degree 6 in ``exp(i lambda)`` whose exact coefficients are obtained by a discrete
    Fourier transform of det A at 16 points.

    Completeness: every solution's lambda is a unit-circle root of that polynomial, and all its
    roots are computed (companion-matrix eigenvalues, ``numpy.roots``). (In fact its even
    harmonics and its third harmonic vanish identically, the latter by the identity
    ``sum_cyclic (D_j x D_k) D_i = 0`` of plane vectors, so det A(lambda) = Re(C exp(i lambda))
    and there is a single lambda modulo pi; coefficients that are zero up to round-off are set
    to zero so that they cannot create spurious roots.) For each such lambda
    with rank A = 2, the true w is a multiple s of the null vector; s^2 solves
    ``w1^2 w3^2 s^4 - |w|^2 s^2 + 1 = 0`` (from sin^2 + cos^2 = 1) and both roots are taken, the
    sign of s is fixed by cos phi > 0, and both sign pairs of (sin theta, sin phi) with the
    required product are tried. Only |theta|, |phi| < 90 deg are considered. Each candidate with
    every b_i > 0 is polished by Newton steps on the horizontal closure, recomputed with
    :func:`inverse_kinematics`, verified (closure residual and position error < 1e-10 m, and
    :func:`direct_kinematics` of its a gives back the same P), deduplicated, and kept if it is
    within the joint limits. Poses come in pairs (theta, phi) and (-theta, -phi): both have the
    same horizontal projection, hence the same x, y and lambda, but different a. (The larger
    root s^2 always gives cos theta cos phi >= 1, i.e. nothing but the level pose, and only one
    of lambda, lambda + pi gives b_i > 0: so there are at most two poses, one such pair.)

    Accuracy: x and y depend quadratically on the tilt near the level pose, so there the tilt
    is only determined to about sqrt(machine epsilon) ~ 1e-8 rad (the two poses of a pair then
    merge); away from level the answers agree with the closed forms to ~1e-14.

    Args:
        params: the robot.
        x: x of the platform centre P in {B} [m].
        y: y of P in {B} [m].
        z: z of P in {B} [m].
        check_limits: keep only the poses within the joint limits (otherwise every verified
            pose with |theta|, |phi| < 90 deg).

    Returns:
        the poses (unbatched), sorted by tilt magnitude theta^2 + phi^2 (near-level first).

    Raises:
        ShapeError: x, y or z is not a finite scalar.
        WorkspaceError: no pose reaches (x, y, z) (within the limits, with ``check_limits``),
            e.g. because (x, y) is not strictly inside the triangle of the rails.
        SingularConfiguration: the elimination degenerates (A(lambda) of rank < 2 at a root, or
            det A vanishing identically): the solutions would not be isolated.
    """
    (xx, yy, zz), single = _scalars({"x": x, "y": y, "z": z})
    _check_magnitude(np.stack([xx, yy, zz], axis=1), "x, y, z", MAX_POSITION, "m", True)
    if not single:
        raise ShapeError("x, y, z", "scalars (a single point)", (xx.shape, yy.shape, zz.shape))
    target = np.array([xx[0], yy[0], zz[0]])
    xy = target[:2]
    v = params.rail_points[:, :2]
    d = v - xy
    scale = float(np.max(np.linalg.norm(d, axis=1)))
    nxt = np.roll(d, -1, axis=0)
    crosses = d[:, 0] * nxt[:, 1] - d[:, 1] * nxt[:, 0]
    if not np.all(crosses > 1e-12 * scale**2):
        raise WorkspaceError(f"(x, y) = ({xy[0]:.6g}, {xy[1]:.6g}) m is not strictly inside the "
                             "triangle of the rails: P must be, whatever the pose", None, target)
    dn = d / scale

    m = 16
    lam_grid = 2.0 * math.pi * np.arange(m) / m
    dets = np.linalg.det(_det_rows(dn, _arm_dirs_2d(params, lam_grid)))
    fourier = np.fft.fft(dets) / m
    coeffs = np.array([fourier[k % m] for k in range(3, -4, -1)])
    coeffs[np.abs(coeffs) < 1e-13 * np.max(np.abs(coeffs))] = 0.0  # exact zeros, see docstring
    if np.max(np.abs(coeffs)) < 1e-12:
        raise SingularConfiguration(target, math.inf, CONDITION_THRESHOLD,
                                    what="det A(lambda) of the position inverse kinematics "
                                    "(identically zero)")
    roots = np.roots(coeffs)
    lams = np.angle(roots[np.abs(np.abs(roots) - 1.0) < 1e-5])

    candidates: list[tuple[np.ndarray, np.ndarray]] = []
    for lam in lams:
        c = _arm_dirs_2d(params, lam)
        _, sv, vt = np.linalg.svd(_det_rows(dn, c))
        if sv[1] < 1e-10 * sv[0]:
            raise SingularConfiguration(target, sv[0] / max(sv[1], 1e-300), 1e10,
                                        what="A(lambda) of the position inverse kinematics")
        w1, w2, w3 = vt[2]
        prod = (w1 * w3) ** 2
        if prod < 1e-14:
            continue  # cos phi or cos theta would vanish
        disc = 1.0 - 4.0 * prod
        if disc < -1e-8:
            continue
        root = math.sqrt(max(disc, 0.0))
        for t in (2.0 / (1.0 + root), (1.0 + root) / (2.0 * prod)):
            s = math.copysign(math.sqrt(t), w1)
            cphi, ctheta = s * w1, s * w3
            if not (ctheta > 0.0 and cphi <= 1.0 + 1e-9 and ctheta <= 1.0 + 1e-9):
                continue
            cphi, ctheta = min(cphi, 1.0), min(ctheta, 1.0)
            sphi0, stheta0 = math.sqrt(1.0 - cphi**2), math.sqrt(1.0 - ctheta**2)
            for sig_p in (1.0, -1.0):
                for sig_t in (1.0, -1.0):
                    if abs(sig_p * sig_t * sphi0 * stheta0 - s * w2) > 1e-6:
                        continue
                    q = np.array([math.atan2(sig_t * stheta0, ctheta),
                                  math.atan2(sig_p * sphi0, cphi), lam])
                    u = params.arm_directions @ _rotation(q[0], q[1], q[2]).T
                    uxy = u[:, :2]
                    b = np.sum(d * uxy, axis=1) / np.sum(uxy * uxy, axis=1)
                    if np.all(b > 0.0):
                        candidates.append(_polish(params, xy, q, b))

    found: list[Pose] = []
    for q, b in candidates:
        if not (np.all(np.isfinite(q)) and abs(q[0]) < 0.5 * math.pi
                and abs(q[1]) < 0.5 * math.pi and np.all(b > 0.0)):
            continue
        try:
            pose = inverse_kinematics(params, target[2], q[0], q[1], check_limits=False)
            back = direct_kinematics(params, pose.a, check_limits=False)
        except WorkspaceError:
            continue
        ok = (np.max(np.abs(pose.position - target)) < _POSITION_IK_TOL
              and np.max(closure_residual(params, pose)) < _POSITION_IK_TOL
              and np.max(np.abs(back.position - target)) < _POSITION_IK_TOL)
        if not ok:
            continue
        if any(np.max(np.abs(pose.angles - f.angles)) < 1e-7 for f in found):
            continue
        found.append(pose)
    n_verified = len(found)
    if check_limits:
        kept = []
        for pose in found:
            try:
                _check_limits(params, pose)
            except WorkspaceError:
                continue
            kept.append(pose)
        found = kept
    if not found:
        extra = (f" within the joint limits ({n_verified} pose(s) outside them)"
                 if check_limits and n_verified else "")
        raise WorkspaceError(f"no pose puts P at ({target[0]:.6g}, {target[1]:.6g}, "
                             f"{target[2]:.6g}) m{extra}", None, target)
    found.sort(key=lambda p: (float(p.angles[0] ** 2 + p.angles[1] ** 2),
                              float(p.angles[0]), float(p.angles[1])))
    return found


# ---------------------------------------------------------------------------------- rates


def _skew(u: np.ndarray) -> np.ndarray:
    out = np.zeros((*u.shape[:-1], 3, 3))
    out[..., 0, 1], out[..., 0, 2] = -u[..., 2], u[..., 1]
    out[..., 1, 0], out[..., 1, 2] = u[..., 2], -u[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -u[..., 1], u[..., 0]
    return out


def _solve(mat: np.ndarray, rhs: list[np.ndarray], a: np.ndarray, what: str) -> list[np.ndarray]:
    """Batched solve of (N, 9, 9) systems with a condition check; rhs are (N, 9) each."""
    sv = np.linalg.svd(mat, compute_uv=False)
    cond = np.where(sv[:, -1] > 0.0, sv[:, 0] / np.maximum(sv[:, -1], 1e-300), np.inf)
    bad = ~(cond <= CONDITION_THRESHOLD)
    if np.any(bad):
        k = int(np.argmax(bad))
        raise SingularConfiguration(a[k], cond[k], CONDITION_THRESHOLD, what=what)
    sol = np.linalg.solve(mat, np.stack(rhs, axis=2))
    return [sol[:, :, j] for j in range(len(rhs))]


def _check_e(theta: np.ndarray, phi: np.ndarray, a: np.ndarray) -> np.ndarray:
    e = _e_matrix(theta, phi)
    cp = np.abs(np.cos(phi))
    bad = ~(cp > 1.0 / CONDITION_THRESHOLD)
    if np.any(bad):
        k = int(np.argmax(bad))
        raise SingularConfiguration(a[k], 1.0 / max(cp[k], 1e-300), CONDITION_THRESHOLD,
                                    what="E(theta, phi) (|phi| = 90 deg)")
    return e


def _rates_input(x: object, name: str, n: int, single: bool) -> np.ndarray:
    arr, one = as_batch(x, 3, name)
    if one != single or arr.shape[0] != n:
        want = "(3,)" if single else f"({n}, 3)"
        raise ShapeError(name, f"of shape {want}, like the pose", np.shape(x))
    if name.startswith("dd"):
        _check_magnitude(arr, name, MAX_ACCELERATION, "m/s^2", single)
    else:
        _check_magnitude(arr, name, MAX_VELOCITY, "m/s", single)
    return arr


def rates_from_actuated(params: Psp3Params, pose: Pose, da: object, dda: object = None
                        ) -> PoseRates:
    """Velocities and accelerations of every coordinate from the actuated ones.

    Solves ``dP + db_i u_i + b_i omega x u_i = da_i z`` (9 equations, unknowns dP, omega, db)
    and its derivative ``ddP + ddb_i u_i + b_i domega x u_i = dda_i z - 2 db_i omega x u_i
    - b_i omega x (omega x u_i)``, with ``u_i = R e_i``. The angle rates follow from
    ``omega = E(theta, phi) angle_rates`` and ``domega = E angle_accelerations + dE
    angle_rates``.

    Args:
        params: the robot.
        pose: the pose (single or batch), e.g. from :func:`direct_kinematics`.
        da: actuated velocities, shape (3,) or (N, 3) like ``pose.a`` [m/s].
        dda: actuated accelerations, same shape [m/s^2]; ``None`` means zero.

    Returns:
        the rates, batched like the pose.

    Raises:
        ShapeError: ``da``/``dda`` have the wrong shape or a NaN/inf (the row is named).
        SingularConfiguration: the 9x9 system's condition number exceeds
            :data:`CONDITION_THRESHOLD` (``q`` is that sample's a).
    """
    arrs, single = _pose_arrays(pose)
    a, r, b, ang = arrs["a"], arrs["rotation"], arrs["b"], arrs["angles"]
    n = a.shape[0]
    da_b = _rates_input(da, "da", n, single)
    dda_b = np.zeros_like(da_b) if dda is None else _rates_input(dda, "dda", n, single)
    u = _arm_vectors(params, r)
    mat = np.zeros((n, 9, 9))
    for i in range(3):
        rows = slice(3 * i, 3 * i + 3)
        mat[:, rows, 0:3] = np.eye(3)
        mat[:, rows, 3:6] = -b[:, i, None, None] * _skew(u[:, i])
        mat[:, rows, 6 + i] = u[:, i]
    e = _check_e(ang[:, 0], ang[:, 1], a)
    what = "the 9x9 rate system of the closure (actuated inputs)"
    rhs = np.zeros((n, 9))
    rhs[:, 2::3] = da_b
    (vel,) = _solve(mat, [rhs], a, what)
    dp, omega, db = vel[:, 0:3], vel[:, 3:6], vel[:, 6:9]
    wu = np.cross(omega[:, None, :], u)
    wwu = np.cross(omega[:, None, :], wu)
    rhs2 = (-2.0 * db[:, :, None] * wu - b[:, :, None] * wwu).reshape(n, 9)
    rhs2[:, 2::3] += dda_b
    (acc,) = _solve(mat, [rhs2], a, what)
    ddp, domega, ddb = acc[:, 0:3], acc[:, 3:6], acc[:, 6:9]
    rates = np.linalg.solve(e, omega[:, :, None])[:, :, 0]
    de = _e_dot(ang[:, 0], ang[:, 1], rates[:, 0], rates[:, 1])
    accel = np.linalg.solve(e, (domega - np.einsum("nij,nj->ni", de, rates))[:, :, None])[:, :, 0]
    return PoseRates(*(_frozen(_out(x, single)) for x in (
        da_b, dp, omega, rates, db, dda_b, ddp, domega, accel, ddb)))


def rates_from_task(params: Psp3Params, pose: Pose, dz: object, dtheta: object, dphi: object,
                    ddz: object = None, ddtheta: object = None, ddphi: object = None
                    ) -> PoseRates:
    """Velocities and accelerations of every coordinate from those of (z, theta, phi).

    Solves the differentiated closure ``dP + db_i u_i + b_i omega x u_i - da_i z = 0`` for the
    nine unknowns (dx, dy, dlambda, db, da), with ``omega = E (dtheta, dphi, dlambda)``, and the
    same system once more for the second derivatives (see :func:`rates_from_actuated`).

    Args:
        params: the robot.
        pose: the pose (single or batch), e.g. from :func:`inverse_kinematics`.
        dz: dz/dt of P, a scalar or shape (N,) [m/s].
        dtheta: dtheta/dt, a scalar or shape (N,) [rad/s].
        dphi: dphi/dt, a scalar or shape (N,) [rad/s].
        ddz: second derivative of z [m/s^2]; ``None`` means zero.
        ddtheta: second derivative of theta [rad/s^2]; ``None`` means zero.
        ddphi: second derivative of phi [rad/s^2]; ``None`` means zero.
            Scalars are broadcast over a batched pose.

    Returns:
        the rates, batched like the pose.

    Raises:
        ShapeError: an input is not a finite scalar or (N,) array, or does not match the pose.
        SingularConfiguration: the 9x9 system's condition number exceeds
            :data:`CONDITION_THRESHOLD` (``q`` is that sample's a).
    """
    arrs, single = _pose_arrays(pose)
    a, r, b, ang = arrs["a"], arrs["rotation"], arrs["b"], arrs["angles"]
    n = a.shape[0]
    given = {"dz": dz, "dtheta": dtheta, "dphi": dphi, "ddz": ddz, "ddtheta": ddtheta,
             "ddphi": ddphi}
    given = {k: (0.0 if val is None else val) for k, val in given.items()}
    arrays, one = _scalars(given)
    if single and not one:
        raise ShapeError(", ".join(given), "scalars for a single pose",
                         [np.shape(x) for x in given.values()])
    if not one and arrays[0].shape[0] != n:
        raise ShapeError(", ".join(given), f"scalars or of shape ({n},), like the pose",
                         [np.shape(x) for x in given.values()])
    dz_, dth, dph, ddz_, ddth, ddph = (np.broadcast_to(x, (n,)) for x in arrays)
    _check_magnitude(np.stack([dz_, dth, dph], axis=1), "dz, dtheta, dphi", MAX_VELOCITY,
                     "m/s or rad/s", single)
    _check_magnitude(np.stack([ddz_, ddth, ddph], axis=1), "ddz, ddtheta, ddphi",
                     MAX_ACCELERATION, "m/s^2 or rad/s^2", single)
    u = _arm_vectors(params, r)
    e = _check_e(ang[:, 0], ang[:, 1], a)
    mat = np.zeros((n, 9, 9))
    e2u = np.cross(e[:, None, :, 2], u)
    for i in range(3):
        rows = slice(3 * i, 3 * i + 3)
        mat[:, rows, 0] = [1.0, 0.0, 0.0]
        mat[:, rows, 1] = [0.0, 1.0, 0.0]
        mat[:, rows, 2] = b[:, i, None] * e2u[:, i]
        mat[:, rows, 3 + i] = u[:, i]
        mat[:, rows, 6 + i] = -_EZ
    what = "the 9x9 rate system of the closure (task inputs)"
    known_w = e[:, :, 0] * dth[:, None] + e[:, :, 1] * dph[:, None]
    rhs = -b[:, :, None] * np.cross(known_w[:, None, :], u)
    rhs[:, :, 2] -= dz_[:, None]
    (vel,) = _solve(mat, [rhs.reshape(n, 9)], a, what)
    dlam, db, da = vel[:, 2], vel[:, 3:6], vel[:, 6:9]
    rates = np.stack([dth, dph, dlam], axis=1)
    omega = np.einsum("nij,nj->ni", e, rates)
    dp = np.stack([vel[:, 0], vel[:, 1], dz_], axis=1)
    de = _e_dot(ang[:, 0], ang[:, 1], dth, dph)
    known_dw = (e[:, :, 0] * ddth[:, None] + e[:, :, 1] * ddph[:, None]
                + np.einsum("nij,nj->ni", de, rates))
    wu = np.cross(omega[:, None, :], u)
    wwu = np.cross(omega[:, None, :], wu)
    rhs2 = (-b[:, :, None] * np.cross(known_dw[:, None, :], u) - 2.0 * db[:, :, None] * wu
            - b[:, :, None] * wwu)
    rhs2[:, :, 2] -= ddz_[:, None]
    (acc,) = _solve(mat, [rhs2.reshape(n, 9)], a, what)
    ddlam, ddb, dda = acc[:, 2], acc[:, 3:6], acc[:, 6:9]
    accel = np.stack([ddth, ddph, ddlam], axis=1)
    domega = np.einsum("nij,nj->ni", e, accel) + np.einsum("nij,nj->ni", de, rates)
    ddp = np.stack([acc[:, 0], acc[:, 1], ddz_], axis=1)
    return PoseRates(*(_frozen(_out(x, single)) for x in (
        da, dp, omega, rates, db, dda, ddp, domega, accel, ddb)))
