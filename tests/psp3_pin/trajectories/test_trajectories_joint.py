"""Joint-space motions: the quintic's boundary conditions, parameters validated."""

from __future__ import annotations

import numpy as np
import pytest

from psp3_pin.errors import InvalidParameter
from psp3_pin.trajectories import Quintic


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
