"""Generalized cross-validation of a cubic smoothing spline in O(n) per smoothing value.

The cubic smoothing spline g of samples y (n,) at t minimises

    sum_i (y_i - g(t_i))^2 + lam integral g''(u)^2 du

(scipy's ``make_smoothing_spline`` with unit weights has the same objective and the same
lam). In Reinsch's form (Green and Silverman, *Nonparametric Regression and Generalized
Linear Models*, 1994, ch. 2) its values at the samples are g = y - lam Q gamma with

    B gamma = Q^T y,   B = R + lam Q^T Q   ((n - 2) x (n - 2), five bands)

where Q (n x (n - 2)) holds the second divided differences (columns 1/h_(j-1), -1/h_(j-1) -
1/h_j, 1/h_j at rows j - 1, j, j + 1, h_j = t_(j+1) - t_j) and R (tridiagonal) the
integrals of the B-spline products ((h_(j-1) + h_j) / 3 on the diagonal, h_j / 6 beside it).
The residual y - g = lam Q gamma, and the trace of I - A (A the hat matrix, g = A y) is
lam tr(B^-1 Q^T Q), which needs only the five central bands of B^-1: the backward recursion
of Hutchinson and de Hoog (1985) on B's banded L D L^T factors gives them in O(n). The GCV
criterion is

    GCV(lam) = n |y - g|^2 / tr(I - A)^2.

:func:`gcv_lambda` evaluates it on a grid of log10 lam (0.25 apart) over the cut-off
frequencies from the Nyquist frequency down to one cycle per record (the spline's cut-off
f_c satisfies lam (2 pi f_c)^4 = h), then on a grid 0.025 apart about the best point, and
returns the best of the fine grid: a choice within 0.0125 decades of the grid's minimum,
where GCV is flat to far below its own statistical spread. The kernel is compiled by numba
(cached on disk beside this file); everything is O(n) in time and memory, for all joints at
once (B does not depend on y).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["COARSE_STEP", "FINE_STEP", "gcv_curve", "gcv_lambda", "reinsch_bands", "smoothed"]

#: The grid steps of log10 lam.
COARSE_STEP, FINE_STEP = 0.25, 0.025
_CACHE = True  # numba caches the compiled kernel on disk beside this file


def reinsch_bands(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The bands of R (2, m), of Q^T Q (3, m) and the spacings h (n - 1,), m = n - 2.

    R[0] is the diagonal, R[1, :m - 1] the first superdiagonal; QtQ[k, :m - k] the k-th.
    """
    h = np.diff(t)
    m = len(t) - 2
    a, b = 1.0 / h[:-1], 1.0 / h[1:]  # column c: rows c, c + 1, c + 2 hold a, -(a + b), b
    mid = -(a + b)
    R = np.zeros((2, m))
    R[0] = (h[:-1] + h[1:]) / 3.0
    R[1, :m - 1] = h[1:-1] / 6.0
    QtQ = np.zeros((3, m))
    QtQ[0] = a * a + mid * mid + b * b
    QtQ[1, :m - 1] = mid[:-1] * a[1:] + b[:-1] * mid[1:]
    QtQ[2, :m - 2] = b[:-2] * a[2:]
    return R, QtQ, h


@njit(cache=_CACHE, error_model="numpy")
def _curve(R, QtQ, h, y, lams, rss, trace, last):  # pragma: no cover (compiled)
    """For each lam: the residual sums of squares (na,) and tr(B^-1 Q^T Q) (see the notes).

    ``last`` (n, na) receives the residual y - g of the last lam.
    """
    m = R.shape[1]
    na = y.shape[1]
    rhs = np.zeros((m, na))  # Q^T y
    for c in range(m):
        ia, ib = 1.0 / h[c], 1.0 / h[c + 1]
        for j in range(na):
            rhs[c, j] = ia * y[c, j] - (ia + ib) * y[c + 1, j] + ib * y[c + 2, j]
    d = np.empty(m)
    l1 = np.zeros(m)
    l2 = np.zeros(m)
    z = np.empty((m, na))
    r = np.empty(na)
    for k in range(len(lams)):
        lam = lams[k]
        for i in range(m):  # L D L^T of B = R + lam Q^T Q
            b0 = R[0, i] + lam * QtQ[0, i]
            if i >= 2:
                l2[i] = lam * QtQ[2, i - 2] / d[i - 2]
            if i >= 1:
                b1 = R[1, i - 1] + lam * QtQ[1, i - 1]
                l1[i] = b1 / d[i - 1]
                if i >= 2:
                    l1[i] = (b1 - l2[i] * l1[i - 1] * d[i - 2]) / d[i - 1]
            di = b0
            if i >= 1:
                di -= l1[i] * l1[i] * d[i - 1]
            if i >= 2:
                di -= l2[i] * l2[i] * d[i - 2]
            d[i] = di
        for i in range(m):  # forward: L z = Q^T y
            for j in range(na):
                v = rhs[i, j]
                if i >= 1:
                    v -= l1[i] * z[i - 1, j]
                if i >= 2:
                    v -= l2[i] * z[i - 2, j]
                z[i, j] = v
        # backward: gamma = L^-T D^-1 z (in z), and the bands of B^-1 (Takahashi's recursion)
        s11 = s12 = s22 = 0.0  # Sigma[i+1, i+1], Sigma[i+1, i+2], Sigma[i+2, i+2]
        tr = 0.0
        for i in range(m - 1, -1, -1):
            a1 = l1[i + 1] if i + 1 < m else 0.0
            a2 = l2[i + 2] if i + 2 < m else 0.0
            for j in range(na):
                v = z[i, j] / d[i]
                if i + 1 < m:
                    v -= a1 * z[i + 1, j]
                if i + 2 < m:
                    v -= a2 * z[i + 2, j]
                z[i, j] = v
            s01 = -(a1 * s11 + a2 * s12)
            s02 = -(a1 * s12 + a2 * s22)
            s00 = 1.0 / d[i] - (a1 * s01 + a2 * s02)
            tr += s00 * QtQ[0, i]
            if i + 1 < m:
                tr += 2.0 * s01 * QtQ[1, i]
            if i + 2 < m:
                tr += 2.0 * s02 * QtQ[2, i]
            s11, s12, s22 = s00, s01, s11
        trace[k] = lam * tr
        for j in range(na):  # y - g = lam Q gamma
            r[j] = 0.0
        n = m + 2
        for row in range(n):
            for j in range(na):
                v = 0.0
                if row - 2 >= 0:  # column row - 2: its bottom entry 1 / h[row - 1]
                    v += z[row - 2, j] / h[row - 1]
                if 0 <= row - 1 < m:  # column row - 1: its middle entry
                    v -= z[row - 1, j] * (1.0 / h[row - 1] + 1.0 / h[row])
                if row < m:  # column row: its top entry 1 / h[row]
                    v += z[row, j] / h[row]
                r[j] += (lam * v) ** 2
                if k == len(lams) - 1:
                    last[row, j] = lam * v
        for j in range(na):
            rss[k, j] = r[j]


def gcv_curve(t: np.ndarray, y: np.ndarray, lams: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """GCV(lam) (K, na), the residual sums of squares (K, na) and tr(I - A) (K,).

    Args:
        t: strictly increasing times, (n,), n >= 5.
        y: samples, (n,) or (n, na).
        lams: the smoothing values, (K,), > 0.
    """
    y2 = np.ascontiguousarray(y, dtype=float).reshape(len(t), -1)
    lams = np.ascontiguousarray(lams, dtype=float)
    R, QtQ, h = reinsch_bands(np.ascontiguousarray(t, dtype=float))
    rss = np.empty((len(lams), y2.shape[1]))
    trace = np.empty(len(lams))
    _curve(R, QtQ, h, y2, lams, rss, trace, np.empty_like(y2))
    n = len(t)
    with np.errstate(divide="ignore", invalid="ignore"):
        gcv = n * rss / (trace * trace)[:, None]
    return gcv, rss, trace


def smoothed(t: np.ndarray, y: np.ndarray, lam: float) -> tuple[np.ndarray, float]:
    """The smoothing spline's values g (n,) at the samples of y (n,), and |y - g|^2.

    Args:
        t: strictly increasing times, (n,), n >= 5.
        y: samples, (n,).
        lam: the smoothing value, >= 0.
    """
    y2 = np.ascontiguousarray(y, dtype=float).reshape(len(t), 1)
    R, QtQ, h = reinsch_bands(np.ascontiguousarray(t, dtype=float))
    rss, trace, residual = np.empty((1, 1)), np.empty(1), np.empty_like(y2)
    _curve(R, QtQ, h, y2, np.array([float(lam)]), rss, trace, residual)
    return y2[:, 0] - residual[:, 0], float(rss[0, 0])


def gcv_lambda(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The GCV choice of lam for each column of y (n, na): (na,) (see the module notes)."""
    y2 = np.asarray(y, dtype=float).reshape(len(t), -1)
    span = float(t[-1] - t[0])
    h = span / (len(t) - 1)
    lo = math.log10(h * (h / math.pi) ** 4) - 1.0  # cut-off at the Nyquist frequency 1 / 2h
    hi = math.log10(h * (span / (2.0 * math.pi)) ** 4) + 1.0  # one cycle per record
    coarse = np.arange(lo, hi + COARSE_STEP / 2, COARSE_STEP)
    gcv, _, _ = gcv_curve(t, y2, 10.0 ** coarse)
    out = np.empty(y2.shape[1])
    for j in range(y2.shape[1]):
        values = np.where(np.isfinite(gcv[:, j]), gcv[:, j], np.inf)
        best = coarse[int(np.argmin(values))]
        fine = best + np.arange(-10, 11) * FINE_STEP
        g, _, _ = gcv_curve(t, y2[:, j], 10.0 ** fine)
        values = np.where(np.isfinite(g[:, 0]), g[:, 0], np.inf)
        out[j] = 10.0 ** fine[int(np.argmin(values))]
    return out
