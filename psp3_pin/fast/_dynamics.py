"""Compiled NOC dynamics of the 3-PSP (private): inverse and forward dynamics per sample.

The paper's method restricted to the bodies that carry mass (the three sliders and the
platform; the spherical links and collars are massless):

- forces (eq. 27-30 with T restricted to the massive bodies): the platform's inertia wrench
  (f, n) = (m_p (ddP - g), I_w domega + omega x I_w omega) enters through one transposed solve
  with the rate matrix A (see :func:`_forces`), and each slider adds m_s (dda_i - g_z);
- forward dynamics (eq. 33): I = m_s 1 + J^T diag(m_p 1, I_w) J, J the Jacobian of
  (dP, omega) in da, and the bias is the inverse dynamics at dda = 0.

The inverse dynamics allocates nothing per sample (the forward dynamics allocates a few 3x3
arrays). Status codes (0 = success, :mod:`.layout`) are turned into errors by
:class:`psp3_pin.fast.FastDynamics`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ._linalg import _solve_t
from ._pose import _accelerations, _prepare, _velocities
from .layout import (
    G0,
    IP0,
    MP,
    MS,
    NONFINITE,
    NWORK,
    OK,
    SINGULAR,
    W_B,
    W_C,
    W_R,
    W_T,
    W_U,
    W_X,
    W_Y,
)

_CACHE = True  # numba caches the compiled kernels on disk beside this file


@njit(cache=_CACHE, error_model="numpy")
def _world_inertia(par, w, out0):
    """I_w = R I_p R^T (row-major 3x3 at w[out0:out0+9])."""
    for r in range(3):
        for c in range(3):
            s = 0.0
            for k in range(3):
                rk = w[W_R + 3 * r + k]
                for m in range(3):
                    s += rk * par[IP0 + 3 * k + m] * w[W_R + 3 * c + m]
            w[out0 + 3 * r + c] = s


@njit(cache=_CACHE, error_model="numpy")
def _forces(par, da, dda, w, piv, tau):
    """Forces of a prepared sample (pose and the LU of the reduced matrix done).

    With the platform wrench (f, n), the power f . dP + n . omega equals
    f_z da_1 + d . y with y = A^-1 r(da) and d = [n - b_1 u_1 x f; -u_1 . f; 0; 0], so the
    generalized forces are f_z e_1 + R_a^T A^-T d (r = R_a da has (da_2 - da_1) z and
    (da_3 - da_1) z).
    """
    _velocities(w, piv, da)
    _accelerations(w, piv, dda)
    iw = W_T + 3  # scratch for I_w: W_T+3 .. W_T+11
    _world_inertia(par, w, iw)
    mp = par[MP]
    om, dom = W_X + 3, W_Y + 3
    fx = mp * (w[W_Y] - par[G0])
    fy = mp * (w[W_Y + 1] - par[G0 + 1])
    fz = mp * (w[W_Y + 2] - par[G0 + 2])
    iom0 = w[iw] * w[om] + w[iw + 1] * w[om + 1] + w[iw + 2] * w[om + 2]
    iom1 = w[iw + 3] * w[om] + w[iw + 4] * w[om + 1] + w[iw + 5] * w[om + 2]
    iom2 = w[iw + 6] * w[om] + w[iw + 7] * w[om + 1] + w[iw + 8] * w[om + 2]
    ox, oy, oz = w[om], w[om + 1], w[om + 2]
    n0 = (w[iw] * w[dom] + w[iw + 1] * w[dom + 1] + w[iw + 2] * w[dom + 2]
          + oy * iom2 - oz * iom1)
    n1 = (w[iw + 3] * w[dom] + w[iw + 4] * w[dom + 1] + w[iw + 5] * w[dom + 2]
          + oz * iom0 - ox * iom2)
    n2 = (w[iw + 6] * w[dom] + w[iw + 7] * w[dom + 1] + w[iw + 8] * w[dom + 2]
          + ox * iom1 - oy * iom0)
    b1 = w[W_B]
    u0, u1, u2 = w[W_U], w[W_U + 1], w[W_U + 2]
    d0 = W_C
    w[d0] = n0 - b1 * (u1 * fz - u2 * fy)
    w[d0 + 1] = n1 - b1 * (u2 * fx - u0 * fz)
    w[d0 + 2] = n2 - b1 * (u0 * fy - u1 * fx)
    w[d0 + 3] = -(u0 * fx + u1 * fy + u2 * fz)
    w[d0 + 4] = 0.0
    w[d0 + 5] = 0.0
    _solve_t(w, piv, d0, 6)
    s2, s5 = w[d0 + 2], w[d0 + 5]
    ms, gz = par[MS], par[G0 + 2]
    tau[0] = fz - s2 - s5 + ms * (dda[0] - gz)
    tau[1] = s2 + ms * (dda[1] - gz)
    tau[2] = s5 + ms * (dda[2] - gz)


@njit(cache=_CACHE, error_model="numpy")
def inverse_one(par, a, da, dda, tau, w, piv):
    """Actuator forces of one sample into tau (3,); returns a status code."""
    for i in range(3):
        if not (math.isfinite(da[i]) and math.isfinite(dda[i])):
            return NONFINITE
    st = _prepare(par, a, w, piv)
    if st != OK:
        return st
    _forces(par, da, dda, w, piv, tau)
    for i in range(3):
        if not math.isfinite(tau[i]):
            return NONFINITE
    return OK


@njit(cache=_CACHE, error_model="numpy")
def forward_one(par, a, da, f, dda, w, piv):
    """Actuator accelerations under forces f (3,) into dda (3,); returns a status code."""
    for i in range(3):
        if not (math.isfinite(da[i]) and math.isfinite(f[i])):
            return NONFINITE
    st = _prepare(par, a, w, piv)
    if st != OK:
        return st
    zero = np.zeros(3)
    bias = np.empty(3)
    _forces(par, da, zero, w, piv, bias)
    b0, b1, b2 = f[0] - bias[0], f[1] - bias[1], f[2] - bias[2]
    # J (6x3): columns G^-1 B e_k, first six rows; stored after W_X, W_Y reuse
    J = np.empty((6, 3))
    unit = np.zeros(3)
    for k in range(3):
        unit[:] = 0.0
        unit[k] = 1.0
        _velocities(w, piv, unit)
        for r in range(6):
            J[r, k] = w[W_X + r]
    iw = W_T + 3
    ms, mp = par[MS], par[MP]
    m = np.empty((3, 3))
    for r in range(3):
        for s in range(3):
            v = mp * (J[0, r] * J[0, s] + J[1, r] * J[1, s] + J[2, r] * J[2, s])
            for c in range(3):
                for d in range(3):
                    v += J[3 + c, r] * w[iw + 3 * c + d] * J[3 + d, s]
            m[r, s] = v + (ms if r == s else 0.0)
    # Cholesky of the 3x3 (symmetric positive definite when the masses are positive)
    l00 = m[0, 0]
    if not l00 > 0.0:
        return SINGULAR
    l00 = math.sqrt(l00)
    l10, l20 = m[1, 0] / l00, m[2, 0] / l00
    l11 = m[1, 1] - l10 * l10
    if not l11 > 0.0:
        return SINGULAR
    l11 = math.sqrt(l11)
    l21 = (m[2, 1] - l20 * l10) / l11
    l22 = m[2, 2] - l20 * l20 - l21 * l21
    if not l22 > 0.0:
        return SINGULAR
    l22 = math.sqrt(l22)
    y0 = b0 / l00
    y1 = (b1 - l10 * y0) / l11
    y2 = (b2 - l20 * y0 - l21 * y1) / l22
    dda[2] = y2 / l22
    dda[1] = (y1 - l21 * dda[2]) / l11
    dda[0] = (y0 - l10 * dda[1] - l20 * dda[2]) / l00
    for i in range(3):
        if not math.isfinite(dda[i]):
            return NONFINITE
    return OK


@njit(cache=_CACHE, error_model="numpy")
def inverse_batch(par, a, da, dda, tau, w, piv):
    """Loop of :func:`inverse_one` over N samples; returns the first failing index or -1."""
    for k in range(a.shape[0]):
        st = inverse_one(par, a[k], da[k], dda[k], tau[k], w, piv)
        if st != OK:
            w[NWORK - 1] = st
            return k
    return -1


@njit(cache=_CACHE, error_model="numpy")
def forward_batch(par, a, da, f, dda, w, piv):
    """Loop of :func:`forward_one` over N samples; returns the first failing index or -1."""
    for k in range(a.shape[0]):
        st = forward_one(par, a[k], da[k], f[k], dda[k], w, piv)
        if st != OK:
            w[NWORK - 1] = st
            return k
    return -1


@njit(cache=_CACHE, parallel=True, error_model="numpy")
def inverse_batch_parallel(par, a, da, dda, tau, status):
    """:func:`inverse_one` over N samples on all cores, in chunks; per-sample status codes."""
    n = a.shape[0]
    chunk = 512
    for c in prange((n + chunk - 1) // chunk):
        w = np.empty(NWORK)
        piv = np.empty(9, dtype=np.int64)
        for k in range(c * chunk, min(n, (c + 1) * chunk)):
            status[k] = inverse_one(par, a[k], da[k], dda[k], tau[k], w, piv)


@njit(cache=_CACHE, parallel=True, error_model="numpy")
def forward_batch_parallel(par, a, da, f, dda, status):
    """:func:`forward_one` over N samples on all cores, in chunks; per-sample status codes."""
    n = a.shape[0]
    chunk = 512
    for c in prange((n + chunk - 1) // chunk):
        w = np.empty(NWORK)
        piv = np.empty(9, dtype=np.int64)
        for k in range(c * chunk, min(n, (c + 1) * chunk)):
            status[k] = forward_one(par, a[k], da[k], f[k], dda[k], w, piv)
