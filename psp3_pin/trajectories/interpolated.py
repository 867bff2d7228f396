"""A sampled trajectory as a motion: the piecewise quintic through its samples.

:class:`InterpolatedMotion` turns a :class:`~psp3_pin.trajectories.base.Trajectory` (e.g. read
by :func:`~psp3_pin.trajectories.from_csv`) into a :class:`~psp3_pin.trajectories.base.Motion`
that a controller or a simulator can evaluate at any time within the samples.

Units: SI (m, m/s, m/s^2, s), along z of the base frame {B}.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from noc.errors import ShapeError, shown
from noc.validation import as_float_array

from ..errors import InvalidParameter
from .base import Motion, Trajectory, _sample_count

__all__ = ["InterpolatedMotion"]


@dataclass(frozen=True, eq=False)
class InterpolatedMotion(Motion):
    """A sampled trajectory as a motion: the piecewise quintic through its samples.

    On each interval the interpolant is the quintic that matches the samples' positions,
    velocities and accelerations at both ends (``scipy.interpolate.BPoly.from_derivatives``),
    so it passes through every sample exactly and is twice continuously differentiable; its
    velocity and acceleration are the interpolant's exact derivatives. It is defined on
    [t[0], t[-1]] only.

    Attributes:
        samples: the trajectory (its derivatives are taken as given).
        duration: t[-1] - t[0] [s].
        name: the trajectory's name.
        start: t[0] [s]; :meth:`sample` covers [start, start + duration].
    """

    samples: Trajectory
    duration: float = field(init=False)
    name: str = field(init=False)
    start: float = field(init=False)

    def __post_init__(self) -> None:
        if not isinstance(self.samples, Trajectory):
            raise InvalidParameter("samples", self.samples, "expected a Trajectory")
        if len(self.samples) < 2:
            raise InvalidParameter("samples", len(self.samples), "at least 2 samples are needed")
        # scipy is imported on first use only: the rest of the package does not need it
        from scipy.interpolate import BPoly

        tr = self.samples
        polys = [BPoly.from_derivatives(tr.t, np.stack([tr.a[:, i], tr.da[:, i], tr.dda[:, i]],
                                                       axis=1), extrapolate=False)
                 for i in range(3)]
        object.__setattr__(self, "_polys", polys)
        object.__setattr__(self, "duration", tr.duration)
        object.__setattr__(self, "name", tr.name)
        object.__setattr__(self, "start", float(tr.t[0]))

    def evaluate(self, t: float | np.ndarray) -> Trajectory:
        """The interpolant and its exact derivatives at time(s) t (see :meth:`Motion.evaluate`).

        Raises:
            ShapeError: t not finite, or not strictly increasing.
            InvalidParameter: a time outside [t[0], t[-1]] of the samples.
        """
        tt = np.atleast_1d(as_float_array(t, "t"))
        if tt.ndim != 1 or not np.all(np.isfinite(tt)):
            raise ShapeError("t", "a finite scalar or (N,) array", "NaN, inf or shape "
                             f"{tt.shape}")
        bad = np.flatnonzero(~(np.diff(tt) > 0.0))
        if bad.size:
            k = int(bad[0]) + 1
            raise ShapeError("t", "strictly increasing", f"t[{k}] <= t[{k - 1}]", row=k)
        t0, t1 = self.start, self.start + self.duration
        slack = 1e-12 * max(1.0, abs(t0), abs(t1))  # rounding of start + duration
        if tt.min() < t0 - slack or tt.max() > t1 + slack:
            raise InvalidParameter("t", float(tt.min() if tt.min() < t0 else tt.max()),
                                   f"the interpolated trajectory {shown(self.name)} is defined on "
                                   f"[{t0:g}, {t1:g}] s only")
        te = np.clip(tt, t0, float(self.samples.t[-1]))
        polys = self._polys  # type: ignore[attr-defined]
        cols = [np.stack([p(te), p(te, 1), p(te, 2)]) for p in polys]
        a, da, dda = (np.stack([c[k] for c in cols], axis=1) for k in range(3))
        return Trajectory(tt, a, da, dda, self.name)

    def sample(self, samples: int = 2001) -> Trajectory:
        """The interpolant on a uniform grid over [start, start + duration], both ends in."""
        n = _sample_count(samples)
        return self.evaluate(np.linspace(self.start, self.start + self.duration, n))
