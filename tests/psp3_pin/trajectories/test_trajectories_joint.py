"""Joint-space motions: the quintic's boundary conditions, parameters validated, one-time state."""

from __future__ import annotations

import numpy as np
import pytest
from trajectory_motions import MOTIONS, rel_err

from noc.errors import ShapeError
from psp3_pin.errors import InvalidParameter
from psp3_pin.trajectories import JointSinusoid, Quintic


def test_quintic_boundary_conditions():
    start, goal = np.array([0.45, 0.5, 0.55]), np.array([0.55, 0.48, 0.5])
    q = Quintic(start, goal, 1.2)
    traj = q.evaluate(np.array([-1.0, 0.0, 0.6, 1.2, 5.0]))
    np.testing.assert_allclose(traj.a[[0, 1]], [start, start], atol=1e-15)
    np.testing.assert_allclose(traj.a[[3, 4]], [goal, goal], atol=1e-15)
    np.testing.assert_allclose(traj.a[2], 0.5 * (start + goal), atol=1e-15)
    np.testing.assert_array_equal(traj.da[[0, 1, 3, 4]], 0.0)
    np.testing.assert_allclose(traj.dda[[0, 1, 3, 4]], 0.0, atol=1e-15)
    # peak speed of the profile 15 / 8 delta / T at the middle
    np.testing.assert_allclose(traj.da[2], 15.0 / 8.0 * (goal - start) / 1.2, rtol=1e-14)


@pytest.mark.parametrize("bad", [
    dict(start=(0.4, 0.5), goal=(0.5, 0.5, 0.5), duration=1.0),
    dict(start=(0.4, 0.5, np.nan), goal=(0.5, 0.5, 0.5), duration=1.0),
    dict(start=(0.4, 0.5, 0.5), goal=(0.5, 0.5, 0.5), duration=0.0),
    dict(start=(0.4, 0.5, 0.5), goal=(0.5, 0.5, 0.5), duration=-1.0),
])
def test_motion_parameters_validated(bad):
    with pytest.raises(InvalidParameter):
        Quintic(**bad)


@pytest.mark.parametrize("key", ["seed", "sinusoid", "quintic"])
def test_state_is_the_law_at_one_time(key):
    motion = MOTIONS[key]
    for t in np.linspace(-0.5, motion.duration + 0.5, 41):
        a, da, dda = motion.state(t)
        if isinstance(motion, JointSinusoid):  # the analytic law, written out
            amp, om = np.array(motion.amplitude), np.array(motion.omega)
            arg = om * t + np.array(motion.phase)
            want = (np.array(motion.offset) + amp * np.sin(arg), amp * om * np.cos(arg),
                    -amp * om**2 * np.sin(arg))
        else:
            one = motion.evaluate(np.array([t]))
            want = (one.a[0], one.da[0], one.dda[0])
        for got, exact in zip((a, da, dda), want, strict=True):
            assert got.shape == (3,)
            assert rel_err(got, exact) < 1e-14 or np.max(np.abs(got - exact)) < 1e-15
    with pytest.raises(ShapeError):
        motion.state(float("nan"))
