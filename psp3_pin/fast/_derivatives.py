"""Compiled derivatives of the 3-PSP's inverse dynamics (private), by the complex step.

d tau / d a_j, d tau / d da_j and d tau / d dda_j of :func:`._dynamics.inverse_one`, each
column from one evaluation of the same kernels on complex numbers: with x + i h e_j,
Im tau(x + i h e_j) / h = d tau / d x_j + O(h^2), and no difference of nearby values is taken,
so at h = :data:`STEP` the result is exact to rounding (the kernels are real-analytic on the
workspace: products, quotients and square roots of positive numbers, and linear solves).

Why the complex step and not hand-differentiated kernels: numba compiles the kernels of
:mod:`._pose`, :mod:`._linalg` and :mod:`._dynamics` (the rate matrix, its LU, the velocity
and acceleration solves, the forces) once more for complex arguments by itself, so the
derivatives are those of the very code that computes the forces and cannot drift from it.
Only the pose needs a complex twin, :func:`pose_c` (``cmath.sqrt``, no branches on the
values: the real kernel has already checked the sample and chosen the pivots' branch).

The forces are affine in dda and quadratic in da (at fixed a), so those six directions need
no complex step: d tau / d dda is the joint-space inertia I = m_s 1 + J^T diag(m_p 1, I_w) J
(J the velocity map of the platform, as in the forward dynamics), and without gravity the
central difference of the quadratic velocity terms is exact for any step (real arithmetic on
the real pose and LU); each direction in a needs its own complex pose and LU.
"""

from __future__ import annotations

import cmath
import math

from numba import njit

from ._dynamics import _forces, inverse_one
from ._linalg import _lu
from ._pose import _rate_matrix, _velocities, place, triangle
from .layout import BC0, MP, MS, NONFINITE, NWORK, OK, V0, W_S, W_T, W_X

_CACHE = True  # numba caches the compiled kernels on disk beside this file

#: The imaginary step [m, m/s or m/s^2]: tiny, so that O(h^2) is far below rounding.
STEP = 1e-20


@njit(cache=_CACHE, error_model="numpy")
def pose_c(par, a, w):
    """The pose of :func:`._pose.pose` (S, P, b, R) for complex ``a`` into the complex w.

    No checks: the real kernel has accepted the real part of the sample.
    """
    for i in range(3):
        w[W_S + 3 * i] = par[V0 + 3 * i]
        w[W_S + 3 * i + 1] = par[V0 + 3 * i + 1]
        w[W_S + 3 * i + 2] = par[V0 + 3 * i + 2] + a[i]
    e1x, e1y, e1z, e2x, e2y, e2z, e3x, e3y, e3z, nx, ny, nz = triangle(w)
    area2 = cmath.sqrt(nx * nx + ny * ny + nz * nz)
    nx, ny, nz = nx / area2, ny / area2, nz / area2
    d0 = e1x * e2x + e1y * e2y + e1z * e2z
    d1 = -(e1x * e3x + e1y * e3y + e1z * e3z)
    d2 = e2x * e3x + e2y * e3y + e2z * e3z
    w0 = 1.0 / (d0 / area2 - par[BC0])
    w1 = 1.0 / (d1 / area2 - par[BC0 + 1])
    w2 = 1.0 / (d2 / area2 - par[BC0 + 2])
    place(par, w, w0, w1, w2, nx, ny, nz)


@njit(cache=_CACHE, error_model="numpy")
def derivatives_one(pars, a, da, dda, out, w, ipiv, wz, rs):
    """The derivatives of one sample's forces into out (3, 3, 3).

    out[m, i, j] = d tau_i / d x_j with x = a, da, dda for m = 0, 1, 2. ``pars`` holds the
    parameter vector and the same without gravity (2, NPAR); ``w`` is the real work buffer,
    ``ipiv`` the pivots (18: real, complex), ``wz`` the complex work buffer (NWORK + 12: the
    buffer, then 4 complex 3-vectors), ``rs`` real scratch (10, 3). Returns a status code, the
    same as :func:`._dynamics.inverse_one`'s for the sample.
    """
    par, par0 = pars[0], pars[1]
    piv, pivc = ipiv[:9], ipiv[9:]
    v, zero, tp, tm = rs[0], rs[1], rs[2], rs[3]
    st = inverse_one(par, a, da, dda, tp, w, piv)
    if st != OK:
        return st
    # dda: I = m_s 1 + J^T diag(m_p 1, I_w) J, J the velocity map of (dP, omega) (eq. 33);
    # I_w = R I_p R^T is in the work buffer from the forces just computed
    for j in range(3):
        v[:] = 0.0
        v[j] = 1.0
        _velocities(w, piv, v)
        for r in range(6):
            rs[4 + r, j] = w[W_X + r]
    iw = W_T + 3
    ms, mp = par[MS], par[MP]
    for r in range(3):
        for c in range(r, 3):
            s = mp * (rs[4, r] * rs[4, c] + rs[5, r] * rs[5, c] + rs[6, r] * rs[6, c])
            for p in range(3):
                for q in range(3):
                    s += rs[7 + p, r] * w[iw + 3 * p + q] * rs[7 + q, c]
            if r == c:
                s += ms
            out[2, r, c] = s
            out[2, c, r] = s
    # da: without gravity and at dda = 0 the forces are Q(da), quadratic, so
    # dQ/dda e_j = (Q(da + s e_j) - Q(da - s e_j)) / (2 s) exactly for every s
    sc = 1.0
    for j in range(3):
        zero[j] = 0.0
        sc = max(sc, abs(da[j]))
    for j in range(3):
        v[:] = da
        v[j] = da[j] + sc
        _forces(par0, v, zero, w, piv, tp)
        v[j] = da[j] - sc
        _forces(par0, v, zero, w, piv, tm)
        for i in range(3):
            out[1, i, j] = (tp[i] - tm[i]) / (2.0 * sc)
    # a: one complex pose and LU per direction
    wc = wz[:NWORK]
    xc, yc, zc, tau = wz[NWORK:NWORK + 3], wz[NWORK + 3:NWORK + 6], wz[NWORK + 6:NWORK + 9], \
        wz[NWORK + 9:NWORK + 12]
    h = STEP
    for i in range(3):
        xc[i] = a[i]
        yc[i] = da[i]
        zc[i] = dda[i]
    for j in range(3):
        xc[j] = a[j] + 1j * h
        pose_c(par, xc, wc)
        _rate_matrix(par, wc)
        _lu(wc, pivc, 6)
        _forces(par, yc, zc, wc, pivc, tau)
        xc[j] = a[j]
        for i in range(3):
            out[0, i, j] = tau[i].imag / h
    for m in range(3):
        for i in range(3):
            for j in range(3):
                if not math.isfinite(out[m, i, j]):
                    return NONFINITE
    return OK


@njit(cache=_CACHE, error_model="numpy")
def derivatives_batch(pars, a, da, dda, out, w, ipiv, wz, rs):
    """Loop of :func:`derivatives_one` over N samples (out (N, 3, 3, 3)).

    Returns the first failing index or -1 (status in w[NWORK - 1]).
    """
    for k in range(a.shape[0]):
        st = derivatives_one(pars, a[k], da[k], dda[k], out[k], w, ipiv, wz, rs)
        if st != OK:
            w[NWORK - 1] = st
            return k
    return -1
