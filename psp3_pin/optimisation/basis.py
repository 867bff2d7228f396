"""The motion of the optimiser: a quintic baseline plus smooth bumps that keep its ends.

Each actuated height is ``a_i(t) = q_i(t) + sum_j c_ij phi_j(t / T)`` with ``q`` the rest-to-rest
:class:`~psp3_pin.trajectories.Quintic` and the bumps
``phi_j(s) = 64 s^3 (1 - s)^3 P_j(2 s - 1)`` (P_j the Legendre polynomials, 64 so that
phi_0(1/2) = 1). Every phi_j vanishes with its first two derivatives at s = 0 and s = 1, so
the start, the goal and rest (zero velocity and acceleration) at both ends hold exactly for
every coefficient: the optimiser needs no boundary constraint. The motion is linear in the
coefficients, so its derivatives in them are the basis values themselves.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.polynomial import Legendre, Polynomial

from ..errors import InvalidParameter
from ..trajectories import Motion, Quintic, Trajectory
from ..trajectories.base import as_times
from ..validation import integer

__all__ = ["MAX_BASIS", "SplineMotion", "bumps"]

#: The most bumps per joint (beyond it the polynomials are badly conditioned).
MAX_BASIS = 16


def _polynomials(count: int) -> list[tuple[Polynomial, Polynomial, Polynomial]]:
    s3 = Polynomial([0.0, 0.0, 0.0, 64.0]) * Polynomial([1.0, -1.0]) ** 3
    out = []
    for j in range(count):
        p = s3 * Legendre.basis(j, domain=[0.0, 1.0]).convert(kind=Polynomial)
        out.append((p, p.deriv(), p.deriv(2)))
    return out


def bumps(count: int, duration: float, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The bumps phi_j(t / T) and their time derivatives at times ``t``.

    Args:
        count: number of bumps m, 1 to :data:`MAX_BASIS`.
        duration: T [s].
        t: times, shape (K,) [s]; outside (0, T) everything is zero (the motion is at rest).

    Returns:
        (B, dB, ddB), each of shape (K, m) [1, 1/s, 1/s^2].
    """
    count = integer("basis", count, 1, MAX_BASIS)
    t = np.asarray(t, dtype=float)
    s = t / duration
    inside = (s > 0.0) & (s < 1.0)
    out = [np.zeros((t.shape[0], count)) for _ in range(3)]
    for j, polys in enumerate(_polynomials(count)):
        for d, (p, scale) in enumerate(zip(polys, (1.0, 1.0 / duration, 1.0 / duration**2),
                                           strict=True)):
            out[d][inside, j] = p(s[inside]) * scale
    return out[0], out[1], out[2]


@dataclass(frozen=True)
class SplineMotion(Motion):
    """The quintic from ``start`` to ``goal`` plus ``coefficients`` times the bumps.

    Attributes:
        start: initial heights, shape (3,) [m].
        goal: final heights, shape (3,) [m].
        duration: T > 0 [s]; at rest at ``start`` before 0 and at ``goal`` after T.
        coefficients: c_ij, shape (3, m) [m]: row i for joint a_{i+1}, column j for phi_j.
        name: a label.

    Raises:
        InvalidParameter: the coefficients are not a finite (3, m) array with 1 <= m <=
            :data:`MAX_BASIS`, or as :class:`~psp3_pin.trajectories.Quintic`.
    """

    start: tuple[float, float, float]
    goal: tuple[float, float, float]
    duration: float
    coefficients: np.ndarray
    name: str = "optimised"

    def __post_init__(self) -> None:
        base = Quintic(self.start, self.goal, self.duration, self.name)
        c = np.array(self.coefficients, dtype=float, copy=True)
        if c.ndim != 2 or c.shape[0] != 3 or not 1 <= c.shape[1] <= MAX_BASIS \
                or not np.all(np.isfinite(c)):
            raise InvalidParameter("coefficients", self.coefficients,
                                   f"expected a finite (3, m) array, 1 <= m <= {MAX_BASIS}")
        c.setflags(write=False)
        object.__setattr__(self, "coefficients", c)
        object.__setattr__(self, "_base", base)
        for name in ("start", "goal", "duration"):
            object.__setattr__(self, name, getattr(base, name))

    @property
    def baseline(self) -> Quintic:
        """The quintic this motion departs from."""
        return self._base  # type: ignore[attr-defined]

    def evaluate(self, t: float | np.ndarray) -> Trajectory:
        """Positions, velocities and accelerations at time(s) ``t``, exact (see :class:`Motion`)."""
        tt, _ = as_times(t)
        base = self.baseline.evaluate(tt)
        c = self.coefficients
        b, db, ddb = bumps(c.shape[1], self.duration, tt)
        return Trajectory(tt, base.a + b @ c.T, base.da + db @ c.T, base.dda + ddb @ c.T,
                          self.name)
