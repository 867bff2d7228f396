"""Ball-screw actuators: from slider forces and motions to motor torques, speeds and sizing.

Each actuated prismatic joint a_i is driven by a rotary motor through a ball screw of lead
``l`` (slider travel per screw revolution). A motor angle q_m moves the slider by
``a = l q_m / (2 pi)``, so ``dq_m = 2 pi da / l``; positive motor rotation raises the slider
(+z of {B}). The paper gives no lead, efficiency or inertia: **every default here is an example
value**, and :meth:`BallScrew.example` says so in its repr.

:func:`sizing` condenses a simulated or computed force history into the numbers used to choose a
motor: peak and RMS force, mechanical power, speed and (with a screw) motor torque and speed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from noc.errors import ShapeError
from noc.validation import as_float_array

from .errors import InvalidParameter
from .validation import finite_number

__all__ = ["EXAMPLE_NOTE", "MIN_EFFICIENCY", "MIN_LEAD", "BallScrew", "SizingReport", "sizing"]

#: The label carried by example values (the paper gives no actuator data).
EXAMPLE_NOTE = "example values: the paper gives no ball-screw lead, efficiency or inertia"

_TWO_PI = 2.0 * math.pi
_RAD_S_TO_RPM = 60.0 / _TWO_PI


def _finite(x: object, name: str) -> np.ndarray:
    arr = as_float_array(x, name)
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise ShapeError(name, "finite", "NaN or inf", row=int(bad[0]) if arr.ndim else None)
    return arr


#: The finest lead accepted [m/rev] (10 um/rev; real screws start near 1 mm/rev).
MIN_LEAD = 1e-5
#: The lowest efficiency accepted (real ball screws are 0.8-0.95; lower is a typo).
MIN_EFFICIENCY = 0.01


@dataclass(frozen=True)
class BallScrew:
    """A ball screw between a rotary motor and an actuated slider. Frozen; validated.

    Efficiency model: the same efficiency ``eta`` divides the screw torque whatever the
    direction of the power flow, ``tau = F l / (2 pi eta)``. This is conservative when the motor
    drives (the true torque) and when the load back-drives the screw (the true torque would be
    ``F l eta / (2 pi)``, smaller).

    Attributes:
        lead: slider travel per screw revolution, > 0 [m/rev].
        efficiency: mechanical efficiency in (0, 1] [-]; the default 0.9 is an **example
            value**.
        rotor_inertia: inertia of the motor rotor about its axis, >= 0 [kg m^2]; default 0
            (neglected).
        screw_inertia: inertia of the screw about its axis (reflected to the motor), >= 0
            [kg m^2]; default 0 (neglected).
        note: a free label shown in the repr (e.g. :data:`EXAMPLE_NOTE`).

    Raises:
        InvalidParameter: a value is not finite, ``lead`` is not in [:data:`MIN_LEAD`, 1],
            ``efficiency`` is not in [:data:`MIN_EFFICIENCY`, 1], or an inertia is negative.
    """

    lead: float
    efficiency: float = 0.9
    rotor_inertia: float = 0.0
    screw_inertia: float = 0.0
    note: str = ""

    def __post_init__(self) -> None:
        for name in ("lead", "efficiency", "rotor_inertia", "screw_inertia"):
            object.__setattr__(self, name, finite_number(name, getattr(self, name)))
        if not MIN_LEAD <= self.lead <= 1.0:
            raise InvalidParameter("lead", self.lead, f"must be in [{MIN_LEAD:g}, 1] m/rev "
                                   "(ball-screw leads are millimetres to centimetres per "
                                   "revolution)")
        if not MIN_EFFICIENCY <= self.efficiency <= 1.0:
            raise InvalidParameter("efficiency", self.efficiency,
                                   f"must be in [{MIN_EFFICIENCY:g}, 1]")
        for name in ("rotor_inertia", "screw_inertia"):
            if not 0.0 <= getattr(self, name) <= 1e3:
                raise InvalidParameter(name, getattr(self, name), "must be in [0, 1e3] kg m^2")
        if not isinstance(self.note, str):
            raise InvalidParameter("note", self.note, "expected a string")

    def __repr__(self) -> str:
        eff = f"{self.efficiency!r}" + (" (example default)" if self.efficiency == 0.9 else "")
        text = (f"BallScrew(lead={self.lead!r} m/rev, efficiency={eff}, rotor_inertia="
                f"{self.rotor_inertia!r} kg m^2, screw_inertia={self.screw_inertia!r} kg m^2")
        return text + (f", note={self.note!r})" if self.note else ")")

    @classmethod
    def example(cls) -> BallScrew:
        """An **example** screw: lead 5 mm/rev, efficiency 0.9, inertias neglected.

        These are example values, not the paper's (it gives none); the repr says so.
        """
        return cls(lead=0.005, efficiency=0.9, note=EXAMPLE_NOTE)

    @property
    def inertia(self) -> float:
        """Total rotating inertia at the motor, rotor plus screw [kg m^2]."""
        return self.rotor_inertia + self.screw_inertia

    def motor_speed(self, da: object) -> np.ndarray:
        """Motor speed ``2 pi da / lead`` [rad/s] from slider velocities ``da`` [m/s], any shape."""
        return _TWO_PI * _finite(da, "da") / self.lead

    def motor_acceleration(self, dda: object) -> np.ndarray:
        """Motor acceleration ``2 pi dda / lead`` [rad/s^2] from ``dda`` [m/s^2], any shape."""
        return _TWO_PI * _finite(dda, "dda") / self.lead

    def motor_torque(self, force: object, dda: object = None) -> np.ndarray:
        """Motor torque that produces a slider force and acceleration.

        ``tau = force lead / (2 pi efficiency) + (rotor_inertia + screw_inertia) 2 pi dda /
        lead``, with the simple efficiency model of the class docstring.

        Args:
            force: the slider force along +z of {B} that the dynamic model yields (the actuator
                force tau_a on the slider), any shape [N].
            dda: slider accelerations, the shape of ``force`` [m/s^2]; ``None`` means zero
                (allowed only if the screw has no inertia, or to omit the inertia term
                knowingly: it is then not included).

        Returns:
            the motor torques, the shape of ``force`` [N m].

        Raises:
            ShapeError: a non-numeric or non-finite input, or ``dda`` not the shape of
                ``force``.
        """
        f = _finite(force, "force")
        tau = f * self.lead / (_TWO_PI * self.efficiency)
        if dda is None:
            return tau
        acc = _finite(dda, "dda")
        if acc.shape != f.shape:
            raise ShapeError("dda", f"of shape {f.shape}, like force", acc.shape)
        return tau + self.inertia * _TWO_PI * acc / self.lead


@dataclass(frozen=True, eq=False)
class SizingReport:
    """Actuator sizing numbers per leg. Every array has shape (3,), entry i for leg i + 1.

    RMS values are time-weighted: ``sqrt(trapezoid(x^2, t) / duration)``.

    Attributes:
        duration: ``t[-1] - t[0]`` [s].
        samples: the number of samples N.
        peak_force: max ``|F|`` [N].
        rms_force: RMS of F [N].
        peak_power: max ``|F da|`` [W] (the mechanical power at the slider, driving or braking).
        rms_power: RMS of F da [W].
        peak_speed: max ``|da|`` [m/s].
        screw: the ball screw used, or ``None``.
        peak_torque: max ``|tau|`` at the motor [N m] (``None`` without a screw).
        rms_torque: RMS of tau [N m] (``None`` without a screw).
        peak_motor_speed: max ``|dq_m|`` [rad/s] (``None`` without a screw).
        peak_motor_rpm: the same in revolutions per minute [rpm] (``None`` without a screw).
    """

    duration: float
    samples: int
    peak_force: np.ndarray
    rms_force: np.ndarray
    peak_power: np.ndarray
    rms_power: np.ndarray
    peak_speed: np.ndarray
    screw: BallScrew | None = None
    peak_torque: np.ndarray | None = None
    rms_torque: np.ndarray | None = None
    peak_motor_speed: np.ndarray | None = None
    peak_motor_rpm: np.ndarray | None = None

    def rows(self) -> list[tuple[str, str, np.ndarray]]:
        """The report as (quantity, unit, values (3,)) rows, in table order."""
        rows = [("peak |force|", "N", self.peak_force), ("RMS force", "N", self.rms_force),
                ("peak |power|", "W", self.peak_power), ("RMS power", "W", self.rms_power),
                ("peak |speed|", "m/s", self.peak_speed)]
        if self.screw is not None:
            rows += [("peak |torque|", "N m", self.peak_torque),
                     ("RMS torque", "N m", self.rms_torque),
                     ("peak motor speed", "rad/s", self.peak_motor_speed),
                     ("peak motor speed", "rpm", self.peak_motor_rpm)]
        return rows

    def table(self) -> str:
        """A small aligned text table: one row per quantity, legs as columns."""
        rows = self.rows()
        label = max(len(f"{q} [{u}]") for q, u, _ in rows)
        width = 12
        lines = [f"{'':<{label}}" + "".join(f"{f'leg {i}':>{width}}" for i in (1, 2, 3))]
        for quantity, unit, values in rows:
            cells = "".join(f"{v:>{width}.4g}" for v in values)
            lines.append(f"{f'{quantity} [{unit}]':<{label}}{cells}")
        lines.append(f"over {self.duration:.4g} s, {self.samples} samples")
        if self.screw is not None:
            lines.append(f"screw: {self.screw!r}")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.table()


def _rms(x: np.ndarray, t: np.ndarray) -> np.ndarray:
    return np.sqrt(np.trapezoid(x**2, t, axis=0) / (t[-1] - t[0]))


def sizing(t: object, force: object, da: object, dda: object = None,
           screw: BallScrew | None = None) -> SizingReport:
    """Peak and RMS numbers of the actuators over a trajectory.

    Args:
        t: sample times, strictly increasing, shape (N,), N >= 2 [s].
        force: slider forces along +z of {B} (tau_a of the dynamic model), shape (N, 3) [N].
        da: slider velocities, shape (N, 3) [m/s].
        dda: slider accelerations, shape (N, 3) [m/s^2]; needed for the inertia term of a screw
            with ``rotor_inertia`` or ``screw_inertia`` > 0, otherwise optional.
        screw: the ball screw, for motor torques and speeds; ``None`` to omit them.

    Returns:
        the report.

    Raises:
        ShapeError: a wrong shape, a NaN/inf (the row is named), fewer than 2 samples, or
            times not strictly increasing (the row is named).
        InvalidParameter: ``screw`` is not a :class:`BallScrew`, or it has inertia and ``dda``
            is not given.
    """
    tt = _finite(t, "t")
    if tt.ndim != 1 or tt.shape[0] < 2:
        raise ShapeError("t", "of shape (N,) with N >= 2", tt.shape)
    n = tt.shape[0]
    bad = np.flatnonzero(~(np.diff(tt) > 0.0))
    if bad.size:
        raise ShapeError("t", "strictly increasing", f"t[{bad[0] + 1}] <= t[{bad[0]}]",
                         row=int(bad[0]) + 1)
    arrays = {}
    for name, value in (("force", force), ("da", da), ("dda", dda)):
        if value is None:
            continue
        arr = as_float_array(value, name)
        if arr.shape != (n, 3):
            raise ShapeError(name, f"of shape ({n}, 3), like t", arr.shape)
        arrays[name] = _finite(arr, name)
    f, v = arrays["force"], arrays["da"]
    power = f * v
    report = {
        "duration": float(tt[-1] - tt[0]), "samples": n,
        "peak_force": np.max(np.abs(f), axis=0), "rms_force": _rms(f, tt),
        "peak_power": np.max(np.abs(power), axis=0), "rms_power": _rms(power, tt),
        "peak_speed": np.max(np.abs(v), axis=0),
    }
    if screw is not None:
        if not isinstance(screw, BallScrew):
            raise InvalidParameter("screw", screw, "expected a BallScrew or None")
        if screw.inertia > 0.0 and "dda" not in arrays:
            raise InvalidParameter("dda", None, "the accelerations are needed for the inertia "
                                   "term of a screw with rotor or screw inertia")
        tau = screw.motor_torque(f, arrays.get("dda"))
        speed = np.max(np.abs(screw.motor_speed(v)), axis=0)
        report.update(screw=screw, peak_torque=np.max(np.abs(tau), axis=0),
                      rms_torque=_rms(tau, tt), peak_motor_speed=speed,
                      peak_motor_rpm=speed * _RAD_S_TO_RPM)
    for value in report.values():
        if isinstance(value, np.ndarray):
            value.setflags(write=False)
    return SizingReport(**report)
