"""Compiled closed-form kinematics of the 3-PSP (private): pose, limits and rates.

- direct kinematics: P is the generalized isogonic point of S_1 S_2 S_3 (barycentric weights
  1 / (cot A_i - cot beta_i)), b_i = |S_i - P|, R = [u_1, n x u_1, n] Rz(-alpha_1);
- rates: the differentiated closure dP + db_i u_i + b_i omega x u_i = da_i z (9 equations in
  x = (dP, omega, db)) is reduced to 6 by subtracting leg 1's equations from legs 2 and 3, which
  eliminates dP: A (omega, db) = r(da), a 6x6 system factorised once by LU with partial
  pivoting, then dP from leg 1. The acceleration level has the same A with the right-hand side
  built from dda_i z - 2 db_i omega x u_i - b_i omega x (omega x u_i);

The maths is that of :mod:`psp3_pin.kinematics`; the layouts are in :mod:`.layout`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import carray, cfunc, njit, types

from ._linalg import _dot3, _lu, _solve
from .layout import (
    BC0,
    CLOSURE,
    E0,
    FLIPPED,
    LIM0,
    LIMITS,
    NO_ISOGONIC,
    NONFINITE,
    NWORK,
    OK,
    PIVOT_RATIO,
    RZ0,
    SINGULAR,
    V0,
    W_ANG,
    W_B,
    W_C,
    W_G,
    W_P,
    W_R,
    W_S,
    W_T,
    W_U,
    W_X,
    W_Y,
)

_CACHE = True  # numba caches the compiled kernels on disk beside this file


@njit(cache=_CACHE, error_model="numpy", inline="always")
def triangle(w):
    """The sides e1 = S_2 - S_1, e2 = S_3 - S_1, e3 = S_3 - S_2 and e1 x e2, from the S_i in w.

    Real or complex (the complex-step derivatives use it too): 12 numbers, e1, e2, e3, n.
    """
    s = W_S
    e1x, e1y, e1z = w[s + 3] - w[s], w[s + 4] - w[s + 1], w[s + 5] - w[s + 2]
    e2x, e2y, e2z = w[s + 6] - w[s], w[s + 7] - w[s + 1], w[s + 8] - w[s + 2]
    e3x, e3y, e3z = w[s + 6] - w[s + 3], w[s + 7] - w[s + 4], w[s + 8] - w[s + 5]
    nx, ny, nz = e1y * e2z - e1z * e2y, e1z * e2x - e1x * e2z, e1x * e2y - e1y * e2x
    return e1x, e1y, e1z, e2x, e2y, e2z, e3x, e3y, e3z, nx, ny, nz


@njit(cache=_CACHE, error_model="numpy", inline="always")
def place(par, w, w0, w1, w2, nx, ny, nz):
    """P, b and R into w from the isogonic weights w_i and the unit normal n of the S_i.

    P = sum w_i S_i / sum w_i, b_i = |S_i - P|, R = [u, n x u, n] Rz(-alpha_1) with
    u = (S_1 - P) / b_1. Real or complex (``np.sqrt`` serves both).
    """
    s = W_S
    tot = w0 + w1 + w2
    for c in range(3):
        w[W_P + c] = (w0 * w[s + c] + w1 * w[s + 3 + c] + w2 * w[s + 6 + c]) / tot
    for i in range(3):
        dx = w[s + 3 * i] - w[W_P]
        dy = w[s + 3 * i + 1] - w[W_P + 1]
        dz = w[s + 3 * i + 2] - w[W_P + 2]
        w[W_B + i] = np.sqrt(dx * dx + dy * dy + dz * dz)
    ux = (w[s] - w[W_P]) / w[W_B]
    uy = (w[s + 1] - w[W_P + 1]) / w[W_B]
    uz = (w[s + 2] - w[W_P + 2]) / w[W_B]
    mx, my, mz = ny * uz - nz * uy, nz * ux - nx * uz, nx * uy - ny * ux
    for c in range(3):  # R = [u, m, n] Rz(-alpha_1)
        r0, r1, r2 = par[RZ0 + c], par[RZ0 + 3 + c], par[RZ0 + 6 + c]
        w[W_R + c] = ux * r0 + mx * r1 + nx * r2
        w[W_R + 3 + c] = uy * r0 + my * r1 + ny * r2
        w[W_R + 6 + c] = uz * r0 + mz * r1 + nz * r2


@njit(cache=_CACHE, error_model="numpy")
def pose(par, a, w):
    """Closed-form direct kinematics into w: P, R (row-major), b, S, angles; status code."""
    for i in range(3):
        if not (math.isfinite(a[i])):
            return NONFINITE
        w[W_S + 3 * i] = par[V0 + 3 * i]
        w[W_S + 3 * i + 1] = par[V0 + 3 * i + 1]
        w[W_S + 3 * i + 2] = par[V0 + 3 * i + 2] + a[i]
    s = W_S
    e1x, e1y, e1z, e2x, e2y, e2z, e3x, e3y, e3z, nx, ny, nz = triangle(w)
    area2 = math.sqrt(nx * nx + ny * ny + nz * nz)
    side2 = max(e1x * e1x + e1y * e1y + e1z * e1z,
                max(e2x * e2x + e2y * e2y + e2z * e2z, e3x * e3x + e3y * e3y + e3z * e3z))
    if not area2 > 1e-12 * side2:  # degenerate triangle, as in psp3_pin.kinematics
        return NO_ISOGONIC
    nx, ny, nz = nx / area2, ny / area2, nz / area2
    if not nz > 0.0:
        return FLIPPED
    # cot of the interior angles: dot / |cross| (|cross| = twice the area at every vertex)
    d0 = e1x * e2x + e1y * e2y + e1z * e2z
    d1 = -(e1x * e3x + e1y * e3y + e1z * e3z)
    d2 = e2x * e3x + e2y * e3y + e2z * e3z
    w0 = d0 / area2 - par[BC0]
    w1 = d1 / area2 - par[BC0 + 1]
    w2 = d2 / area2 - par[BC0 + 2]
    if not (w0 > 1e-12 and w1 > 1e-12 and w2 > 1e-12):  # same margin as kinematics.py
        return NO_ISOGONIC
    place(par, w, 1.0 / w0, 1.0 / w1, 1.0 / w2, nx, ny, nz)
    err = 0.0
    for i in range(3):
        for r in range(3):
            u = _dot3(w, W_R + 3 * r, par, E0 + 3 * i)
            err = max(err, abs(w[W_P + r] + w[W_B + i] * u - w[s + 3 * i + r]))
    if not err < 1e-9:
        return CLOSURE
    w[W_ANG + 1] = math.asin(min(1.0, max(-1.0, w[W_R + 2])))
    w[W_ANG] = math.atan2(-w[W_R + 5], w[W_R + 8])
    w[W_ANG + 2] = math.atan2(-w[W_R + 1], w[W_R])
    return OK


@njit(cache=_CACHE, error_model="numpy")
def within_limits(par, a, w):
    """Joint limits (already widened by the tolerance in par)."""
    lim = LIM0
    for i in range(3):
        if a[i] < par[lim] or a[i] > par[lim + 1]:
            return False
        b = w[W_B + i]
        if b < par[lim + 2] or b > par[lim + 3]:
            return False
        if abs(w[W_ANG + i]) > par[lim + 4]:
            return False
    return True


@njit(cache=_CACHE, error_model="numpy")
def _rate_matrix(par, w):
    """The reduced 6x6 rate matrix A (row-major at W_G) and the arm vectors U_i = R e_i.

    Leg i's differentiated closure is dP + db_i u_i - b_i [u_i]x omega = da_i z. Subtracting
    leg 1's from legs 2 and 3 eliminates dP: A (omega, db_1, db_2, db_3) = r with rows
    (-b_i [u_i]x + b_1 [u_1]x) omega - u_1 db_1 + u_i db_i for i = 2, 3; then
    dP = da_1 z + b_1 [u_1]x omega - u_1 db_1.
    """
    for k in range(36):
        w[W_G + k] = 0.0
    for i in range(3):
        for r in range(3):
            w[W_U + 3 * i + r] = _dot3(w, W_R + 3 * r, par, E0 + 3 * i)
    u10, u11, u12 = w[W_U], w[W_U + 1], w[W_U + 2]
    b1 = w[W_B]
    for m in range(2):
        i = m + 1
        u0, u1, u2 = w[W_U + 3 * i], w[W_U + 3 * i + 1], w[W_U + 3 * i + 2]
        bi = w[W_B + i]
        row = W_G + 6 * (3 * m)
        # -b_i [u_i]x + b_1 [u_1]x, with [u]x = [[0, -u2, u1], [u2, 0, -u0], [-u1, u0, 0]]
        w[row + 1] = bi * u2 - b1 * u12
        w[row + 2] = -bi * u1 + b1 * u11
        w[row + 6] = -bi * u2 + b1 * u12
        w[row + 8] = bi * u0 - b1 * u10
        w[row + 12] = bi * u1 - b1 * u11
        w[row + 13] = -bi * u0 + b1 * u10
        for r in range(3):
            w[row + 6 * r + 3] = -w[W_U + r]
            w[row + 6 * r + 3 + i] = w[W_U + 3 * i + r]


@njit(cache=_CACHE, error_model="numpy")
def _prepare(par, a, w, piv):
    """Pose, limits and the factorised rate matrix; status code."""
    st = pose(par, a, w)
    if st != OK:
        return st
    if not within_limits(par, a, w):
        return LIMITS
    _rate_matrix(par, w)
    ratio = _lu(w, piv, 6)
    w[W_T + 12] = ratio
    if not ratio > PIVOT_RATIO:
        return SINGULAR
    return OK


@njit(cache=_CACHE, error_model="numpy")
def _leg1(w, x0, y0, rhs0):
    """The platform rate dP (or ddP) at w[x0:x0+3]: rhs_1 + b_1 [u_1]x omega - u_1 db_1."""
    b1 = w[W_B]
    u0, u1, u2 = w[W_U], w[W_U + 1], w[W_U + 2]
    o0, o1, o2 = w[y0], w[y0 + 1], w[y0 + 2]
    db1 = w[y0 + 3]
    w[x0] = w[rhs0] + b1 * (u1 * o2 - u2 * o1) - u0 * db1
    w[x0 + 1] = w[rhs0 + 1] + b1 * (u2 * o0 - u0 * o2) - u1 * db1
    w[x0 + 2] = w[rhs0 + 2] + b1 * (u0 * o1 - u1 * o0) - u2 * db1


@njit(cache=_CACHE, error_model="numpy")
def _velocities(w, piv, da):
    """The velocities x = (dP, omega, db) at W_X for actuator rates da, by the reduced system."""
    r0 = W_C  # scratch: the 6-vector right-hand side, solved in place
    for k in range(6):
        w[r0 + k] = 0.0
    w[r0 + 2] = da[1] - da[0]
    w[r0 + 5] = da[2] - da[0]
    _solve(w, piv, r0, 6)
    w[W_T], w[W_T + 1], w[W_T + 2] = 0.0, 0.0, da[0]
    _leg1(w, W_X, r0, W_T)
    for k in range(6):
        w[W_X + 3 + k] = w[r0 + k]


@njit(cache=_CACHE, error_model="numpy")
def _accelerations(w, piv, dda):
    """The accelerations y = (ddP, domega, ddb) at W_Y, with the velocities x at W_X."""
    h0 = W_C  # h_i = dda_i z - 2 db_i omega x u_i - b_i omega x (omega x u_i), 9 entries
    ox, oy, oz = w[W_X + 3], w[W_X + 4], w[W_X + 5]
    for i in range(3):
        ux, uy, uz = w[W_U + 3 * i], w[W_U + 3 * i + 1], w[W_U + 3 * i + 2]
        tx, ty, tz = oy * uz - oz * uy, oz * ux - ox * uz, ox * uy - oy * ux
        ttx, tty, ttz = oy * tz - oz * ty, oz * tx - ox * tz, ox * ty - oy * tx
        dbi, bi = w[W_X + 6 + i], w[W_B + i]
        w[h0 + 3 * i] = -2.0 * dbi * tx - bi * ttx
        w[h0 + 3 * i + 1] = -2.0 * dbi * ty - bi * tty
        w[h0 + 3 * i + 2] = dda[i] - 2.0 * dbi * tz - bi * ttz
    r0 = W_Y + 3  # the reduced unknowns (domega, ddb) land in place at W_Y + 3
    for k in range(3):
        w[r0 + k] = w[h0 + 3 + k] - w[h0 + k]
        w[r0 + 3 + k] = w[h0 + 6 + k] - w[h0 + k]
    _solve(w, piv, r0, 6)
    _leg1(w, W_Y, r0, h0)


@njit(cache=_CACHE, error_model="numpy")
def pose_batch(par, a, out, w, check):
    """Direct kinematics of N samples into out (N, 18): P, R (9), b, angles.

    Returns the first failing index or -1 (status in w[NWORK - 1]).
    """
    for k in range(a.shape[0]):
        st = pose(par, a[k], w)
        if st == OK and check and not within_limits(par, a[k], w):
            st = LIMITS
        if st != OK:
            w[NWORK - 1] = st
            return k
        _pose_row(w, out[k], 0)
    return -1


@njit(cache=_CACHE, error_model="numpy", inline="always")
def _pose_row(w, dest, at):
    """The pose of work w into dest[at:at + 18]: P (3), R (9, row by row), b (3), angles."""
    for c in range(3):
        dest[at + c] = w[W_P + c]
        dest[at + 12 + c] = w[W_B + c]
        dest[at + 15 + c] = w[W_ANG + c]
    for c in range(9):
        dest[at + 3 + c] = w[W_R + c]


@njit(cache=_CACHE, error_model="numpy", inline="always")
def _quaternion_into(src, s0, dest, d0):
    """The unit quaternion (x, y, z, w), w >= 0, of a rotation into dest[d0:d0 + 4].

    The rotation is src[s0:s0 + 9] (3x3, row by row). Eigen's conversion
    (``pin.Quaternion(R)``: from the trace where it is positive, else from the largest
    diagonal entry), normalised: the arithmetic of :func:`psp3_pin._quaternion._quaternion`, term
    for term.
    """
    m00, m01, m02 = src[s0], src[s0 + 1], src[s0 + 2]
    m10, m11, m12 = src[s0 + 3], src[s0 + 4], src[s0 + 5]
    m20, m21, m22 = src[s0 + 6], src[s0 + 7], src[s0 + 8]
    trace = m00 + m11 + m22
    if trace > 0.0:
        t = math.sqrt(trace + 1.0)
        h = 0.5 / t
        x, y, z, w = (m21 - m12) * h, (m02 - m20) * h, (m10 - m01) * h, 0.5 * t
    else:
        i = 1 if m11 > m00 else 0
        if m22 > (m11 if i == 1 else m00):
            i = 2
        if i == 0:  # (i, j, k) = (0, 1, 2)
            t = math.sqrt(m00 - m11 - m22 + 1.0)
            h = 0.5 / t
            x, y, z = 0.5 * t, (m10 + m01) * h, (m20 + m02) * h
            w = (m21 - m12) * h
        elif i == 1:  # (1, 2, 0)
            t = math.sqrt(m11 - m22 - m00 + 1.0)
            h = 0.5 / t
            x, y, z = (m01 + m10) * h, 0.5 * t, (m21 + m12) * h
            w = (m02 - m20) * h
        else:  # (2, 0, 1)
            t = math.sqrt(m22 - m00 - m11 + 1.0)
            h = 0.5 / t
            x, y, z = (m02 + m20) * h, (m12 + m21) * h, 0.5 * t
            w = (m10 - m01) * h
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if w < 0.0:
        n = -n
    dest[d0] = x / n
    dest[d0 + 1] = y / n
    dest[d0 + 2] = z / n
    dest[d0 + 3] = w / n


@njit(cache=_CACHE, error_model="numpy")
def quaternion_rows(out, col, dest, at):
    """Unit quaternions (x, y, z, w), w >= 0, of the rotations in out into dest.

    Row k's rotation is out[k, col:col + 9] (3x3, row by row), its quaternion goes to
    dest[k, at:at + 4] (:func:`_quaternion_into`), for a batch of closed forms.
    """
    for k in range(out.shape[0]):
        _quaternion_into(out[k], col, dest[k], at)


#: the C signature of a native completion (``noc.Completion``'s ``native``):
#: long long f(const double *qa, double *q, const double *context)
NATIVE_SIGNATURE = types.int64(types.CPointer(types.float64), types.CPointer(types.float64),
                               types.CPointer(types.float64))


@cfunc(NATIVE_SIGNATURE, cache=_CACHE, error_model="numpy")
def complete_native(qa_ptr, q_ptr, context_ptr):
    """The closed form's q (nq,) of a (3,) for ``noc``'s compiled kernel: 0, or a failure.

    A failure returns its status (the kernel then hands the sample back to the Python path,
    which reports it). ``context`` is [nq, floating (1.0 or 0.0), n_par, par (n_par),
    gather (nq)]: the parameter vector of :func:`~psp3_pin.fast.layout.pack`, and for each
    entry of q its index in the buffer [a (3), P (3), R (9), b (3), angles (3), quaternion
    (4)] that ``Psp3._complete`` gathers from. Each call has its own work arrays
    (thread-safe).
    """
    head = carray(context_ptr, (3,))
    nq, floating, npar = int(head[0]), head[1] != 0.0, int(head[2])
    context = carray(context_ptr, (3 + npar + nq,))
    par = context[3:3 + npar]
    a = carray(qa_ptr, (3,))
    q = carray(q_ptr, (nq,))
    w = np.empty(NWORK)
    st = pose(par, a, w)
    if st == OK and not within_limits(par, a, w):
        st = LIMITS
    if st != OK:
        return st
    buf = np.empty(25)  # [a, the pose (_pose_row), the quaternion]
    for c in range(3):
        buf[c] = a[c]
    _pose_row(w, buf, 3)
    if floating:
        _quaternion_into(buf, 6, buf, 21)
    for i in range(nq):
        q[i] = buf[int(context[3 + npar + i])]
    return 0
