"""The base concepts of trajectories: a sampled :class:`Trajectory`, an analytic :class:`Motion`.

A :class:`Trajectory` is a sampled time law of the three actuated heights a_i with their
velocities and accelerations (read-only arrays, batched over time). A :class:`Motion` is the
analytic law itself: it can be evaluated at any time (a simulator or a controller calls it at
arbitrary instants) and sampled uniformly. The concrete motions live in
:mod:`psp3_pin.trajectories.joint`, :mod:`~psp3_pin.trajectories.task` and
:mod:`~psp3_pin.trajectories.interpolated`.

All quantities are SI: metres, radians, seconds. Heights are along z of the base frame {B}.
"""

from __future__ import annotations

import abc
import math
from dataclasses import dataclass, field

import numpy as np

from noc.errors import ShapeError
from noc.validation import as_float_array

from ..errors import InvalidParameter
from ..validation import finite_number, triple

__all__ = ["Motion", "Trajectory"]


# ------------------------------------------------------------------------------- helpers


def _frozen(arr: np.ndarray, copy: bool = True) -> np.ndarray:
    """``arr`` as a read-only float array: a copy, or (``copy=False``) the array itself."""
    arr = np.array(arr, dtype=float, copy=True) if copy else np.asarray(arr, dtype=float)
    arr.setflags(write=False)
    return arr


def _positive(name: str, value: object) -> float:
    return finite_number(name, value, 0.0, math.inf, low_open=True)


_triple = triple  # the validator of three finite numbers, under the name the laws use


def _check_name(name: object) -> None:
    if not isinstance(name, str):
        raise InvalidParameter("name", name, "expected a string")


def _first_not_increasing(t: np.ndarray) -> int | None:
    bad = np.flatnonzero(~(np.diff(t) > 0.0))
    return int(bad[0]) + 1 if bad.size else None


def as_times(t: object, name: str = "t") -> tuple[np.ndarray, bool]:
    """``t`` as a finite (N,) array and whether it was a scalar; raises ShapeError."""
    arr = as_float_array(t, name)
    expected = "a scalar or an array of shape (N,)"
    if arr.ndim > 1 or (arr.ndim == 1 and arr.shape[0] == 0):
        raise ShapeError(name, f"{expected} (non-empty)", arr.shape)
    scalar = arr.ndim == 0
    arr = np.atleast_1d(arr)
    if not np.all(np.isfinite(arr)):
        raise ShapeError(name, f"{expected} with finite entries", "NaN or inf",
                         row=None if scalar else int(np.argwhere(~np.isfinite(arr))[0][0]))
    return arr, scalar


def _sample_count(samples: object) -> int:
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 2:
        raise InvalidParameter("samples", samples, "expected an integer >= 2")
    return int(samples)


# ----------------------------------------------------------------------------- Trajectory


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A sampled trajectory of the actuated joints. Frozen; the arrays are read-only copies.

    Attributes:
        t: sample times, strictly increasing, shape (N,) [s].
        a: actuated heights a_i (along z of {B}), shape (N, 3) [m].
        da: actuated velocities, shape (N, 3) [m/s].
        dda: actuated accelerations, shape (N, 3) [m/s^2].
        name: a label (the motion's name, or the file's stem).
        task: the independent coordinates (z, theta, phi) of the platform at each sample,
            shape (N, 3) [m, rad, rad], when known (task-space motions), else ``None``.

    Raises:
        ShapeError: an array has the wrong shape or a NaN/inf, or ``t`` is not strictly
            increasing; ``row`` is the first offending sample.
        InvalidParameter: ``name`` is not a string.
    """

    t: np.ndarray
    a: np.ndarray
    da: np.ndarray
    dda: np.ndarray
    name: str = "trajectory"
    task: np.ndarray | None = field(default=None)

    def __post_init__(self) -> None:
        self._validate(copy=True)

    @classmethod
    def _owned(cls, t: np.ndarray, a: np.ndarray, da: np.ndarray, dda: np.ndarray,
               name: str, task: np.ndarray | None = None) -> Trajectory:
        """A trajectory that takes over freshly computed arrays without copying them.

        For the motions of this package only: the arrays must be float64 arrays that nobody
        else holds. They are validated as by the constructor and made read-only.
        """
        self = cls.__new__(cls)
        for key, value in (("t", t), ("a", a), ("da", da), ("dda", dda), ("name", name),
                           ("task", task)):
            object.__setattr__(self, key, value)
        self._validate(copy=False)
        return self

    def _validate(self, copy: bool) -> None:
        _check_name(self.name)
        t = as_float_array(self.t, "t")
        if t.ndim != 1 or t.shape[0] == 0:
            raise ShapeError("t", "of shape (N,) with N >= 1", t.shape)
        n = t.shape[0]
        if not np.all(np.isfinite(t)):
            raise ShapeError("t", "finite", "NaN or inf",
                             row=int(np.argwhere(~np.isfinite(t))[0][0]))
        k = _first_not_increasing(t)
        if k is not None:
            raise ShapeError("t", "strictly increasing", f"t[{k}] = {t[k]!r} <= t[{k - 1}] = "
                             f"{t[k - 1]!r}", row=k)
        object.__setattr__(self, "t", _frozen(t, copy))
        names = ["a", "da", "dda"] + ([] if self.task is None else ["task"])
        for name in names:
            arr = as_float_array(getattr(self, name), name)
            if arr.shape != (n, 3):
                raise ShapeError(name, f"of shape ({n}, 3), like t", arr.shape)
            if not np.all(np.isfinite(arr)):
                raise ShapeError(name, "finite", "NaN or inf",
                                 row=int(np.argwhere(~np.isfinite(arr))[0][0]))
            object.__setattr__(self, name, _frozen(arr, copy))

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def duration(self) -> float:
        """Time from the first to the last sample, ``t[-1] - t[0]`` [s]."""
        return float(self.t[-1] - self.t[0])

    def as_columns(self) -> dict[str, np.ndarray]:
        """The trajectory as named columns, e.g. for a CSV writer.

        Returns:
            keys ``t, a1, a2, a3, da1, da2, da3, dda1, dda2, dda3`` in this order, each an
            array of shape (N,) [s, m, m/s, m/s^2].
        """
        cols: dict[str, np.ndarray] = {"t": self.t}
        for prefix, arr in (("a", self.a), ("da", self.da), ("dda", self.dda)):
            for i in range(3):
                cols[f"{prefix}{i + 1}"] = arr[:, i]
        return cols


# --------------------------------------------------------------------------------- Motion


class Motion(abc.ABC):
    """An analytic time law of the actuated joints, with exact derivatives.

    Attributes:
        duration: the nominal length of the motion, from t = 0 [s]. :meth:`sample` covers
            [0, duration]; :meth:`evaluate` accepts any time (each subclass says what happens
            outside [0, duration]).
        name: a label copied into every :class:`Trajectory`.
    """

    duration: float
    name: str

    @abc.abstractmethod
    def evaluate(self, t: float | np.ndarray) -> Trajectory:
        """The motion at time(s) ``t``.

        Args:
            t: a time, or strictly increasing times of shape (N,) [s]; any value, also
                outside [0, duration].

        Returns:
            the trajectory at those times (one sample, N = 1, for a scalar ``t``).

        Raises:
            ShapeError: ``t`` is not a finite scalar or (N,) array, or is not strictly
                increasing.
        """

    def state(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration at one time, for controllers and simulators.

        As :meth:`evaluate` gives them; a motion with a lean path (:meth:`_state_at`) builds
        no :class:`Trajectory` for a finite time.

        Args:
            t: the time [s].

        Returns:
            (a, da, dda), each of shape (3,) [m, m/s, m/s^2].
        """
        tt = float(t)
        if math.isfinite(tt):
            lean = self._state_at(tt)
            if lean is not None:
                return lean
        traj = self.evaluate(tt)  # a time that is not finite: the documented error
        return traj.a[0], traj.da[0], traj.dda[0]

    def _state_at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """(a, da, dda) at a finite time t [s] without a Trajectory, or None (no lean path)."""
        return None

    def sample(self, samples: int = 2001) -> Trajectory:
        """The motion on a uniform grid of ``samples`` times over [0, duration], both ends in.

        Raises:
            InvalidParameter: ``samples`` is not an integer >= 2.
        """
        return self.evaluate(np.linspace(0.0, self.duration, _sample_count(samples)))
