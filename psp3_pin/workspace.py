"""The workspace: where the robot may be driven, with limit margins and conditioning.

:func:`task_space_map` samples a grid of (z, theta, phi) and :func:`actuator_space_map` a grid
of (a1, a2, a3). Each sample gets:

- ``reachable``: the closed-form kinematics has a solution (the generalized Fermat point
  exists) and every joint limit holds;
- ``margin``: the smallest distance to a joint limit, each as a fraction of its half-range
  (1 at the middle of every range, 0 on a limit, negative beyond it; for the spherical angles
  the range is [-angle_limit, angle_limit]);
- ``condition``: the condition number of the velocity map from the actuator rates da to the
  task rates (dz, r dtheta, r dphi), with r the mean rail radius so that the map is
  dimensionless. It grows without bound towards a singularity.

Samples without a solution have ``reachable`` false, ``margin`` -inf and ``condition`` inf:
no NaN. A sample whose 9x9 rate system of the closure (see
:func:`psp3_pin.kinematics.rates_from_actuated`) has a condition number above
:data:`psp3_pin.kinematics.CONDITION_THRESHOLD` has ``condition`` inf.

The grid is evaluated in chunks of :data:`CHUNK` samples with the closed forms of
:mod:`psp3_pin.kinematics` written for whole batches that may hold unsolvable samples (masks
instead of exceptions), so time is linear in the number of samples and the working memory does
not grow with the resolution (only the three output arrays do, 17 bytes per sample). The
9x9 condition number is certified by a bound (see :func:`_cond9_bound`); only samples whose
bound exceeds the threshold get an SVD.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from . import kinematics as kin
from .errors import InvalidParameter
from .kinematics.batch import (
    arm_vectors,
    closes,
    direct_frame,
    isogonic_excess,
    isogonic_point,
    opposite_arm_angles,
    planar_rails,
    rotation_angles,
    task_pose,
    triangle,
)
from .kinematics.records import MAX_POSITION
from .model import Psp3Params
from .validation import callable_or_none, integer

__all__ = ["CHUNK", "WorkspaceMap", "actuator_space_map", "margins", "task_space_map",
           "velocity_map_conditions"]

#: Samples evaluated together (about 2 kB of working memory each: some 35 MB per chunk).
CHUNK = 16384

#: ``progress(done)``: called after each chunk with the number of samples it held.
Progress = Callable[[int], None]

_EZ = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class WorkspaceMap:
    """A sampled workspace.

    Attributes:
        names: names of the three grid coordinates, e.g. ``("z", "theta", "phi")``.
        axes: the three 1-D grids [m or rad].
        reachable: boolean array, shape (n0, n1, n2).
        margin: smallest joint-limit margin, same shape (fraction of half-range).
        condition: condition number of the velocity map, same shape.
        params: the robot's parameters.
    """

    names: tuple[str, str, str]
    axes: tuple[np.ndarray, np.ndarray, np.ndarray]
    reachable: np.ndarray
    margin: np.ndarray
    condition: np.ndarray
    params: Psp3Params

    @property
    def fraction_reachable(self) -> float:
        """Share of the samples that are reachable."""
        return float(self.reachable.mean())

    def summary(self) -> str:
        """A few lines: grid, reachable share, margin and conditioning over reachable samples."""
        grid = " x ".join(f"{n}[{len(a)}]" for n, a in zip(self.names, self.axes, strict=True))
        lines = [f"workspace over {grid} = {self.reachable.size} samples"]
        for n, a in zip(self.names, self.axes, strict=True):
            scale, unit = (np.degrees(1.0), "deg") if n in ("theta", "phi") else (1.0, "m")
            lines.append(f"  {n}: {a[0] * scale:.4g} .. {a[-1] * scale:.4g} {unit}")
        lines.append(f"  reachable: {self.fraction_reachable * 100:.1f} %")
        if self.reachable.any():
            m, c = self.margin[self.reachable], self.condition[self.reachable]
            lines.append(f"  joint-limit margin over reachable samples: min {m.min():.3f}, "
                         f"median {np.median(m):.3f}")
            lines.append(f"  condition number of the velocity map: min {c.min():.3g}, "
                         f"max {c.max():.3g}")
        return "\n".join(lines)


def margins(params: Psp3Params, pose: kin.Pose) -> np.ndarray:
    """Smallest joint-limit margin of each pose, (N,) or () (fraction of half-range)."""
    return _margins(params, np.asarray(pose.a), np.asarray(pose.b), np.asarray(pose.angles))


def _margins(params: Psp3Params, a: np.ndarray, b: np.ndarray, angles: np.ndarray
             ) -> np.ndarray:
    def frac(x: np.ndarray, lo: float, hi: float) -> np.ndarray:
        half = 0.5 * (hi - lo)
        return (half - np.abs(x - 0.5 * (lo + hi))) / half

    fa = frac(a, *params.a_limits).min(axis=-1)
    fb = frac(b, *params.b_limits).min(axis=-1)
    ang = frac(angles, -params.angle_limit, params.angle_limit).min(axis=-1)
    return np.minimum(np.minimum(fa, fb), ang)


# ------------------------------------------------------------- batched, masked closed forms
# The same arithmetic as psp3_pin.kinematics.pose (direct_kinematics, inverse_kinematics and
# their _isogonic), with a mask of the solvable samples where those raise on the first bad
# one. tests/psp3_pin/test_workspace.py checks them against the public functions sample by sample.


def _isogonic(pts: np.ndarray, beta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Generalized isogonic point (N, 3), unit normal (N, 3) and existence mask (N,)."""
    cr, twice_area, side2, dots = triangle(pts)
    ok = twice_area > 1e-12 * side2
    diff = isogonic_excess(dots, twice_area, beta)
    ok &= np.all(diff > 1e-12, axis=1)
    return isogonic_point(pts, diff), cr / twice_area[:, None], ok


def _task_poses(params: Psp3Params, v: np.ndarray) -> tuple[np.ndarray, ...]:
    """Inverse kinematics of rows (z, theta, phi): mask, a, arms u_i = R e_i, angles, b."""
    zz, th, ph = v[:, 0], v[:, 1], v[:, 2]
    ok = np.all(np.abs(v) <= MAX_POSITION, axis=1)
    ok &= (np.abs(th) < 0.5 * math.pi) & (np.abs(ph) < 0.5 * math.pi)
    q2, w = planar_rails(params, th, ph)
    p, _, exists = _isogonic(w, opposite_arm_angles(params))
    ok &= exists
    pos, _, angles, b, u, a, s = task_pose(params, zz, th, ph, q2, w, p)
    ok &= closes(pos, u, b, s)
    return ok, a, u, angles, b


def _actuator_poses(params: Psp3Params, v: np.ndarray) -> tuple[np.ndarray, ...]:
    """Direct kinematics of rows (a1, a2, a3): mask, a, arms u_i = R e_i, angles, b."""
    ok = np.all(np.abs(v) <= MAX_POSITION, axis=1)
    s = params.rail_points[None] + v[:, :, None] * _EZ
    p, normal, exists = _isogonic(s, opposite_arm_angles(params))
    ok &= exists & (normal[:, 2] > 0.0)  # not flipped
    b, r = direct_frame(params, s, p, normal)
    u = arm_vectors(params, r)
    ok &= closes(p, u, b, s)
    return ok, v, u, rotation_angles(r), b


# ------------------------------------------------------------------------- conditioning


def _inverse3(rows: np.ndarray) -> np.ndarray:
    """Inverse (N, 3, 3) of 3x3 matrices by cofactors (inf where singular)."""
    r0, r1, r2 = rows[:, 0], rows[:, 1], rows[:, 2]
    adj = np.stack([np.cross(r1, r2), np.cross(r2, r0), np.cross(r0, r1)], axis=2)
    det = np.sum(r0 * adj[:, :, 0], axis=1)
    return adj / det[:, None, None]


def _cond9_bound(params: Psp3Params, b: np.ndarray) -> np.ndarray:
    """An upper bound on the condition number of the 9x9 rate system, (N,).

    The system of :func:`psp3_pin.kinematics.rates_from_actuated` has, for leg i, the rows
    ``[I, -b_i [u_i]x, u_i (column 6 + i)]``. Expressed in {T} (rows and the dP, omega columns
    rotated by R^T, which keeps the singular values), u_i becomes the constant arm e_i, which
    lies in the platform plane: the system splits into the z rows, a 3x3 block Z with rows
    ``[1, b_i e_iy, -b_i e_ix]`` (columns dP_z, omega_x, omega_y), and the x, y rows, which,
    each leg's pair rotated onto (e_i, e_i^perp), form ``B = [[A, I], [C, 0]]`` with rows
    ``A_i = [e_ix, e_iy, 0]``, ``C_i = [-e_iy, e_ix, b_i]`` (columns dP_x, dP_y, omega_z, db)
    and ``B^-1 = [[0, C^-1], [I, -A C^-1]]``. So ``cond <= |M|_F max(|Z^-1|_F, |B^-1|_F)``
    with ``|M|_F^2 = 12 + 2 sum b_i^2``: a bound within a small factor of the condition number,
    from two 3x3 cofactor inverses (inf where one is singular).
    """
    e = params.arm_directions
    n = b.shape[0]
    z = np.empty((n, 3, 3))
    z[:, :, 0] = 1.0
    z[:, :, 1] = b * e[:, 1]
    z[:, :, 2] = -b * e[:, 0]
    c = np.empty((n, 3, 3))
    c[:, :, 0] = -e[:, 1]
    c[:, :, 1] = e[:, 0]
    c[:, :, 2] = b
    a = np.zeros((3, 3))
    a[:, :2] = e[:, :2]
    with np.errstate(all="ignore"):  # a singular block gives an inf (or NaN) bound
        cinv = _inverse3(c)
        z_f2 = np.sum(_inverse3(z) ** 2, axis=(1, 2))
        b_f2 = 3.0 + np.sum(cinv ** 2, axis=(1, 2)) + np.sum((a @ cinv) ** 2, axis=(1, 2))
        bound = np.sqrt((12.0 + 2.0 * np.sum(b * b, axis=1)) * np.maximum(z_f2, b_f2))
    return np.where(np.isfinite(bound), bound, np.inf)


def _rate_matrix(u: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The 9x9 system of :func:`psp3_pin.kinematics.rates_from_actuated`, (N, 9, 9)."""
    mat = np.zeros((b.shape[0], 9, 9))
    rows = np.arange(9)
    mat[:, rows, rows % 3] = 1.0
    for i in range(3):
        o = 3 * i
        bu = b[:, i, None] * u[:, i]  # the entries of -b_i [u_i]x
        mat[:, o, 4], mat[:, o, 5] = bu[:, 2], -bu[:, 1]
        mat[:, o + 1, 3], mat[:, o + 1, 5] = -bu[:, 2], bu[:, 0]
        mat[:, o + 2, 3], mat[:, o + 2, 4] = bu[:, 1], -bu[:, 0]
        mat[:, o:o + 3, 6 + i] = u[:, i]
    return mat


def velocity_map_conditions(params: Psp3Params, pose) -> np.ndarray:
    """Condition number of the map da -> (dz, r dtheta, r dphi) at solved poses, (N,).

    Args:
        params: the robot's parameters.
        pose: a batched :class:`~psp3_pin.kinematics.Pose` of N samples (from
            :func:`psp3_pin.kinematics.direct_kinematics`).

    Returns:
        the condition numbers, inf where the rate system is singular (as in the maps).
    """
    return _conditions(params, arm_vectors(params, np.asarray(pose.rotation)),
                       np.asarray(pose.angles), np.asarray(pose.b))


def _conditions(params: Psp3Params, u: np.ndarray, angles: np.ndarray, b: np.ndarray
                ) -> np.ndarray:
    """Condition number of the map da -> (dz, r dtheta, r dphi) of solved samples, (N,).

    inf where :func:`psp3_pin.kinematics.rates_from_actuated` would raise
    SingularConfiguration: ``|cos phi| <= 1 / CONDITION_THRESHOLD`` or the 9x9 system's
    condition number above the threshold.
    """
    threshold = kin.CONDITION_THRESHOLD
    n = b.shape[0]
    cond = np.full(n, np.inf)
    regular = np.abs(np.cos(angles[:, 1])) > 1.0 / threshold
    unsure = regular & ~(_cond9_bound(params, b) <= 0.5 * threshold)
    if np.any(unsure):  # rare: near the edge of the workspace; the SVD decides, as in kin
        sv = np.linalg.svd(_rate_matrix(u[unsure], b[unsure]), compute_uv=False)
        c9 = np.where(sv[:, -1] > 0.0, sv[:, 0] / np.maximum(sv[:, -1], 1e-300), np.inf)
        regular[unsure] = c9 <= threshold
    idx = np.flatnonzero(regular)
    if idx.size == 0:
        return cond
    rhs = np.zeros((idx.size, 9, 3))
    rhs[:, (2, 5, 8), (0, 1, 2)] = 1.0  # column k: da = unit vector k
    vel = np.linalg.solve(_rate_matrix(u[idx], b[idx]), rhs)
    # angle rates from omega = E (dtheta, dphi, dlambda), E of kin.angular_velocity_matrix
    th, ph = angles[idx, 0, None], angles[idx, 1, None]
    ct, st, cp, sp = np.cos(th), np.sin(th), np.cos(ph), np.sin(ph)
    wx, wy, wz = vel[:, 3, :], vel[:, 4, :], vel[:, 5, :]
    dphi = ct * wy + st * wz
    dtheta = wx - sp * (ct * wz - st * wy) / cp
    radius = float(np.mean(params.rail_radii))
    jac = np.stack([vel[:, 2, :], radius * dtheta, radius * dphi], axis=1)
    cond[idx] = np.linalg.cond(jac)
    return cond


# ------------------------------------------------------------------------------- the maps


def _check_progress(progress: object) -> None:
    callable_or_none("progress", progress, "progress(done: int)")


def _axis(value: object, name: str, default: Callable[[], np.ndarray]) -> np.ndarray:
    if value is None:
        return default()
    try:
        arr = np.atleast_1d(np.asarray(value, dtype=float))
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.ndim != 1 or arr.size == 0 or not np.all(np.isfinite(arr)):
        raise InvalidParameter(name, value, "expected a non-empty 1-D array of finite values")
    return arr


def _check_resolution(resolution: object) -> int:
    return integer("resolution", resolution, 1)


def _map(params: Psp3Params, names: tuple[str, str, str], axes: Sequence[np.ndarray],
         solve: Callable[[Psp3Params, np.ndarray], tuple[np.ndarray, ...]],
         progress: Progress | None) -> WorkspaceMap:
    """Evaluate the grid ``axes`` (ij order) chunk by chunk."""
    shape = tuple(len(ax) for ax in axes)
    total = math.prod(shape)
    reachable = np.zeros(total, dtype=bool)
    margin = np.full(total, -np.inf)
    cond = np.full(total, np.inf)
    for start in range(0, total, CHUNK):
        stop = min(start + CHUNK, total)
        index = np.unravel_index(np.arange(start, stop), shape)
        values = np.stack([ax[i] for ax, i in zip(axes, index, strict=True)], axis=1)
        with np.errstate(all="ignore"):  # unsolvable samples are masked out, not raised
            solved, a, u, angles, b = solve(params, values)
            k = np.flatnonzero(solved)
            if k.size:
                m = _margins(params, a[k], b[k], angles[k])
                margin[start + k] = m
                reachable[start + k] = m >= 0.0
                cond[start + k] = _conditions(params, u[k], angles[k], b[k])
        if progress is not None:
            progress(stop - start)
    return WorkspaceMap(names, tuple(axes), reachable.reshape(shape), margin.reshape(shape),
                        cond.reshape(shape), params)


def task_space_map(params: Psp3Params | None = None, *, z: np.ndarray | None = None,
                   theta: np.ndarray | None = None, phi: np.ndarray | None = None,
                   resolution: int = 21, tilt_max: float = np.radians(40.0),
                   progress: Progress | None = None) -> WorkspaceMap:
    """Reachability, margins and conditioning over a grid of (z, theta, phi).

    Args:
        params: the robot; default the seed parameters.
        z: heights of P, shape (n0,) [m]; default ``resolution`` values over the actuator
            stroke.
        theta, phi: tilts, shapes (n1,), (n2,) [rad]; default ``resolution`` values in
            [-tilt_max, tilt_max].
        resolution: default number of samples per axis (an integer >= 1).
        tilt_max: default tilt range [rad] (finite, >= 0).
        progress: optional callback, called after each chunk of at most :data:`CHUNK` samples
            with the number of samples of that chunk (the calls sum to n0 n1 n2), e.g.
            ``tqdm(total=n0 * n1 * n2).update``.

    Returns:
        the map, with arrays of shape (n0, n1, n2) over ``names = ("z", "theta", "phi")``.

    Raises:
        InvalidParameter: ``resolution``, ``tilt_max`` or an axis is invalid (a NaN, not 1-D
            or empty), or ``progress`` is not callable.
    """
    _check_progress(progress)
    params = params or Psp3Params()
    n = _check_resolution(resolution)
    if not (np.isscalar(tilt_max) and np.isfinite(tilt_max) and tilt_max >= 0.0):
        raise InvalidParameter("tilt_max", tilt_max, "expected a finite angle >= 0 [rad]")
    lo, hi = params.a_limits

    def tilts() -> np.ndarray:
        return np.linspace(-tilt_max, tilt_max, n)

    axes = (_axis(z, "z", lambda: np.linspace(lo, hi, n)), _axis(theta, "theta", tilts),
            _axis(phi, "phi", tilts))
    return _map(params, ("z", "theta", "phi"), axes, _task_poses, progress)


def actuator_space_map(params: Psp3Params | None = None, *, a1: np.ndarray | None = None,
                       a2: np.ndarray | None = None, a3: np.ndarray | None = None,
                       resolution: int = 15, progress: Progress | None = None
                       ) -> WorkspaceMap:
    """Reachability, margins and conditioning over a grid of actuator positions (a1, a2, a3).

    Args:
        params: the robot; default the seed parameters.
        a1, a2, a3: actuator positions, shapes (n0,), (n1,), (n2,) [m]; default
            ``resolution`` values over each actuator's stroke.
        resolution: default number of samples per axis (an integer >= 1).
        progress: optional callback, called after each chunk of at most :data:`CHUNK` samples
            with the number of samples of that chunk (the calls sum to n0 n1 n2).

    Returns:
        the map, with arrays of shape (n0, n1, n2) over ``names = ("a1", "a2", "a3")``.

    Raises:
        InvalidParameter: ``resolution`` or an axis is invalid, or ``progress`` is not
            callable.
    """
    _check_progress(progress)
    params = params or Psp3Params()
    n = _check_resolution(resolution)
    lo, hi = params.a_limits
    axes = tuple(_axis(g, name, lambda: np.linspace(lo, hi, n))
                 for g, name in ((a1, "a1"), (a2, "a2"), (a3, "a3")))
    return _map(params, ("a1", "a2", "a3"), axes, _actuator_poses, progress)
