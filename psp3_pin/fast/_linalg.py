"""Small dense linear algebra for the kernels (private), all in the work buffer.

A dot product, LU with partial pivoting, solves with the factors and their transpose, and
cross products.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .layout import W_G

_CACHE = True  # numba caches the compiled kernels on disk beside this file


@njit(cache=_CACHE, inline="always", error_model="numpy")
def _dot3(a, i, b, j):
    return a[i] * b[j] + a[i + 1] * b[j + 1] + a[i + 2] * b[j + 2]


@njit(cache=_CACHE, error_model="numpy")
def _lu(w, piv, n=9):
    """In-place LU with partial pivoting of the n x n matrix at W_G (row-major, stride n).

    Returns the min/max pivot ratio (0 if exactly singular).
    """
    big, small = 0.0, np.inf
    for k in range(n):
        p = k
        best = abs(w[W_G + n * k + k])
        for r in range(k + 1, n):
            v = abs(w[W_G + n * r + k])
            if v > best:
                best, p = v, r
        piv[k] = p
        if p != k:
            for c in range(n):
                t = w[W_G + n * k + c]
                w[W_G + n * k + c] = w[W_G + n * p + c]
                w[W_G + n * p + c] = t
        big = max(big, best)
        small = min(small, best)
        if best == 0.0:
            return 0.0
        inv = 1.0 / w[W_G + n * k + k]
        for r in range(k + 1, n):
            f = w[W_G + n * r + k] * inv
            w[W_G + n * r + k] = f
            if f != 0.0:
                for c in range(k + 1, n):
                    w[W_G + n * r + c] -= f * w[W_G + n * k + c]
    return small / big


@njit(cache=_CACHE, error_model="numpy")
def _solve(w, piv, x0, n=9):
    """Solve G x = rhs in place for the n-vector at w[x0:x0+n]."""
    for k in range(n):
        p = piv[k]
        if p != k:
            t = w[x0 + k]
            w[x0 + k] = w[x0 + p]
            w[x0 + p] = t
    for r in range(n):
        s = w[x0 + r]
        for c in range(r):
            s -= w[W_G + n * r + c] * w[x0 + c]
        w[x0 + r] = s
    for r in range(n - 1, -1, -1):
        s = w[x0 + r]
        for c in range(r + 1, n):
            s -= w[W_G + n * r + c] * w[x0 + c]
        w[x0 + r] = s / w[W_G + n * r + r]


@njit(cache=_CACHE, error_model="numpy")
def _solve_t(w, piv, x0, n=9):
    """Solve G^T x = rhs in place (P G = L U, so U^T L^T P x = rhs)."""
    for r in range(n):
        s = w[x0 + r]
        for c in range(r):
            s -= w[W_G + n * c + r] * w[x0 + c]
        w[x0 + r] = s / w[W_G + n * r + r]
    for r in range(n - 1, -1, -1):
        s = w[x0 + r]
        for c in range(r + 1, n):
            s -= w[W_G + n * c + r] * w[x0 + c]
        w[x0 + r] = s
    for k in range(n - 1, -1, -1):
        p = piv[k]
        if p != k:
            t = w[x0 + k]
            w[x0 + k] = w[x0 + p]
            w[x0 + p] = t


@njit(cache=_CACHE, error_model="numpy")
def _cross_into(w, a0, b0, out0):
    ax, ay, az = w[a0], w[a0 + 1], w[a0 + 2]
    bx, by, bz = w[b0], w[b0 + 1], w[b0 + 2]
    w[out0] = ay * bz - az * by
    w[out0 + 1] = az * bx - ax * bz
    w[out0 + 2] = ax * by - ay * bx
