"""Velocities and accelerations of measured positions by a cubic smoothing spline.

Each actuated joint's positions are fitted by the cubic smoothing spline of smoothing lam,
the spline of ``scipy.interpolate.make_smoothing_spline(t, q, lam=lam)`` (computed in
Reinsch's form by :mod:`._gcv`, with the samples' least-squares line taken out and put back:
the penalty does not see a line, and it keeps the numbers that GCV works on small); the
positions are replaced by the spline's values and the derivatives are the spline's.

With ``lam=None`` the smoothing is the generalized cross-validation (GCV) choice of
:mod:`._gcv` (the same criterion as scipy's ``make_smoothing_spline(lam=None)``, evaluated in
O(n) by a compiled kernel on a grid of lam: scipy's own search evaluates it some 40 times in
a Python loop over the samples, 25 s for three joints of 10^4 samples), checked against the
noise level that the fourth differences of the samples give, sigma^2 =
mean((Delta^4 q)^2) / 70 (white noise; a smooth motion sampled densely adds little). GCV is
ill-posed on nearly noise-free data, where its minimum is flat and its choice follows the
rounding. So the GCV fit stands only when its residual RMS lies between sigma / 10 and
10 sigma; otherwise lam is
chosen so that the residual RMS equals sigma (Morozov's discrepancy principle, by
``scipy.optimize.brentq`` on log lam). Whatever GCV gives, the fit's residual is at the noise
level.

It is a natural cubic spline: its accelerations are forced to zero at the first and last
sample, so they are biased within a boundary layer at each end (on a smooth motion sampled at
1 kHz, about 0.1 s with the GCV choice). The samples of the first and last :data:`EDGE` of the
time span are therefore marked as not to be used. The GCV choice costs about 0.02 s per joint
for 10^4 samples; each fit is O(n) too.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ShapeError
from ._gcv import gcv_lambda, smoothed

__all__ = ["EDGE", "check_smoothing", "noise_level", "smoothing_spline", "spline_derivatives"]

#: The fraction of the time span left out at each end with spline derivatives.
EDGE = 0.1

#: A GCV fit whose residual RMS is more than this many noise levels, or less than the noise
#: level over this, is refitted (discrepancy).
_GCV_TRUST = 10.0


def noise_level(y: np.ndarray) -> float:
    """The noise standard deviation of samples y (N,) from their fourth differences.

    For white noise of variance sigma^2, Delta^4 y has variance 70 sigma^2; a floor of 1e-14
    max |y| stands for rounding.
    """
    d4 = np.diff(y, 4)
    return max(math.sqrt(float(d4 @ d4) / (70.0 * len(d4))), 1e-14 * float(np.abs(y).max()))


def smoothing_spline(t: np.ndarray, y: np.ndarray, lam: float | None):
    """The smoothing spline of y (N,) over t, a ``scipy.interpolate.BSpline``.

    The least-squares line through the samples is taken out before the fit and put back after
    (exactly: the penalty does not see a line), which keeps the GCV well-posed for samples
    with a large offset. The spline is the natural cubic interpolant of its values at the
    samples (``make_interp_spline(..., bc_type="natural")``: the smoothing spline is a natural
    cubic spline, so it is that interpolant). See the module notes for ``lam=None``.
    """
    from scipy.interpolate import make_interp_spline

    a, b = np.polynomial.polynomial.polyfit(t, y, 1)
    g = _fit(t, y - (a + b * t), lam)
    return make_interp_spline(t, g + (a + b * t), k=3, bc_type="natural")


def _fit(t: np.ndarray, y: np.ndarray, lam: float | None) -> np.ndarray:
    """The smoothing spline's values at the samples (see the module notes)."""
    from scipy.optimize import brentq

    if lam is not None:
        return smoothed(t, y, lam)[0]
    g, rss = smoothed(t, y, float(gcv_lambda(t, y)[0]))
    sigma = noise_level(y)
    n = len(y)

    def misfit(log_lam: float) -> float:
        return math.log(math.sqrt(smoothed(t, y, 10.0 ** log_lam)[1] / n) + 1e-300) \
            - math.log(sigma)

    if sigma / _GCV_TRUST <= math.sqrt(rss / n) <= _GCV_TRUST * sigma:
        return g
    lo, hi = -30.0, 10.0  # the residual grows with lam: from interpolation to a line
    if misfit(lo) >= 0.0:
        return smoothed(t, y, 10.0 ** lo)[0]
    if misfit(hi) <= 0.0:
        return smoothed(t, y, 10.0 ** hi)[0]
    return smoothed(t, y, 10.0 ** brentq(misfit, lo, hi, xtol=1e-3))[0]


def check_smoothing(smoothing: object) -> float | None:
    """The spline's lam (None for GCV) from ``smoothing``: None, "gcv" or a number >= 0.

    Raises:
        ShapeError: anything else.
    """
    if smoothing is None or (isinstance(smoothing, str) and smoothing == "gcv"):
        return None
    if (isinstance(smoothing, (bool, str)) or not isinstance(
            smoothing, (int, float, np.integer, np.floating))
            or not math.isfinite(smoothing) or smoothing < 0.0):
        raise ShapeError("smoothing", 'None, "gcv" or a finite number >= 0', repr(smoothing))
    return float(smoothing)


def spline_derivatives(t: np.ndarray, qa: np.ndarray, lam: float | None
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Smoothed positions, velocities, accelerations (N, na) and the samples to use (N,) bool.

    Args:
        t: strictly increasing times, (N,) [s], N >= 5.
        qa: positions, (N, na).
        lam: the smoothing parameter (scipy's ``lam``), or None for GCV.

    Raises:
        ShapeError: the spline fit failed or is not finite (samples too close together, an
            extreme lam); give dqa and ddqa instead.
    """
    out = np.empty((3, *qa.shape))
    try:
        with np.errstate(all="ignore"):
            for j in range(qa.shape[1]):
                spline = smoothing_spline(t, qa[:, j], lam)
                out[0, :, j] = spline(t)
                out[1, :, j] = spline.derivative(1)(t)
                out[2, :, j] = spline.derivative(2)(t)
    except (ValueError, np.linalg.LinAlgError) as exc:
        raise ShapeError("smoothing", "a value for which the spline fit works", repr(lam),
                         detail=f"{exc}; give dqa and ddqa instead") from None
    if not np.all(np.isfinite(out)):
        raise ShapeError("smoothing", "a value for which the spline fit is finite", repr(lam),
                         detail="give dqa and ddqa instead")
    span = t[-1] - t[0]
    used = (t >= t[0] + EDGE * span) & (t <= t[-1] - EDGE * span)
    return out[0], out[1], out[2], used
