"""Trajectories of the actuated joints: time laws with exact derivatives, batched over time.

A :class:`Trajectory` is a sampled time law of the three actuated heights a_i with their
velocities and accelerations. A :class:`Motion` is the analytic law itself: it can be evaluated
at any time (a simulator or a controller calls it at arbitrary instants) and sampled uniformly.
Every velocity and acceleration a motion gives is the exact analytic derivative, never a finite
difference. One concept per module:

- :mod:`.base`: :class:`Trajectory` and :class:`Motion`;
- :mod:`.laws`: scalar time laws :class:`ScalarLaw`, :class:`Sine`, :class:`QuinticScalar`;
- :mod:`.joint`: laws in joint space, :class:`JointSinusoid` (periodic) and :class:`Quintic`
  (rest-to-rest, holds its end states outside [0, duration]);
- :mod:`.task`: :class:`TaskSpaceMotion`, laws of the independent coordinates (z, theta, phi)
  mapped to the actuated joints by the closed-form inverse kinematics and its exact rates
  (:mod:`psp3_pin.kinematics`), with a compiled kernel (:mod:`psp3_pin.fast._task`);
- :mod:`.fourier`: :class:`FourierMotion`, a band-limited Fourier series per joint (periodic;
  the exciting trajectories of :mod:`psp3_pin.identification`);
- :mod:`.interpolated`: :class:`InterpolatedMotion`, the piecewise quintic through samples;
- :mod:`.csv_reader`: :func:`from_csv` reads a measured or planned trajectory from a file;
- :mod:`.library`: :func:`seed` is the paper's trajectory (Table 3), :func:`aggressive` a fast,
  large motion for tests and benchmarks, and :func:`named` looks motions up by name.

All quantities are SI: metres, radians, seconds. Heights are along z of the base frame {B}.
"""

from .base import Motion, Trajectory
from .csv_reader import MIN_CSV_SAMPLES, from_csv
from .fourier import FourierMotion
from .interpolated import InterpolatedMotion
from .joint import JointSinusoid, Quintic
from .laws import QuinticScalar, ScalarLaw, Sine
from .library import NAMES, aggressive, named, seed
from .task import TaskSpaceMotion

__all__ = [
    "MIN_CSV_SAMPLES",
    "NAMES",
    "FourierMotion",
    "InterpolatedMotion",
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
