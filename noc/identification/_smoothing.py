"""Velocities and accelerations of measured positions by a cubic smoothing spline.

Each actuated joint's positions are fitted by ``scipy.interpolate.make_smoothing_spline(t, q,
lam=lam)`` (with the samples' least-squares line taken out and put back: the penalty does not
see a line, and it keeps the numbers that scipy's GCV works on small); the positions are
replaced by the spline's values and the derivatives are the spline's.

With ``lam=None`` the smoothing is scipy's generalized cross-validation (GCV) choice, checked
against the noise level that the fourth differences of the samples give, sigma^2 =
mean((Delta^4 q)^2) / 70 (white noise; a smooth motion sampled densely adds little). GCV is
ill-posed on nearly noise-free data, and scipy finds its minimum by a bounded scalar search
over lam in (0, N), whose choice there varies with the release and the rounding. So the GCV
fit stands only when its residual RMS lies between sigma / 10 and 10 sigma; otherwise lam is
chosen so that the residual RMS equals sigma (Morozov's discrepancy principle, by
``scipy.optimize.brentq`` on log lam). Whatever scipy's search gives, the fit's residual is at
the noise level.

It is a natural cubic spline: its accelerations are forced to zero at the first and last
sample, so they are biased within a boundary layer at each end (on a smooth motion sampled at
1 kHz, about 0.1 s with the GCV choice). The samples of the first and last :data:`EDGE` of the
time span are therefore marked as not to be used. scipy's GCV costs about 1 s per joint for
4000 samples.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ShapeError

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
    (exactly: the penalty does not see a line), which keeps scipy's GCV well-posed for
    samples with a large offset. See the module notes for ``lam=None``.
    """
    from scipy.interpolate import BSpline

    a, b = np.polynomial.polynomial.polyfit(t, y, 1)
    spline = _fit(t, y - (a + b * t), lam)
    knots, k = spline.t, spline.k
    greville = np.array([knots[i + 1:i + k + 1].mean() for i in range(len(spline.c))])
    return BSpline(knots, spline.c + a + b * greville, k)


def _fit(t: np.ndarray, y: np.ndarray, lam: float | None):
    from scipy.interpolate import make_smoothing_spline
    from scipy.optimize import brentq

    spline = make_smoothing_spline(t, y, lam=lam)
    if lam is not None:
        return spline
    sigma = noise_level(y)

    def misfit(log_lam: float) -> float:
        r = make_smoothing_spline(t, y, lam=10.0 ** log_lam)(t) - y
        return math.log(math.sqrt(float(r @ r) / len(r)) + 1e-300) - math.log(sigma)

    r = spline(t) - y
    if sigma / _GCV_TRUST <= math.sqrt(float(r @ r) / len(r)) <= _GCV_TRUST * sigma:
        return spline
    lo, hi = -30.0, 10.0  # the residual grows with lam: from interpolation to a line
    if misfit(lo) >= 0.0:
        return make_smoothing_spline(t, y, lam=10.0 ** lo)
    if misfit(hi) <= 0.0:
        return make_smoothing_spline(t, y, lam=10.0 ** hi)
    return make_smoothing_spline(t, y, lam=10.0 ** brentq(misfit, lo, hi, xtol=1e-3))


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
