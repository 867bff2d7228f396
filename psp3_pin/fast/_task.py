"""Compiled kernel of task-space motions (private): a, da, dda from (z, theta, phi) and rates.

Plain scalar code compiled by numba, one sample at a time, for
(the parameter layout is in :mod:`psp3_pin.fast.layout`, ``P_*``)
:class:`~psp3_pin.trajectories.task.TaskSpaceMotion`. The maths is that of the reference
:func:`psp3_pin.kinematics.inverse_kinematics` (P is the generalized isogonic point of the planar
triangle W_i = Q2^-1 V_i,xy) and :func:`psp3_pin.kinematics.rates_from_task` (the differentiated
closure dP + db_i u_i + b_i omega x u_i - da_i z = 0, a 9x9 system in (dx, dy, dlambda, db, da),
solved once for the velocities and once for the accelerations), in the same order of
operations where that is cheap, so that the results agree to rounding.

The kernel is a *filter*: it accepts a sample only when every check of the reference code
passes with a margin (limits, closure residual, isogonic point, |cos phi|, magnitudes), and
when the condition number of the 9x9 rate system is certified below the reference threshold
by the bound cond_2(M) <= |M|_F |M^-1|_F <= 9 cond_2(M) (M^-1 from the LU factors). Any other
sample gets a non-zero status and is re-evaluated by the reference code, which computes the
exact condition number (an SVD) and raises the documented error, if any.

Laws: rows (kind, 4 coefficients) with kind ``LAW_SINE`` (offset, amplitude, omega, phase) or
``LAW_QUINTIC`` (start, goal, duration, unused), evaluated in the kernel by :func:`state_at` as
:class:`~psp3_pin.trajectories.laws.Sine` and :class:`~psp3_pin.trajectories.laws.QuinticScalar`
do.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .layout import (  # noqa: F401 (numba reads these module constants when compiling)
    LAW_QUINTIC,
    LAW_SINE,
    P_AL1,
    P_COND,
    P_COT,
    P_E,
    P_LIM,
    P_MAG,
    P_V,
    REFER,
    TASK_NWORK,
    TASK_OK,
)

OK, NWORK = TASK_OK, TASK_NWORK
_CACHE = True  # numba caches the compiled kernels on disk beside this file


@njit(cache=_CACHE, error_model="numpy")
def _lu(g, piv):
    """In-place LU with partial pivoting of the 9x9 matrix g; False if a pivot is zero."""
    for k in range(9):
        p = k
        best = abs(g[k, k])
        for r in range(k + 1, 9):
            v = abs(g[r, k])
            if v > best:
                best, p = v, r
        piv[k] = p
        if best == 0.0:
            return False
        if p != k:
            for c in range(9):
                g[k, c], g[p, c] = g[p, c], g[k, c]
        for r in range(k + 1, 9):
            f = g[r, k] / g[k, k]
            g[r, k] = f
            if f != 0.0:
                for c in range(k + 1, 9):
                    g[r, c] -= f * g[k, c]
    return True


@njit(cache=_CACHE, error_model="numpy")
def _solve(g, piv, x):
    """Solve M x = rhs in place, with g, piv the LU factors of M."""
    for k in range(9):
        p = piv[k]
        if p != k:
            x[k], x[p] = x[p], x[k]
    for r in range(9):
        s = x[r]
        for c in range(r):
            s -= g[r, c] * x[c]
        x[r] = s
    for r in range(8, -1, -1):
        s = x[r]
        for c in range(r + 1, 9):
            s -= g[r, c] * x[c]
        x[r] = s / g[r, r]


#: |L^-1|_F for any unit lower-triangular 9x9 L with |l_ij| <= 1 (partial pivoting), from
#: |(L^-1)_ij| <= 2^(i - j - 1): sqrt(9 + sum_k (9 - k) 4^(k - 1)) for k = 1..8.
L_INV_FRO = math.sqrt(9.0 + sum((9 - k) * 4.0 ** (k - 1) for k in range(1, 9)))


@njit(cache=_CACHE, error_model="numpy")
def _upper_inverse_fro2(g, y):
    """|U^-1|_F^2 for the upper-triangular factor U in g (back substitution per column)."""
    tot = 0.0
    for j in range(9):
        y[j] = 1.0 / g[j, j]
        tot += y[j] * y[j]
        for r in range(j - 1, -1, -1):
            s = 0.0
            for c in range(r + 1, j + 1):
                s -= g[r, c] * y[c]
            y[r] = s / g[r, r]
            tot += y[r] * y[r]
    return tot


@njit(cache=_CACHE, error_model="numpy")
def _inverse_fro2(g, piv, x):
    """|M^-1|_F^2 from the LU factors of M (nine solves with the unit vectors)."""
    tot = 0.0
    for j in range(9):
        for k in range(9):
            x[k] = 0.0
        x[j] = 1.0
        _solve(g, piv, x)
        for k in range(9):
            tot += x[k] * x[k]
    return tot


@njit(cache=_CACHE, error_model="numpy")
def _cross(ax, ay, az, bx, by, bz):
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@njit(cache=_CACHE, error_model="numpy")
def task_one(par, v, check, out, g, piv, x, bu):
    """a, da, dda (out (9,)) of one sample v = (z, th, ph, dz, dth, dph, ddz, ddth, ddph).

    Work: g (9, 9), piv (9,) int64, x (9,), bu (4, 3). Returns ``OK`` or ``REFER``.
    """
    for k in range(9):
        if not math.isfinite(v[k]):
            return REFER
    for k in range(3):
        if abs(v[k]) > par[P_MAG] or abs(v[3 + k]) > par[P_MAG + 1] \
                or abs(v[6 + k]) > par[P_MAG + 2]:
            return REFER
    z, th, ph = v[0], v[1], v[2]
    if not (abs(th) < 0.5 * math.pi and abs(ph) < 0.5 * math.pi):
        return REFER
    ct, st, cp, sp = math.cos(th), math.sin(th), math.cos(ph), math.sin(ph)
    if not abs(cp) > 2e-10:  # the reference refuses |cos phi| <= 1e-10 (E singular)
        return REFER
    # W_i = Q2^-1 V_i,xy, Q2^-1 = [[1 / cp, 0], [-st sp / (ct cp), 1 / ct]]
    i00, i10, i11 = 1.0 / cp, -st * sp / (ct * cp), 1.0 / ct
    wx0, wy0 = i00 * par[P_V], i10 * par[P_V] + i11 * par[P_V + 1]
    wx1, wy1 = i00 * par[P_V + 3], i10 * par[P_V + 3] + i11 * par[P_V + 4]
    wx2, wy2 = i00 * par[P_V + 6], i10 * par[P_V + 6] + i11 * par[P_V + 7]
    # the generalized isogonic point of W_1 W_2 W_3 (barycentric weights 1 / (cot A - cot beta))
    d12x, d12y, d13x, d13y = wx1 - wx0, wy1 - wy0, wx2 - wx0, wy2 - wy0
    d23x, d23y = wx2 - wx1, wy2 - wy1
    cr = d12x * d13y - d12y * d13x
    area2 = abs(cr)
    side2 = max(d12x * d12x + d12y * d12y, d13x * d13x + d13y * d13y, d23x * d23x + d23y * d23y)
    if not (cr > 0.0 and area2 > 2e-12 * side2):
        return REFER
    f0 = (d12x * d13x + d12y * d13y) / area2 - par[P_COT]
    f1 = -(d12x * d23x + d12y * d23y) / area2 - par[P_COT + 1]
    f2 = (d13x * d23x + d13y * d23y) / area2 - par[P_COT + 2]
    if not (f0 > 1e-10 and f1 > 1e-10 and f2 > 1e-10):
        return REFER
    f0, f1, f2 = 1.0 / f0, 1.0 / f1, 1.0 / f2
    tot = f0 + f1 + f2
    p0 = (f0 * wx0 + f1 * wx1 + f2 * wx2) / tot
    p1 = (f0 * wy0 + f1 * wy1 + f2 * wy2) / tot
    lam = math.atan2(wy0 - p1, wx0 - p0) - par[P_AL1]
    lam = math.atan2(math.sin(lam), math.cos(lam))
    px, py = cp * p0, st * sp * p0 + ct * p1
    cl, sl = math.cos(lam), math.sin(lam)
    # R = Rx(th) Ry(ph) Rz(lam)
    r00, r01, r02 = cp * cl, -cp * sl, sp
    r10, r11, r12 = ct * sl + st * sp * cl, ct * cl - st * sp * sl, -st * cp
    r20, r21, r22 = st * sl - ct * sp * cl, st * cl + ct * sp * sl, ct * cp
    bb, uu = bu[3], bu[0:3]  # b_i and the arm vectors u_i = R e_i (rows)
    err = 0.0
    for i in range(3):
        dx, dy = (wx0, wx1, wx2)[i] - p0, (wy0, wy1, wy2)[i] - p1
        b = math.sqrt(dx * dx + dy * dy)
        e0, e1, e2 = par[P_E + 3 * i], par[P_E + 3 * i + 1], par[P_E + 3 * i + 2]
        ux = r00 * e0 + r01 * e1 + r02 * e2
        uy = r10 * e0 + r11 * e1 + r12 * e2
        uz = r20 * e0 + r21 * e1 + r22 * e2
        a = z + b * uz
        rx = px + b * ux - par[P_V + 3 * i]
        ry = py + b * uy - par[P_V + 3 * i + 1]
        rz = z + b * uz - (par[P_V + 3 * i + 2] + a)
        err = max(err, math.sqrt(rx * rx + ry * ry + rz * rz))
        bb[i] = b
        uu[i, 0], uu[i, 1], uu[i, 2] = ux, uy, uz
        out[i] = a
        if check and not (par[P_LIM] <= a <= par[P_LIM + 1]
                          and par[P_LIM + 2] <= b <= par[P_LIM + 3]):
            return REFER
    if not err < 0.5e-9:  # the reference refuses a residual of 1e-9 m
        return REFER
    if check and not (abs(th) <= par[P_LIM + 4] and abs(ph) <= par[P_LIM + 4]
                      and abs(lam) <= par[P_LIM + 4]):
        return REFER
    # the rate system in the unknowns (dx, dy, dlam, db1..3, da1..3), and |M|_F^2
    e2x, e2y, e2z = sp, -st * cp, ct * cp  # E[:, 2] = Rx Ry z
    fro2 = 0.0
    for r in range(9):
        for c in range(9):
            g[r, c] = 0.0
    for i in range(3):
        cx, cy, cz = _cross(e2x, e2y, e2z, uu[i, 0], uu[i, 1], uu[i, 2])
        for r in range(3):
            row = 3 * i + r
            if r < 2:
                g[row, r] = 1.0
            else:
                g[row, 6 + i] = -1.0
            g[row, 2] = bb[i] * (cx, cy, cz)[r]
            g[row, 3 + i] = uu[i, r]
            fro2 += 1.0 + g[row, 2] * g[row, 2] + uu[i, r] * uu[i, r]
    if not _lu(g, piv):
        return REFER
    # cond_2(M) <= |M|_F |M^-1|_F <= |M|_F |U^-1|_F |L^-1|_F: the cheap bound first, then
    # |M^-1|_F itself; certified well below the threshold, or refer to the reference's SVD
    if not math.sqrt(fro2 * _upper_inverse_fro2(g, x)) * L_INV_FRO <= par[P_COND] \
            and not math.sqrt(fro2 * _inverse_fro2(g, piv, x)) <= par[P_COND]:
        return REFER
    dz, dth, dph = v[3], v[4], v[5]
    okx, oky, okz = dth, ct * dph, st * dph  # E[:, 0] dth + E[:, 1] dph
    for i in range(3):
        kx, ky, kz = _cross(okx, oky, okz, uu[i, 0], uu[i, 1], uu[i, 2])
        x[3 * i], x[3 * i + 1], x[3 * i + 2] = -bb[i] * kx, -bb[i] * ky, -bb[i] * kz - dz
    _solve(g, piv, x)
    dlam = x[2]
    db0, db1, db2 = x[3], x[4], x[5]
    out[3], out[4], out[5] = x[6], x[7], x[8]
    ox, oy, oz = dth + sp * dlam, ct * dph + e2y * dlam, st * dph + e2z * dlam
    ddz, ddth, ddph = v[6], v[7], v[8]
    # dE/dt (dtheta, dphi) applied to the angle rates
    de11, de21, de02 = -st * dth, ct * dth, cp * dph
    de12, de22 = -ct * cp * dth + st * sp * dph, -st * cp * dth - ct * sp * dph
    kx = ddth + de02 * dlam
    ky = ct * ddph + (de11 * dph + de12 * dlam)
    kz = st * ddph + (de21 * dph + de22 * dlam)
    for i in range(3):
        ux, uy, uz = uu[i, 0], uu[i, 1], uu[i, 2]
        b, db = bb[i], (db0, db1, db2)[i]
        tx, ty, tz = _cross(ox, oy, oz, ux, uy, uz)
        ttx, tty, ttz = _cross(ox, oy, oz, tx, ty, tz)
        kux, kuy, kuz = _cross(kx, ky, kz, ux, uy, uz)
        x[3 * i] = -b * kux - 2.0 * db * tx - b * ttx
        x[3 * i + 1] = -b * kuy - 2.0 * db * ty - b * tty
        x[3 * i + 2] = -b * kuz - 2.0 * db * tz - b * ttz - ddz
    _solve(g, piv, x)
    out[6], out[7], out[8] = x[6], x[7], x[8]
    for k in range(9):
        if not math.isfinite(out[k]):
            return REFER
    return OK


@njit(cache=_CACHE, error_model="numpy")
def _split(w):
    """The work buffer w (NWORK,) as v (9,), g (9, 9), x (9,) and bu (4, 3)."""
    return w[0:9], w[9:90].reshape((9, 9)), w[90:99], w[99:111].reshape((4, 3))


@njit(cache=_CACHE, error_model="numpy")
def task_batch(par, vals, check, a, da, dda, status):
    """:func:`task_one` over the columns of vals (9, m) into a, da, dda (m, 3); status (m,)."""
    v, g, x, bu = _split(np.empty(NWORK))
    piv = np.empty(9, dtype=np.int64)
    out = np.empty(9)
    for k in range(vals.shape[1]):
        for j in range(9):
            v[j] = vals[j, k]
        status[k] = task_one(par, v, check, out, g, piv, x, bu)
        for i in range(3):
            a[k, i], da[k, i], dda[k, i] = out[i], out[3 + i], out[6 + i]


@njit(cache=_CACHE, error_model="numpy")
def _law(c, t):
    """Value, rate and acceleration of a law coded by c = (kind, 4 coefficients)."""
    if c[0] == LAW_SINE:
        c = c[1:]
        arg = c[2] * t + c[3]
        sn, cs = math.sin(arg), math.cos(arg)
        return c[0] + c[1] * sn, c[1] * c[2] * cs, -c[1] * c[2] ** 2 * sn
    c = c[1:]
    s = min(max(t / c[2], 0.0), 1.0)
    delta = c[1] - c[0]
    p = s**3 * (10.0 + s * (-15.0 + 6.0 * s))
    dp = 30.0 * s**2 * (1.0 - s) ** 2 / c[2]
    ddp = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / c[2] ** 2
    return c[0] + delta * p, delta * dp, delta * ddp


@njit(cache=_CACHE, error_model="numpy")
def state_at(par, laws, t, check, out, w, piv):
    """:func:`task_one` at time t for the laws (3, 5) of z, theta, phi (see :func:`_law`).

    Work: w (NWORK,), piv (9,) int64.
    """
    v, g, x, bu = _split(w)
    for j in range(3):
        v[j], v[3 + j], v[6 + j] = _law(laws[j], t)
    return task_one(par, v, check, out, g, piv, x, bu)


@njit(cache=_CACHE, error_model="numpy")
def state_of(par, v, check, out, w, piv):
    """:func:`task_one` for the law values v (9,) (laws the kernel does not know)."""
    _, g, x, bu = _split(w)
    return task_one(par, v, check, out, g, piv, x, bu)
