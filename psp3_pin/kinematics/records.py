"""The records of the kinematics (:class:`Pose`, :class:`PoseRates`) and its thresholds.

Also the helpers its modules share: batching, magnitudes, read-only arrays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from noc.validation import as_batch, as_float_array
from psp3_pin.errors import ShapeError, WorkspaceError

__all__ = ["CONDITION_THRESHOLD", "MAX_ACCELERATION", "MAX_POSITION", "MAX_VELOCITY", "Pose",
           "PoseRates"]

#: Largest condition number of the 9x9 rate systems accepted before SingularConfiguration.
CONDITION_THRESHOLD = 1e10

_CLOSURE_TOL = 1e-9  # [m] largest closure residual accepted by the closed forms
_POSITION_IK_TOL = 1e-10  # [m] closure / position residual accepted by the position IK
#: Slack on the joint limits against round-off [m] / [rad].
LIMIT_TOL = 1e-12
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
        b: passive prismatic coordinates b_i = ``|S_i - P|``, shape (..., 3) [m].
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
