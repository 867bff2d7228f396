"""The exciting trajectory: lower condition number than a plain sinusoid, every limit held on a
fine grid (checked again here by the reference kinematics), deterministic, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

import noc
from psp3_pin import Psp3, Psp3Params
from psp3_pin import kinematics as kin
from psp3_pin.errors import InvalidParameter
from psp3_pin.identification import (
    condition_number,
    limit_violation,
    optimise_excitation,
    plain_sinusoid,
)
from psp3_pin.trajectories import FourierMotion

KW = dict(harmonics=2, samples=21, maxiter=40, seed=1)


@pytest.fixture(scope="module")
def result():
    return optimise_excitation(**KW)


def test_condition_lower_than_the_plain_sinusoid(result):
    assert result.condition < 0.1 * result.baseline_condition
    assert result.condition < 200.0
    # the reported numbers are the scaled base regressor's, recomputed here with numpy
    chain = Psp3().chain("floating")
    base = noc.base_parameters(chain)
    for motion, value in ((result.motion, result.condition),
                          (plain_sinusoid(Psp3Params(), 2.0), result.baseline_condition)):
        tr = motion.evaluate(result.t)
        W = noc.regressor(chain, tr.a, tr.da, tr.dda)[..., base.independent].reshape(-1, 22)
        assert math.isclose(np.linalg.cond(W / np.linalg.norm(W, axis=0)), value, rel_tol=1e-9)
    assert "plain sinusoid" in result.summary() and f"{result.condition:.4g}" in result.summary()


def test_every_limit_holds_on_a_fine_grid(result):
    p = Psp3Params()
    assert result.violation() == dict.fromkeys(
        ("a_limits", "velocity_limit", "b_limits", "angle_limit", "workspace"), 0.0)
    t = np.linspace(0.0, result.motion.period, 20001)
    tr = result.motion.evaluate(t)
    pose = kin.direct_kinematics(p, tr.a)  # raises if a sample leaves the workspace or limits
    kin.check_limits(p, pose)
    assert np.abs(tr.da).max() <= p.actuator_velocity
    # the motion uses the workspace: it is not a tiny wiggle around home
    assert np.abs(tr.a - 0.5).max() > 0.05
    assert np.abs(kin.closure_residual(p, pose)).max() < 1e-12


def test_deterministic_for_a_seed_and_periodic(result):
    again = optimise_excitation(**KW)
    np.testing.assert_array_equal(again.motion.vector(), result.motion.vector())
    other = optimise_excitation(**{**KW, "seed": 2, "maxiter": 1})
    assert not np.array_equal(other.motion.vector(), result.motion.vector())
    a0, a1 = (result.motion.evaluate(np.array([0.0, 2.0])).a)
    np.testing.assert_allclose(a0, a1, atol=1e-15)


def test_planted_fault_the_violation_check_sees_a_broken_limit(result):
    p = Psp3Params()
    big = FourierMotion(p.home_a, 3.0 * result.motion.sine, 3.0 * result.motion.cosine, 2.0)
    v = limit_violation(p, big, 2001)
    assert max(v.values()) > 0.0
    fast = FourierMotion(p.home_a, np.full((3, 1), 0.01), np.zeros((3, 1)), period=0.02)
    assert limit_violation(p, fast, 201)["velocity_limit"] > 0.0
    tilted = FourierMotion(p.home_a, np.array([[0.3], [0.0], [0.0]]), np.zeros((3, 1)), 2.0)
    assert limit_violation(p, tilted, 201)["workspace"] + \
        limit_violation(p, tilted, 201)["angle_limit"] > 0.0


def test_condition_number_of_a_motion_that_sees_nothing_is_inf():
    chain = Psp3().chain("floating")
    base = noc.base_parameters(chain)
    still = np.full((5, 3), 0.5)
    assert condition_number(chain, base, still, np.zeros((5, 3)), np.zeros((5, 3))) == math.inf


@pytest.mark.parametrize("bad", [dict(harmonics=0), dict(period=0.0), dict(samples=5),
                                 dict(cut="nope"), dict(margin=0.5), dict(seed=-1),
                                 dict(params="seed")])
def test_invalid_arguments(bad):
    with pytest.raises(InvalidParameter):
        optimise_excitation(**{**KW, **bad})
