"""Joint-space motions: analytic laws of the three actuated heights a_i themselves.

- :class:`JointSinusoid`: a sinusoid per actuated joint (periodic, continues for every t); the
  paper's Table 3 motion is one (:func:`psp3_pin.trajectories.seed`);
- :class:`Quintic`: rest-to-rest point to point with the 10 s^3 - 15 s^4 + 6 s^5 profile
  (holds its end states outside [0, duration]).

Velocities and accelerations are the exact derivatives. Units: m, m/s, m/s^2 along z of {B}.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base import Motion, Trajectory, _check_name, _positive, _triple, as_times
from .laws import _smoothstep, _smoothstep_at

__all__ = ["JointSinusoid", "Quintic"]


@dataclass(frozen=True)
class JointSinusoid(Motion):
    """A sinusoid per actuated joint: ``a_i(t) = offset_i + amplitude_i sin(omega_i t + phase_i)``.

    Periodic: :meth:`evaluate` continues the analytic law for every t, also outside
    [0, duration].

    Attributes:
        offset: mean heights, shape (3,) [m].
        amplitude: amplitudes, shape (3,) [m].
        omega: angular frequencies, shape (3,) [rad/s].
        phase: phases, shape (3,) [rad].
        duration: nominal length, > 0 [s].
        name: a label.

    Raises:
        InvalidParameter: a value is not three finite numbers, or ``duration <= 0``.
    """

    offset: tuple[float, float, float]
    amplitude: tuple[float, float, float]
    omega: tuple[float, float, float]
    phase: tuple[float, float, float] = (0.0, 0.0, 0.0)
    duration: float = 2.0
    name: str = "sinusoid"

    def __post_init__(self) -> None:
        for name in ("offset", "amplitude", "omega", "phase"):
            object.__setattr__(self, name, _triple(name, getattr(self, name)))
        object.__setattr__(self, "duration", _positive("duration", self.duration))
        _check_name(self.name)
        amp, om = np.asarray(self.amplitude), np.asarray(self.omega)
        # the coefficients of state(), computed as evaluate() computes them
        object.__setattr__(self, "_coef", (np.asarray(self.offset), amp, om,
                                           np.asarray(self.phase), amp * om, -amp * om**2))

    def _state_at(self, tt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(a, da, dda) at a finite time [s], as :meth:`evaluate` gives them (the lean path)."""
        offset, amp, om, phase, amp_om, amp_om2 = self._coef  # type: ignore[attr-defined]
        arg = tt * om + phase
        sin = np.sin(arg)
        return offset + amp * sin, amp_om * np.cos(arg), amp_om2 * sin

    def evaluate(self, t: float | np.ndarray) -> Trajectory:
        """The sinusoids and their exact derivatives at time(s) ``t`` (see :meth:`Motion.evaluate`).

        ``da_i = amplitude_i omega_i cos(.)``, ``dda_i = -amplitude_i omega_i^2 sin(.)``.
        """
        tt, _ = as_times(t)
        amp, om = np.asarray(self.amplitude), np.asarray(self.omega)
        arg = tt[:, None] * om + np.asarray(self.phase)
        sin, cos = np.sin(arg), np.cos(arg)
        return Trajectory(tt, np.asarray(self.offset) + amp * sin, amp * om * cos,
                          -amp * om**2 * sin, self.name)


@dataclass(frozen=True)
class Quintic(Motion):
    """Rest-to-rest point to point in joint space, with the 10 s^3 - 15 s^4 + 6 s^5 profile.

    ``a(t) = start + (goal - start) p(t / duration)``: zero velocity and acceleration at both
    ends. :meth:`evaluate` holds ``start`` for t < 0 and ``goal`` for t > duration, at rest.

    Attributes:
        start: initial heights, shape (3,) [m].
        goal: final heights, shape (3,) [m].
        duration: > 0 [s].
        name: a label.

    Raises:
        InvalidParameter: ``start`` or ``goal`` is not three finite numbers, or
            ``duration <= 0``.
    """

    start: tuple[float, float, float]
    goal: tuple[float, float, float]
    duration: float = 1.0
    name: str = "quintic"

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", _triple("start", self.start))
        object.__setattr__(self, "goal", _triple("goal", self.goal))
        object.__setattr__(self, "duration", _positive("duration", self.duration))
        _check_name(self.name)
        start = np.asarray(self.start)
        object.__setattr__(self, "_coef", (start, np.asarray(self.goal) - start))

    def _state_at(self, tt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(a, da, dda) at a finite time [s], as :meth:`evaluate` gives them (the lean path)."""
        start, delta = self._coef  # type: ignore[attr-defined]
        p, dp, ddp = _smoothstep_at(tt, self.duration)
        return start + p * delta, dp * delta, ddp * delta

    def evaluate(self, t: float | np.ndarray) -> Trajectory:
        """The profile and its exact derivatives at time(s) ``t`` (see :meth:`Motion.evaluate`)."""
        tt, _ = as_times(t)
        p, dp, ddp = _smoothstep(tt, self.duration)
        start = np.asarray(self.start)
        delta = np.asarray(self.goal) - start
        return Trajectory(tt, start + p[:, None] * delta, dp[:, None] * delta,
                          ddp[:, None] * delta, self.name)
