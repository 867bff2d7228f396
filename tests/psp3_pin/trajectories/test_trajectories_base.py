"""Trajectory and Motion: validation, columns, uniform sampling, bad times."""

from __future__ import annotations

import numpy as np
import pytest
from trajectory_motions import MOTIONS

from noc.errors import ShapeError
from psp3_pin.errors import InvalidParameter
from psp3_pin.trajectories import Trajectory


def test_sample_is_uniform_and_inclusive():
    traj = MOTIONS["quintic"].sample(11)
    np.testing.assert_allclose(traj.t, np.linspace(0.0, 1.2, 11))
    assert traj.duration == pytest.approx(1.2)
    with pytest.raises(InvalidParameter):
        MOTIONS["quintic"].sample(1)


def test_evaluate_rejects_bad_times():
    with pytest.raises(ShapeError) as info:
        MOTIONS["seed"].evaluate(np.array([0.0, 0.2, 0.1]))
    assert info.value.row == 2
    with pytest.raises(ShapeError) as info:
        MOTIONS["aggressive"].evaluate(np.array([0.0, 0.2, 0.2]))
    assert info.value.row == 2
    with pytest.raises(ShapeError):
        MOTIONS["seed"].evaluate(np.array([0.0, np.nan]))
    with pytest.raises(ShapeError):
        MOTIONS["seed"].evaluate(np.zeros((2, 2)))
    with pytest.raises(ShapeError):
        MOTIONS["quintic"].evaluate("0.1")


def test_trajectory_validation_and_columns():
    t = np.array([0.0, 0.1, 0.2])
    a = np.full((3, 3), 0.5)
    traj = Trajectory(t, a, np.zeros((3, 3)), np.zeros((3, 3)), "x")
    assert len(traj) == 3 and traj.duration == pytest.approx(0.2)
    cols = traj.as_columns()
    assert list(cols) == ["t", "a1", "a2", "a3", "da1", "da2", "da3", "dda1", "dda2", "dda3"]
    np.testing.assert_array_equal(cols["a2"], a[:, 1])
    with pytest.raises(ValueError):
        traj.a[0, 0] = 1.0  # read-only
    with pytest.raises(ShapeError) as info:
        Trajectory(np.array([0.0, 0.1, 0.1]), a, a, a)
    assert info.value.row == 2
    with pytest.raises(ShapeError):
        Trajectory(t, a[:2], a, a)
    bad = a.copy()
    bad[1, 2] = np.inf
    with pytest.raises(ShapeError) as info:
        Trajectory(t, a, bad, a)
    assert info.value.row == 1
    with pytest.raises(ShapeError):
        Trajectory(t, a, a, a, task=np.zeros((3, 2)))
