"""The named motions: the paper's seed (Table 3), the aggressive motion, the registry."""

from __future__ import annotations

import math

import numpy as np
import pytest
from trajectory_motions import PARAMS

from psp3_pin import kinematics as kin
from psp3_pin.errors import InvalidParameter
from psp3_pin.trajectories import NAMES, Motion, aggressive, named, seed


def test_seed_matches_table_3_in_centimetres():
    traj = seed().evaluate(np.array([0.0, 0.3, 1.1, 2.0]))
    t = traj.t
    np.testing.assert_allclose(traj.a[1, 0], 0.5 + 0.01 * 5.0 / 3.0 * math.sin(1.5),
                               rtol=0, atol=1e-15)
    np.testing.assert_allclose(traj.a[:, 0], 0.5 + 0.01 * 5 / 3 * np.sin(5 * t), atol=1e-15)
    np.testing.assert_allclose(traj.a[:, 1], 0.5 + 0.01 * 5 / 6 * np.sin(2 * t), atol=1e-15)
    np.testing.assert_allclose(traj.a[:, 2], 0.5, atol=0)
    np.testing.assert_allclose(traj.da[:, 0], 0.01 * 25 / 3 * np.cos(5 * t), atol=1e-15)
    np.testing.assert_allclose(traj.da[:, 1], 0.01 * 10 / 6 * np.cos(2 * t), atol=1e-15)
    np.testing.assert_allclose(traj.dda[:, 0], -0.01 * 125 / 3 * np.sin(5 * t), atol=1e-14)
    np.testing.assert_allclose(traj.dda[:, 1], -0.01 * 20 / 6 * np.sin(2 * t), atol=1e-15)
    np.testing.assert_array_equal(traj.da[:, 2], 0.0)
    assert seed().duration == 2.0 and traj.task is None


def test_seed_follows_home():
    params = PARAMS.replace(home_a=(0.4, 0.45, 0.5))
    np.testing.assert_allclose(seed(params).evaluate(0.0).a[0], (0.4, 0.45, 0.5), atol=0)
    kin.direct_kinematics(PARAMS, seed().sample(401).a)  # inside the workspace and limits


def test_aggressive_within_limits_and_large():
    traj = aggressive().sample(2001)
    pose = kin.direct_kinematics(PARAMS, traj.a, check_limits=False)
    kin.check_limits(PARAMS, pose)  # raises WorkspaceError otherwise
    lo, hi = PARAMS.a_limits
    assert np.all((traj.a > lo) & (traj.a < hi))
    tilt = np.degrees(np.abs(traj.task[:, 1:]))
    assert tilt[:, 0].max() >= 15.0 and tilt[:, 1].max() >= 15.0 - 1e-9
    tilt_normal = np.degrees(np.arccos(pose.rotation[:, 2, 2]))
    assert tilt_normal.max() >= 15.0
    rates = kin.rates_from_actuated(PARAMS, pose, traj.da, traj.dda)
    peak_ddz = np.abs(rates.acceleration[:, 2]).max()
    assert abs(peak_ddz - 9.81) < 0.1 * 9.81
    assert abs(peak_ddz - 0.04 * (5 * math.pi) ** 2) < 1e-6


def test_named_registry():
    assert set(NAMES) == {"seed", "aggressive"}
    assert isinstance(named("seed"), Motion) and named("seed").name == "seed"
    assert named("aggressive").name == "aggressive"
    with pytest.raises(InvalidParameter) as info:
        named("nope")
    assert "seed" in str(info.value) and "aggressive" in str(info.value)
