"""Trajectories of the actuated joints: time laws with exact derivatives, batched over time.

A :class:`Trajectory` is a sampled time law of the three actuated heights a_i with their
velocities and accelerations. A :class:`Motion` is the analytic law itself: it can be evaluated
at any time (a simulator or a controller calls it at arbitrary instants) and sampled uniformly.
Every velocity and acceleration a motion gives is the exact analytic derivative, never a finite
difference:

- :class:`JointSinusoid`: a sinusoid per actuated joint (periodic, continues for every t);
- :class:`Quintic`: rest-to-rest point to point in joint space (holds its end states outside
  [0, duration]);
- :class:`TaskSpaceMotion`: laws of the independent coordinates (z, theta, phi), mapped to the
  actuated joints by the closed-form inverse kinematics and its exact rates
  (:mod:`psp3_pin.kinematics`).

:func:`seed` is the paper's trajectory (Table 3), :func:`aggressive` a fast, large motion for
tests and benchmarks, :func:`from_csv` reads a measured or planned trajectory from a file, and
:func:`named` looks motions up by name (for the command line).

All quantities are SI: metres, radians, seconds. Heights are along z of the base frame {B}.
"""

from __future__ import annotations

import abc
import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from noc.errors import ShapeError
from noc.validation import as_float_array

from . import kinematics as kin
from .errors import InvalidParameter
from .model import Psp3Params
from .validation import finite_number

__all__ = [
    "MIN_CSV_SAMPLES",
    "NAMES",
    "JointSinusoid",
    "Motion",
    "Quintic",
    "QuinticScalar",
    "ScalarLaw",
    "Sine",
    "TaskSpaceMotion",
    "Trajectory",
    "aggressive",
    "from_csv",
    "named",
    "seed",
]

#: Fewest samples :func:`from_csv` accepts (a quintic spline needs six).
MIN_CSV_SAMPLES = 6

_DERIVATIVE_COLUMNS = ("da1", "da2", "da3", "dda1", "dda2", "dda3")


# ------------------------------------------------------------------------------- helpers


def _frozen(arr: np.ndarray) -> np.ndarray:
    arr = np.array(arr, dtype=float, copy=True)
    arr.setflags(write=False)
    return arr


def _positive(name: str, value: object) -> float:
    number = finite_number(name, value)
    if number <= 0.0:
        raise InvalidParameter(name, value, "must be > 0")
    return number


def _triple(name: str, value: object) -> tuple[float, float, float]:
    try:
        arr = None if isinstance(value, str) else np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise InvalidParameter(name, value, "expected three finite numbers")
    return tuple(float(v) for v in arr)


def _first_not_increasing(t: np.ndarray) -> int | None:
    bad = np.flatnonzero(~(np.diff(t) > 0.0))
    return int(bad[0]) + 1 if bad.size else None


def _times(t: object, name: str = "t") -> tuple[np.ndarray, bool]:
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
        if not isinstance(self.name, str):
            raise InvalidParameter("name", self.name, "expected a string")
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
        object.__setattr__(self, "t", _frozen(t))
        names = ["a", "da", "dda"] + ([] if self.task is None else ["task"])
        for name in names:
            arr = as_float_array(getattr(self, name), name)
            if arr.shape != (n, 3):
                raise ShapeError(name, f"of shape ({n}, 3), like t", arr.shape)
            if not np.all(np.isfinite(arr)):
                raise ShapeError(name, "finite", "NaN or inf",
                                 row=int(np.argwhere(~np.isfinite(arr))[0][0]))
            object.__setattr__(self, name, _frozen(arr))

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

        Args:
            t: the time [s].

        Returns:
            (a, da, dda), each of shape (3,) [m, m/s, m/s^2].
        """
        traj = self.evaluate(float(t))
        return traj.a[0], traj.da[0], traj.dda[0]

    def sample(self, samples: int = 2001) -> Trajectory:
        """The motion on a uniform grid of ``samples`` times over [0, duration], both ends in.

        Raises:
            InvalidParameter: ``samples`` is not an integer >= 2.
        """
        if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) \
                or samples < 2:
            raise InvalidParameter("samples", samples, "expected an integer >= 2")
        return self.evaluate(np.linspace(0.0, self.duration, int(samples)))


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
        if not isinstance(self.name, str):
            raise InvalidParameter("name", self.name, "expected a string")

    def evaluate(self, t: float | np.ndarray) -> Trajectory:
        """The sinusoids and their exact derivatives at time(s) ``t`` (see :meth:`Motion.evaluate`).

        ``da_i = amplitude_i omega_i cos(.)``, ``dda_i = -amplitude_i omega_i^2 sin(.)``.
        """
        tt, _ = _times(t)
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
        if not isinstance(self.name, str):
            raise InvalidParameter("name", self.name, "expected a string")

    def evaluate(self, t: float | np.ndarray) -> Trajectory:
        """The profile and its exact derivatives at time(s) ``t`` (see :meth:`Motion.evaluate`)."""
        tt, _ = _times(t)
        p, dp, ddp = _smoothstep(tt, self.duration)
        start = np.asarray(self.start)
        delta = np.asarray(self.goal) - start
        return Trajectory(tt, start + p[:, None] * delta, dp[:, None] * delta,
                          ddp[:, None] * delta, self.name)


# -------------------------------------------------------------------------- scalar laws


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


# ------------------------------------------------------------------------ task space


@dataclass(frozen=True)
class TaskSpaceMotion(Motion):
    """Laws of the independent coordinates (z, theta, phi), mapped to the actuated joints.

    At each time the closed-form :func:`psp3_pin.kinematics.inverse_kinematics` gives the full
    pose (the parasitic x, y, lambda included) and so a; :func:`psp3_pin.kinematics.
    rates_from_task` gives da and dda from the exact rates and accelerations of the laws (the
    differentiated closure, solved exactly). Outside [0, duration] each law continues as it
    defines itself (:class:`Sine` continues, :class:`QuinticScalar` holds its end value).

    Attributes:
        params: the robot.
        z: law of the height of the platform centre P in {B} [m].
        theta: law of the rotation about x of {B} [rad].
        phi: law of the rotation about the rotated y axis [rad].
        duration: nominal length, > 0 [s].
        name: a label.
        check_limits: check the joint limits of ``params`` at every evaluated sample.

    Raises:
        InvalidParameter: ``params`` is not a Psp3Params, a law is not a :class:`ScalarLaw`,
            or ``duration <= 0``.
    """

    params: Psp3Params
    z: ScalarLaw
    theta: ScalarLaw
    phi: ScalarLaw
    duration: float = 2.0
    name: str = "task"
    check_limits: bool = True

    def __post_init__(self) -> None:
        if not isinstance(self.params, Psp3Params):
            raise InvalidParameter("params", self.params, "expected a Psp3Params")
        for name in ("z", "theta", "phi"):
            law = getattr(self, name)
            if not isinstance(law, ScalarLaw):
                raise InvalidParameter(name, law, "expected a ScalarLaw (Sine, QuinticScalar)")
        object.__setattr__(self, "duration", _positive("duration", self.duration))
        if not isinstance(self.name, str):
            raise InvalidParameter("name", self.name, "expected a string")

    def state(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration at one time (compiled; for simulators).

        The same numbers as :meth:`evaluate` (the closed-form inverse kinematics and task
        rates, tested to 1e-13), computed by a compiled kernel; a sample the kernel refuses
        goes through :meth:`evaluate`, which raises the documented error.

        Args:
            t: the time [s].

        Returns:
            (a, da, dda), each of shape (3,) [m, m/s, m/s^2].
        """
        from .fast import _pose as _kernels
        from .fast.layout import buffers, pack

        cache = self.__dict__.get("_kernel_cache")
        if cache is None:
            cache = (pack(self.params), buffers()[0], np.zeros(9, dtype=np.int64))
            object.__setattr__(self, "_kernel_cache", cache)
        par, work, piv = cache
        tt = float(t)
        laws = [law.evaluate(tt) for law in (self.z, self.theta, self.phi)]
        task = np.array([[float(np.asarray(v).reshape(-1)[0]) for v in law] for law in laws]
                        ).T.reshape(-1)
        out = np.empty(9)
        if _kernels.task_state(par, task, bool(self.check_limits), out, work, piv):
            return super().state(tt)
        return out[0:3].copy(), out[3:6].copy(), out[6:9].copy()

    def evaluate(self, t: float | np.ndarray) -> Trajectory:
        """The actuated trajectory at time(s) ``t``, with ``task`` filled.

        See :meth:`Motion.evaluate`.

        Raises:
            ShapeError: ``t`` is not a finite scalar or a strictly increasing (N,) array.
            WorkspaceError: the pose at a sample is outside the workspace or (with
                ``check_limits``) beyond a joint limit; the error names the sample.
            SingularConfiguration: the rate system is singular at a sample.
        """
        tt, _ = _times(t)
        if tt.size > 1:
            k = _first_not_increasing(tt)
            if k is not None:
                raise ShapeError("t", "strictly increasing", f"t[{k}] <= t[{k - 1}]", row=k)
        (z, dz, ddz), (th, dth, ddth), (ph, dph, ddph) = (
            law.evaluate(tt) for law in (self.z, self.theta, self.phi))
        pose = kin.inverse_kinematics(self.params, z, th, ph, check_limits=self.check_limits)
        rates = kin.rates_from_task(self.params, pose, dz, dth, dph, ddz, ddth, ddph)
        return Trajectory(tt, pose.a, rates.da, rates.dda, self.name,
                          task=np.stack([z, th, ph], axis=1))


# ----------------------------------------------------------------------- named motions


def seed(params: Psp3Params | None = None) -> JointSinusoid:
    """The paper's trajectory (Table 3) as displacements of the actuated joints from home.

    The paper gives ``d_1 = 5/3 sin(5 t)``, ``d_2 = 5/6 sin(2 t)``, ``d_3 = 0`` for t in
    [0, 2] s, without units. They are read here as **centimetres** of displacement of each
    actuated joint from its home height: ``a_i(t) = home_a_i + 0.01 d_i(t)`` [m]. Read as metres
    they are impossible for the paper's robot (beyond any stroke, and a platform tilt past
    80 deg). Velocities and accelerations are the exact derivatives.

    Args:
        params: the robot, for ``home_a``; default :class:`Psp3Params` (home 0.5 m).

    Returns:
        the motion, named ``"seed"``, with ``duration = 2`` s.
    """
    params = params or Psp3Params()
    return JointSinusoid(offset=params.home_a, amplitude=(0.01 * 5.0 / 3.0, 0.01 * 5.0 / 6.0, 0.0),
                         omega=(5.0, 2.0, 0.0), duration=2.0, name="seed")


def aggressive(params: Psp3Params | None = None) -> TaskSpaceMotion:
    """A fast, large task-space motion for tests and benchmarks.

    Over 2 s: ``z = z_home + 0.04 sin(2 pi 2.5 t)`` [m] (heave acceleration amplitude
    0.04 (5 pi)^2 = 9.87 m/s^2, about 1 g), ``theta = 18 deg sin(2 pi 1.5 t)``,
    ``phi = 15 deg cos(2 pi 1.0 t)``. ``z_home`` is the height of the home pose
    (0.5 m for the default parameters). With the default parameters it stays within the joint
    limits: a in [0.381, 0.604] m, b in [0.175, 0.203] m, |lambda| <= 2.4 deg.

    Args:
        params: the robot; default :class:`Psp3Params`.

    Returns:
        the motion, named ``"aggressive"`` (limits are checked when it is evaluated).
    """
    params = params or Psp3Params()
    z_home = float(kin.direct_kinematics(params, np.array(params.home_a),
                                         check_limits=False).position[2])
    return TaskSpaceMotion(
        params,
        z=Sine(z_home, 0.04, 2.0 * math.pi * 2.5),
        theta=Sine(0.0, math.radians(18.0), 2.0 * math.pi * 1.5),
        phi=Sine(0.0, math.radians(15.0), 2.0 * math.pi * 1.0, phase=0.5 * math.pi),
        duration=2.0, name="aggressive")


_REGISTRY = {"seed": seed, "aggressive": aggressive}

#: Names accepted by :func:`named`.
NAMES = tuple(_REGISTRY)


def named(name: str, params: Psp3Params | None = None) -> Motion:
    """A motion by name: ``"seed"`` (:func:`seed`) or ``"aggressive"`` (:func:`aggressive`).

    Raises:
        InvalidParameter: an unknown name; the message lists the valid ones.
    """
    if not isinstance(name, str) or name not in _REGISTRY:
        raise InvalidParameter("trajectory", name, "expected one of " + ", ".join(NAMES))
    return _REGISTRY[name](params)


# --------------------------------------------------------------------------------- CSV


def _read_table(path: Path) -> tuple[dict[str, int], list[list[float]], list[int]]:
    """Header index, numeric rows and their line numbers, for the required columns."""
    where = str(path)
    if path.is_dir():
        raise InvalidParameter("trajectory", where, "is a directory; give a CSV file")
    if not path.is_file():
        raise InvalidParameter("trajectory", where, "no such file")
    try:
        with path.open("r", newline="", encoding="utf-8-sig") as handle:
            reader = csv.reader(handle)
            header: list[str] | None = None
            rows: list[list[str]] = []
            lines: list[int] = []
            for raw in reader:
                if not raw or all(not cell.strip() for cell in raw) or raw[0].lstrip()[:1] == "#":
                    continue
                if header is None:
                    header = [cell.strip() for cell in raw]
                    continue
                rows.append(raw)
                lines.append(reader.line_num)
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise InvalidParameter("trajectory", where, f"cannot read the CSV file ({exc})") from None
    if header is None:
        raise InvalidParameter("trajectory", where, "the file has no header line")
    duplicates = sorted({h for h in header if header.count(h) > 1})
    if duplicates:
        raise InvalidParameter("trajectory", where, f"duplicate columns {duplicates}")
    index = {h: k for k, h in enumerate(header)}
    missing = [c for c in ("t", "a1", "a2", "a3") if c not in index]
    if missing:
        raise InvalidParameter("trajectory", where,
                               f"missing column(s) {', '.join(missing)}; the header must name "
                               f"t, a1, a2, a3 (got {', '.join(header)})")
    wanted = ["t", "a1", "a2", "a3"]
    present = [c for c in _DERIVATIVE_COLUMNS if c in index]
    if len(present) == len(_DERIVATIVE_COLUMNS):
        wanted += list(_DERIVATIVE_COLUMNS)
    elif present:
        absent = [c for c in _DERIVATIVE_COLUMNS if c not in index]
        raise InvalidParameter("trajectory", where, f"has the derivative column(s) "
                               f"{', '.join(present)} but not {', '.join(absent)}: give all six "
                               "of da1..3, dda1..3 (used as given) or none (derivatives from a "
                               "spline through the positions)")
    values: list[list[float]] = []
    for raw, line in zip(rows, lines, strict=True):
        if len(raw) != len(header):
            raise InvalidParameter("trajectory", where, f"line {line}: {len(raw)} fields, the "
                                   f"header has {len(header)}")
        row = []
        for col in wanted:
            text = raw[index[col]].strip()
            try:
                if "_" in text:  # float() would read 1_0 as 10
                    raise ValueError(text)
                row.append(float(text))
            except ValueError:
                raise InvalidParameter("trajectory", where, f"line {line}: column {col}: cannot "
                                       f"parse {text!r} as a number") from None
        values.append(row)
    return {c: k for k, c in enumerate(wanted)}, values, lines


def from_csv(path: str | Path, *, smoothing: float | str | None = None) -> Trajectory:
    """Read a trajectory of the actuated joints from a CSV file (the file is only read).

    The first line that is not blank and does not start with ``#`` is the header; the same
    lines are skipped below it. Required columns: ``t`` [s], ``a1, a2, a3`` [m], in any order;
    extra columns are ignored.

    Derivatives:

    - If all of ``da1, da2, da3, dda1, dda2, dda3`` are present, positions and derivatives are
      used exactly as given (``smoothing`` is then ignored).
    - If none of them is present, the derivatives are those of a spline per column (a partial
      set is refused). They are **not exact**: they approximate the derivatives of the law
      that was sampled, with an error that grows with the sample spacing and the noise.

      - ``smoothing=None``: the given positions are kept and the derivatives are those of the
        interpolating quintic spline through them, ``scipy.interpolate.make_interp_spline(t,
        a_i, k=5)`` (not-a-knot end conditions; least accurate at the first and last few
        samples).
      - ``smoothing=lam`` (a number >= 0) or ``"gcv"``: a cubic smoothing spline,
        ``scipy.interpolate.make_smoothing_spline(t, a_i, lam=lam)`` (``lam=None``, the
        generalized cross-validation choice, for ``"gcv"``); the positions are **replaced** by
        the spline's values. It is a natural cubic spline: the accelerations are piecewise linear
        and forced to zero at the first and last sample, so they are wrong near the ends unless
        the motion starts and ends at zero acceleration.

    Args:
        path: the CSV file.
        smoothing: ``None``, a smoothing parameter >= 0 (in the units of scipy's ``lam``), or
            ``"gcv"``.

    Returns:
        the trajectory, named after the file's stem, with ``task = None``.

    Raises:
        InvalidParameter: the file is missing or unreadable, has no header, lacks a required
            column, has some but not all six derivative columns, has a line with a wrong number
            of fields or an unparsable number (``1_0`` included; the line is named), has fewer
            than :data:`MIN_CSV_SAMPLES` samples, or ``smoothing`` is invalid.
        ShapeError: a value is NaN/inf or the time is not strictly increasing; ``row`` is the
            offending sample (0-based, counting data rows), and the message names the line.
    """
    path = Path(path)
    where = str(path)
    if not (smoothing is None or (isinstance(smoothing, str) and smoothing == "gcv")):
        valid = (not isinstance(smoothing, (bool, str))
                 and isinstance(smoothing, (int, float, np.integer, np.floating))
                 and math.isfinite(smoothing) and smoothing >= 0.0)
        if not valid:
            raise InvalidParameter("smoothing", smoothing,
                                   'expected None, a finite number >= 0, or "gcv"')
    cols, values, lines = _read_table(path)
    if len(values) < MIN_CSV_SAMPLES:
        raise InvalidParameter("trajectory", where, f"{len(values)} samples; at least "
                               f"{MIN_CSV_SAMPLES} are needed")
    data = np.array(values, dtype=float)
    bad = ~np.all(np.isfinite(data), axis=1)
    if np.any(bad):
        k = int(np.argmax(bad))
        raise ShapeError("trajectory", "finite numbers", "NaN or inf", row=k,
                         detail=f"{where} line {lines[k]}")
    t = data[:, cols["t"]]
    k = _first_not_increasing(t)
    if k is not None:
        raise ShapeError("t", "strictly increasing", f"t = {t[k]!r} after {t[k - 1]!r}", row=k,
                         detail=f"{where} line {lines[k]}")
    a = data[:, [cols["a1"], cols["a2"], cols["a3"]]]
    if "da1" in cols:
        da = data[:, [cols[f"da{i}"] for i in (1, 2, 3)]]
        dda = data[:, [cols[f"dda{i}"] for i in (1, 2, 3)]]
        return Trajectory(t, a, da, dda, path.stem)
    from scipy.interpolate import make_interp_spline, make_smoothing_spline

    try:
        with np.errstate(all="ignore"):
            if smoothing is None:
                spline = make_interp_spline(t, a, k=5, axis=0)
                da, dda = spline.derivative(1)(t), spline.derivative(2)(t)
            else:
                lam = None if smoothing == "gcv" else float(smoothing)
                splines = [make_smoothing_spline(t, a[:, i], lam=lam) for i in range(3)]
                a = np.stack([s(t) for s in splines], axis=1)
                da = np.stack([s.derivative(1)(t) for s in splines], axis=1)
                dda = np.stack([s.derivative(2)(t) for s in splines], axis=1)
    except (ValueError, np.linalg.LinAlgError) as exc:
        raise InvalidParameter("smoothing" if smoothing is not None else "trajectory",
                               smoothing if smoothing is not None else where,
                               f"the spline fit of {where} failed ({exc}); give the derivative "
                               "columns da1..3, dda1..3, or another smoothing") from None
    if not (np.all(np.isfinite(da)) and np.all(np.isfinite(dda)) and np.all(np.isfinite(a))):
        raise InvalidParameter("smoothing" if smoothing is not None else "trajectory",
                               smoothing if smoothing is not None else where,
                               f"the spline fit of {where} is not finite (samples too close "
                               "together, or an extreme smoothing); give the derivative columns")
    return Trajectory(t, a, da, dda, path.stem)
