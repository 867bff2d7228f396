"""Velocities and accelerations of the 3-PSP from the actuated or the task rates.

The loop closure differentiated once and twice is a 9x9 linear system per sample, solved
for the unknown rates given either the actuated rates (da, dda) or the task rates
(dz, dtheta, dphi and their derivatives).
"""

from __future__ import annotations

import numpy as np

from noc.validation import as_batch
from psp3_pin.errors import ShapeError, SingularConfiguration
from psp3_pin.model import Psp3Params

from .batch import arm_vectors
from .records import (
    _EZ,
    CONDITION_THRESHOLD,
    MAX_ACCELERATION,
    MAX_VELOCITY,
    Pose,
    PoseRates,
    _check_magnitude,
    _frozen,
    _out,
    _pose_arrays,
    _scalars,
)
from .rotation import _e_dot, _e_matrix

__all__ = ["CONDITION_THRESHOLD", "rates_from_actuated", "rates_from_task"]



# ---------------------------------------------------------------------------------- rates


def _skew(u: np.ndarray) -> np.ndarray:
    out = np.zeros((*u.shape[:-1], 3, 3))
    out[..., 0, 1], out[..., 0, 2] = -u[..., 2], u[..., 1]
    out[..., 1, 0], out[..., 1, 2] = u[..., 2], -u[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -u[..., 1], u[..., 0]
    return out


#: Fraction of the threshold below which the bound |M|_F |M^-1|_F settles the condition check.
_CERTAIN = 0.25


def _check_condition(mat: np.ndarray, a: np.ndarray, what: str) -> None:
    """Raise SingularConfiguration for the first (N, 9, 9) system with cond_2 > the threshold.

    The condition number is sigma_max / sigma_min (an SVD), as documented. It is computed only
    where the cheap bound cond_2 <= |M|_F |M^-1|_F (<= 9 cond_2) is not well below the
    threshold: a sample certified by the bound would pass the exact check too.
    """
    suspect = np.ones(mat.shape[0], dtype=bool)
    try:
        inv = np.linalg.inv(mat)
    except np.linalg.LinAlgError:
        pass  # an exactly singular system in the batch: the SVD decides for every sample
    else:
        with np.errstate(over="ignore", invalid="ignore"):
            bound = np.sqrt(np.einsum("nij,nij->n", mat, mat) * np.einsum("nij,nij->n", inv, inv))
        suspect = ~(bound <= _CERTAIN * CONDITION_THRESHOLD)
    if not np.any(suspect):
        return
    idx = np.flatnonzero(suspect)
    sv = np.linalg.svd(mat[idx], compute_uv=False)
    cond = np.where(sv[:, -1] > 0.0, sv[:, 0] / np.maximum(sv[:, -1], 1e-300), np.inf)
    bad = ~(cond <= CONDITION_THRESHOLD)
    if np.any(bad):
        k = int(np.argmax(bad))
        raise SingularConfiguration(a[idx[k]], cond[k], CONDITION_THRESHOLD, what=what)


def _solve(mat: np.ndarray, rhs: list[np.ndarray], a: np.ndarray, what: str,
           check: bool = True) -> list[np.ndarray]:
    """Batched solve of (N, 9, 9) systems with a condition check; rhs are (N, 9) each.

    ``check=False`` skips the check, for a second solve with a matrix already checked.
    """
    if check:
        _check_condition(mat, a, what)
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
    u = arm_vectors(params, r)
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
    (acc,) = _solve(mat, [rhs2], a, what, check=False)  # the same matrix, checked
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
    u = arm_vectors(params, r)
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
    (acc,) = _solve(mat, [rhs2.reshape(n, 9)], a, what, check=False)  # checked above
    ddlam, ddb, dda = acc[:, 2], acc[:, 3:6], acc[:, 6:9]
    accel = np.stack([ddth, ddph, ddlam], axis=1)
    domega = np.einsum("nij,nj->ni", e, accel) + np.einsum("nij,nj->ni", de, rates)
    ddp = np.stack([acc[:, 0], acc[:, 1], ddz_], axis=1)
    return PoseRates(*(_frozen(_out(x, single)) for x in (
        da, dp, omega, rates, db, dda, ddp, domega, accel, ddb)))
