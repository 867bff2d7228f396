"""Rotations of the platform: R = Rx(theta) Ry(phi) Rz(lambda) and its angles.

Also the map E(theta, phi) from the angle rates to the angular velocity (omega = E
angle_rates) and its time derivative.
"""

from __future__ import annotations

import numpy as np

from noc.validation import as_float_array
from psp3_pin.errors import ShapeError

from .records import _out, _scalars

__all__ = ["angles_from_rotation", "angular_velocity_matrix", "rotation"]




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
    """The angles (theta, phi, lambda) of R = Rx(theta) Ry(phi) Rz(lambda), ``|phi|`` <= pi/2.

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
