"""Shared motions and helpers of the trajectory tests (imported by the test files beside it)."""

from __future__ import annotations

import math

import numpy as np

from psp3_pin.model.params import Psp3Params
from psp3_pin.trajectories import (
    JointSinusoid,
    Quintic,
    QuinticScalar,
    Sine,
    TaskSpaceMotion,
    aggressive,
    seed,
)

PARAMS = Psp3Params()


def task_quintic() -> TaskSpaceMotion:
    return TaskSpaceMotion(PARAMS, z=QuinticScalar(0.45, 0.55, 1.5),
                           theta=Sine(0.02, math.radians(10.0), 3.0, phase=0.3),
                           phi=QuinticScalar(math.radians(-12.0), math.radians(8.0), 1.5),
                           duration=1.5, name="mixed")


MOTIONS = {
    "seed": seed(),
    "sinusoid": JointSinusoid((0.45, 0.5, 0.55), (0.02, 0.01, 0.03), (3.0, 7.0, 1.0),
                              phase=(0.1, -0.2, 1.0), duration=3.0),
    "quintic": Quintic((0.45, 0.5, 0.55), (0.55, 0.48, 0.5), 1.2),
    "aggressive": aggressive(),
    "task": task_quintic(),
}


def rel_err(approx: np.ndarray, exact: np.ndarray) -> float:
    return float(np.max(np.abs(approx - exact)) / max(np.max(np.abs(exact)), 1e-300))
