"""Inverse kinematics from the tool position (x, y, z): every solution, each verified.

The paper's first formulation. See :func:`inverse_kinematics_position` for how the
enumeration is made complete (the roots of a degree-6 polynomial in exp(i lambda)).
"""

from __future__ import annotations

import math

import numpy as np

from psp3_pin.errors import ShapeError, SingularConfiguration, WorkspaceError
from psp3_pin.model import Psp3Params

from .pose import _check_limits, closure_residual, direct_kinematics, inverse_kinematics
from .records import (
    _POSITION_IK_TOL,
    CONDITION_THRESHOLD,
    MAX_POSITION,
    Pose,
    _check_magnitude,
    _scalars,
)
from .rotation import _e_matrix, _rotation

__all__ = ["inverse_kinematics_position"]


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
    required product are tried. Only ``|theta|``, ``|phi|`` < 90 deg are considered. Each
    candidate with every b_i > 0 is polished by Newton steps on the horizontal closure,
    recomputed with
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
            pose with ``|theta|``, ``|phi|`` < 90 deg).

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
