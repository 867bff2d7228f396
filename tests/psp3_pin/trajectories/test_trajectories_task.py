"""Task-space motions: round trips through the kinematics, limits, one-time state."""

from __future__ import annotations

import math

import numpy as np
import pytest
from trajectory_motions import MOTIONS, PARAMS

from psp3_pin import kinematics as kin
from psp3_pin.trajectories import Sine, TaskSpaceMotion


def test_evaluate_scalar_time_and_state():
    motion = MOTIONS["aggressive"]
    one = motion.evaluate(0.37)
    assert len(one) == 1 and one.a.shape == (1, 3) and one.task.shape == (1, 3)
    a, da, dda = motion.state(0.37)
    batch = motion.evaluate(np.array([0.1, 0.37]))
    np.testing.assert_allclose(a, batch.a[1], rtol=0, atol=1e-15)
    np.testing.assert_allclose(da, batch.da[1], rtol=0, atol=1e-13)
    np.testing.assert_allclose(dda, batch.dda[1], rtol=0, atol=1e-11)


@pytest.mark.parametrize("key", ["aggressive", "task"])
def test_task_space_round_trip(key):
    traj = MOTIONS[key].sample(301)
    pose = kin.direct_kinematics(PARAMS, traj.a)
    np.testing.assert_allclose(pose.position[:, 2], traj.task[:, 0], rtol=0, atol=1e-10)
    np.testing.assert_allclose(pose.angles[:, :2], traj.task[:, 1:], rtol=0, atol=1e-10)
    # the rates too: actuated rates back to the task rates
    rates = kin.rates_from_actuated(PARAMS, pose, traj.da, traj.dda)
    motion = MOTIONS[key]
    for col, law in enumerate((motion.z, motion.theta, motion.phi)):
        _, dx, ddx = law.evaluate(traj.t)
        got_d = rates.velocity[:, 2] if col == 0 else rates.angle_rates[:, col - 1]
        got_dd = rates.acceleration[:, 2] if col == 0 else rates.angle_accelerations[:, col - 1]
        np.testing.assert_allclose(got_d, dx, rtol=0, atol=1e-9)
        np.testing.assert_allclose(got_dd, ddx, rtol=0, atol=1e-8)


def test_task_space_limits_checked():
    from psp3_pin.errors import WorkspaceError

    motion = TaskSpaceMotion(PARAMS, Sine(0.5, 0.0, 1.0), Sine(0.0, math.radians(50), 1.0),
                             Sine(0.0, 0.0, 1.0), duration=2.0)
    with pytest.raises(WorkspaceError) as info:
        motion.sample(201)
    assert info.value.sample is not None
    loose = TaskSpaceMotion(PARAMS, motion.z, motion.theta, motion.phi, 2.0, check_limits=False)
    assert len(loose.sample(201)) == 201
