"""Scalar laws and every motion: exact derivatives (finite differences), parameters validated."""

from __future__ import annotations

import numpy as np
import pytest
from trajectory_motions import MOTIONS, PARAMS, rel_err

from psp3_pin.errors import InvalidParameter
from psp3_pin.trajectories import JointSinusoid, QuinticScalar, Sine, TaskSpaceMotion


@pytest.mark.parametrize("key", list(MOTIONS))
def test_derivatives_match_finite_differences(key):
    motion = MOTIONS[key]
    # interior times, plus some outside [0, duration] (held or continued laws)
    t = np.linspace(-0.3, motion.duration + 0.3, 97)
    # away from the ends of piecewise laws (the jerk jumps there)
    t = t[(np.abs(t) > 1e-2) & (np.abs(t - motion.duration) > 1e-2)]
    traj = motion.evaluate(t)
    h = 1e-5
    fd_da = (motion.evaluate(t + h).a - motion.evaluate(t - h).a) / (2.0 * h)
    assert rel_err(fd_da, traj.da) < 1e-7
    h2 = 1e-3
    d = {k: motion.evaluate(t + k * h2).da for k in (-2, -1, 1, 2)}
    fd_dda = (-d[2] + 8.0 * d[1] - 8.0 * d[-1] + d[-2]) / (12.0 * h2)
    assert rel_err(fd_dda, traj.dda) < 1e-7


@pytest.mark.parametrize("law", [Sine(0.1, 0.3, 4.0, 0.7), QuinticScalar(-0.2, 0.5, 0.8)])
def test_scalar_law_derivatives(law):
    t = np.linspace(-0.2, 1.0, 61)
    t = t[(np.abs(t) > 1e-2) & (np.abs(t - 0.8) > 1e-2)]  # the quintic's jerk jumps at the ends
    x, dx, ddx = law.evaluate(t)
    h = 1e-5
    assert rel_err((law.evaluate(t + h)[0] - law.evaluate(t - h)[0]) / (2 * h), dx) < 1e-7
    assert rel_err((law.evaluate(t + h)[1] - law.evaluate(t - h)[1]) / (2 * h), ddx) < 1e-7
    assert x.shape == dx.shape == ddx.shape == t.shape


def test_other_parameters_validated():
    with pytest.raises(InvalidParameter):
        JointSinusoid((0.5,) * 3, (0.0,) * 3, (1.0,) * 3, duration=-2.0)
    with pytest.raises(InvalidParameter):
        Sine(0.0, "1", 1.0)
    with pytest.raises(InvalidParameter):
        QuinticScalar(0.0, 1.0, 0.0)
    with pytest.raises(InvalidParameter):
        TaskSpaceMotion(PARAMS, 0.5, Sine(0, 0, 1), Sine(0, 0, 1))
    with pytest.raises(InvalidParameter):
        TaskSpaceMotion("params", Sine(0, 0, 1), Sine(0, 0, 1), Sine(0, 0, 1))
