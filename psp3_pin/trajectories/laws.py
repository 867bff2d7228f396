"""Scalar time laws with exact derivatives: the building blocks of task-space motions.

A :class:`ScalarLaw` gives a value, its rate and its acceleration at any time, exactly (never
by finite differences). :class:`Sine` is periodic; :class:`QuinticScalar` is rest-to-rest with
the quintic smoothstep profile 10 s^3 - 15 s^4 + 6 s^5 (zero rate and acceleration at both
ends), which :class:`~psp3_pin.trajectories.joint.Quintic` also uses in joint space.

Units: the law's own (m for z, rad for the angles), per s, per s^2.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass

import numpy as np

from noc.errors import ShapeError
from noc.validation import as_float_array

from ..validation import finite_number
from .base import _positive

__all__ = ["QuinticScalar", "ScalarLaw", "Sine"]


def _smoothstep(t: np.ndarray, duration: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The quintic 10 s^3 - 15 s^4 + 6 s^5 of s = clip(t / T, 0, 1) and its t-derivatives.

    Outside [0, T] the clipped s gives the end values with zero derivatives, which is exact:
    the first and second derivatives of the polynomial vanish at s = 0 and s = 1.
    """
    s = np.clip(t / duration, 0.0, 1.0)
    value = s**3 * (10.0 + s * (-15.0 + 6.0 * s))
    rate = 30.0 * s**2 * (1.0 - s) ** 2 / duration
    accel = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / duration**2
    return value, rate, accel


def _smoothstep_at(t: float, duration: float) -> tuple[float, float, float]:
    """:func:`_smoothstep` at one time, in Python floats (the same formula, to rounding)."""
    s = min(max(t / duration, 0.0), 1.0)
    return (s**3 * (10.0 + s * (-15.0 + 6.0 * s)), 30.0 * s**2 * (1.0 - s) ** 2 / duration,
            60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / duration**2)


class ScalarLaw(abc.ABC):
    """A scalar time law with exact first and second derivatives (for task coordinates)."""

    @abc.abstractmethod
    def evaluate(self, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Value, rate and acceleration at time(s) ``t``.

        Args:
            t: a time or times of any shape [s] (finite).

        Returns:
            (value, rate, accel), arrays of the shape of ``t``, in the law's unit, per s,
            per s^2.

        Raises:
            ShapeError: ``t`` is not numeric or not finite.
        """


def _law_times(t: object) -> np.ndarray:
    arr = as_float_array(t, "t")
    if not np.all(np.isfinite(arr)):
        raise ShapeError("t", "finite times", "NaN or inf")
    return arr


@dataclass(frozen=True)
class Sine(ScalarLaw):
    """``x(t) = offset + amplitude sin(omega t + phase)``; periodic, defined for every t.

    Attributes:
        offset: mean value [m or rad].
        amplitude: amplitude [m or rad].
        omega: angular frequency [rad/s].
        phase: phase [rad].

    Raises:
        InvalidParameter: a value is not a finite number.
    """

    offset: float
    amplitude: float
    omega: float
    phase: float = 0.0

    def __post_init__(self) -> None:
        for name in ("offset", "amplitude", "omega", "phase"):
            object.__setattr__(self, name, finite_number(name, getattr(self, name)))

    def evaluate(self, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Value, rate and acceleration (exact), each of the shape of ``t``."""
        arg = self.omega * _law_times(t) + self.phase
        sin, cos = np.sin(arg), np.cos(arg)
        return (self.offset + self.amplitude * sin, self.amplitude * self.omega * cos,
                -self.amplitude * self.omega**2 * sin)


@dataclass(frozen=True)
class QuinticScalar(ScalarLaw):
    """Rest-to-rest ``start -> goal`` over [0, duration] with the 10 s^3 - 15 s^4 + 6 s^5 profile.

    Holds ``start`` for t < 0 and ``goal`` for t > duration, with zero rate and acceleration.

    Attributes:
        start: initial value [m or rad].
        goal: final value [m or rad].
        duration: > 0 [s].

    Raises:
        InvalidParameter: a value is not a finite number, or ``duration <= 0``.
    """

    start: float
    goal: float
    duration: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", finite_number("start", self.start))
        object.__setattr__(self, "goal", finite_number("goal", self.goal))
        object.__setattr__(self, "duration", _positive("duration", self.duration))

    def evaluate(self, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Value, rate and acceleration (exact), each of the shape of ``t``."""
        p, dp, ddp = _smoothstep(_law_times(t), self.duration)
        delta = self.goal - self.start
        return self.start + delta * p, delta * dp, delta * ddp
