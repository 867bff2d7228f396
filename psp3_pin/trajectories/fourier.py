"""A band-limited Fourier series per actuated joint: periodic exciting motions.

:class:`FourierMotion` is ``a_j(t) = a0_j + sum_k (p_jk sin(k w t) + q_jk cos(k w t))``,
k = 1..K, w = 2 pi / period, for each actuated joint j. Its spectrum holds the harmonics 1..K
of the period only (band-limited), it is periodic (repeating it costs nothing, and its mean
is ``a0``), and its velocity and acceleration are the exact derivatives of the series. It is
the parameterisation of the exciting trajectories of :mod:`psp3_pin.identification`
(Swevers et al., 1997).

Units: m, m/s, m/s^2 along z of {B}; s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidParameter
from .base import Motion, Trajectory, _check_name, _positive, _triple, as_times

__all__ = ["MAX_HARMONICS", "FourierMotion"]

#: The most harmonics a :class:`FourierMotion` takes.
MAX_HARMONICS = 50


def _coefficients(name: str, value: object, harmonics: int | None) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameter(name, value, "expected an array of shape (3, K) [m]") from None
    if arr.ndim != 2 or arr.shape[0] != 3 or not 1 <= arr.shape[1] <= MAX_HARMONICS:
        raise InvalidParameter(name, value, f"expected an array of shape (3, K), 1 <= K <= "
                               f"{MAX_HARMONICS} [m]; got shape {arr.shape}")
    if harmonics is not None and arr.shape[1] != harmonics:
        raise InvalidParameter(name, value, f"expected shape (3, {harmonics}), like the sine "
                               f"coefficients; got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidParameter(name, value, "expected finite numbers")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class FourierMotion(Motion):
    """A finite Fourier series per actuated joint, periodic with ``period``.

    ``a_j(t) = offset_j + sum_{k=1..K} (sine_jk sin(k w t) + cosine_jk cos(k w t))``,
    ``w = 2 pi / period``; :meth:`evaluate` continues it for every t.

    Attributes:
        offset: the mean heights a0, shape (3,) [m].
        sine: the sine coefficients p_jk, shape (3, K) [m].
        cosine: the cosine coefficients q_jk, shape (3, K) [m].
        period: the fundamental period, > 0 [s].
        duration: the nominal length (default: one period) [s]; a whole number of periods
            repeats the motion exactly.
        name: a label.

    Raises:
        InvalidParameter: an array has the wrong shape or a NaN/inf, or a time is not > 0.
    """

    offset: tuple[float, float, float]
    sine: np.ndarray
    cosine: np.ndarray
    period: float = 2.0
    duration: float | None = None
    name: str = "fourier"

    def __post_init__(self) -> None:
        object.__setattr__(self, "offset", _triple("offset", self.offset))
        sine = _coefficients("sine", self.sine, None)
        object.__setattr__(self, "sine", sine)
        object.__setattr__(self, "cosine", _coefficients("cosine", self.cosine, sine.shape[1]))
        object.__setattr__(self, "period", _positive("period", self.period))
        object.__setattr__(self, "duration", self.period if self.duration is None
                           else _positive("duration", self.duration))
        _check_name(self.name)

    @classmethod
    def from_vector(cls, offset: object, x: object, harmonics: int, period: float, *,
                    duration: float | None = None, name: str = "fourier") -> FourierMotion:
        """The motion of a flat coefficient vector (the optimiser's unknowns).

        Args:
            offset: a0, shape (3,) [m].
            x: ``[sine.ravel(); cosine.ravel()]``, shape (6 K,) [m] (joint-major rows).
            harmonics: K.
            period, duration, name: as the class.
        """
        arr = np.asarray(x, dtype=float)
        if arr.shape != (6 * harmonics,):
            raise InvalidParameter("x", x, f"expected shape ({6 * harmonics},) for "
                                   f"{harmonics} harmonics; got {arr.shape}")
        half = 3 * harmonics
        return cls(offset, arr[:half].reshape(3, harmonics), arr[half:].reshape(3, harmonics),
                   period, duration, name)

    @property
    def harmonics(self) -> int:
        """K, the highest harmonic."""
        return int(self.sine.shape[1])

    @property
    def omega(self) -> float:
        """The fundamental angular frequency w = 2 pi / period [rad/s]."""
        return 2.0 * math.pi / self.period

    def vector(self) -> np.ndarray:
        """The coefficients as :meth:`from_vector` takes them, shape (6 K,) [m]."""
        return np.concatenate([self.sine.ravel(), self.cosine.ravel()])

    def evaluate(self, t: float | np.ndarray) -> Trajectory:
        """The series and its exact derivatives at time(s) ``t`` (see :meth:`Motion.evaluate`).

        ``da_j = sum_k k w (p_jk cos(k w t) - q_jk sin(k w t))``,
        ``dda_j = -sum_k (k w)^2 (p_jk sin(k w t) + q_jk cos(k w t))``.
        """
        tt, _ = as_times(t)
        kw = self.omega * np.arange(1, self.harmonics + 1)  # (K,)
        arg = tt[:, None] * kw  # (N, K)
        s, c = np.sin(arg), np.cos(arg)
        p, q = self.sine.T, self.cosine.T  # (K, 3)
        a = np.asarray(self.offset) + s @ p + c @ q
        da = (c * kw) @ p - (s * kw) @ q
        dda = -(s * kw**2) @ p - (c * kw**2) @ q
        return Trajectory(tt, a, da, dda, self.name)
