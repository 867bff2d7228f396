"""FourierMotion: the series, its exact derivatives, periodicity, band limit, validation."""

from __future__ import annotations

import numpy as np
import pytest

from noc.errors import ShapeError
from psp3_pin.errors import InvalidParameter
from psp3_pin.trajectories import FourierMotion, JointSinusoid

RNG = np.random.default_rng(3)
MOTION = FourierMotion((0.5, 0.48, 0.52), RNG.normal(0, 0.01, (3, 4)),
                       RNG.normal(0, 0.01, (3, 4)), period=1.7)


def test_derivatives_are_exact_against_richardson_differences():
    t = np.linspace(-0.3, 2.1, 37)
    tr = MOTION.evaluate(t)

    def diff(f, h):  # Richardson-extrapolated central differences, error O(h^4)
        d1 = (f(t + h) - f(t - h)) / (2 * h)
        d2 = (f(t + h / 2) - f(t - h / 2)) / h
        return (4 * d2 - d1) / 3

    h = 1e-3
    da = diff(lambda s: MOTION.evaluate(s).a, h)
    dda = diff(lambda s: MOTION.evaluate(s).da, h)
    assert np.abs(da - tr.da).max() / np.abs(tr.da).max() < 1e-9
    assert np.abs(dda - tr.dda).max() / np.abs(tr.dda).max() < 1e-9


def test_the_series_by_hand_periodic_with_mean_a0():
    t = np.linspace(0.0, MOTION.period, 400, endpoint=False)
    tr = MOTION.evaluate(t)
    w = 2 * np.pi / MOTION.period
    for j in range(3):
        ref = MOTION.offset[j] + sum(MOTION.sine[j, k] * np.sin((k + 1) * w * t)
                                     + MOTION.cosine[j, k] * np.cos((k + 1) * w * t)
                                     for k in range(4))
        np.testing.assert_allclose(tr.a[:, j], ref, rtol=0, atol=1e-15)
    np.testing.assert_allclose(tr.a.mean(axis=0), MOTION.offset, rtol=0, atol=1e-15)
    later = MOTION.evaluate(t + 3 * MOTION.period)
    for name in ("a", "da", "dda"):
        np.testing.assert_allclose(getattr(later, name), getattr(tr, name), rtol=0,
                                   atol=1e-12 * np.abs(getattr(tr, name)).max())


def test_band_limited_spectrum_holds_harmonics_1_to_K_only():
    n = 256
    a = MOTION.evaluate(np.arange(n) * MOTION.period / n).a
    spectrum = np.abs(np.fft.rfft(a - a.mean(axis=0), axis=0)) / n
    assert spectrum[1:5].max() > 1e-3
    assert spectrum[5:].max() < 1e-15


def test_one_harmonic_is_a_sinusoid_and_state_matches_evaluate():
    amp, w = np.array([0.02, 0.01, 0.03]), 2 * np.pi / 2.0
    f = FourierMotion((0.5, 0.5, 0.5), amp[:, None], np.zeros((3, 1)), period=2.0)
    s = JointSinusoid((0.5, 0.5, 0.5), tuple(amp), (w, w, w))
    t = np.linspace(0, 2, 11)
    for name in ("a", "da", "dda"):
        np.testing.assert_allclose(getattr(f.evaluate(t), name), getattr(s.evaluate(t), name),
                                   rtol=0, atol=1e-15)
    a, da, dda = f.state(0.37)
    one = f.evaluate(np.array([0.37]))
    np.testing.assert_array_equal(a, one.a[0])
    np.testing.assert_array_equal(dda, one.dda[0])
    assert f.duration == 2.0 and f.harmonics == 1 and f.sample(5).t[-1] == 2.0


def test_vector_round_trip():
    again = FourierMotion.from_vector(MOTION.offset, MOTION.vector(), 4, MOTION.period)
    np.testing.assert_array_equal(again.sine, MOTION.sine)
    np.testing.assert_array_equal(again.cosine, MOTION.cosine)
    with pytest.raises(InvalidParameter, match=r"shape \(24,\)"):
        FourierMotion.from_vector(MOTION.offset, MOTION.vector()[:-1], 4, MOTION.period)


@pytest.mark.parametrize("bad", [
    dict(sine=np.zeros((2, 3)), cosine=np.zeros((2, 3))),
    dict(sine=np.zeros((3, 2)), cosine=np.zeros((3, 3))),
    dict(sine=np.full((3, 2), np.nan), cosine=np.zeros((3, 2))),
    dict(sine=np.zeros((3, 0)), cosine=np.zeros((3, 0))),
    dict(sine="x", cosine=np.zeros((3, 1))),
    dict(sine=np.zeros((3, 1)), cosine=np.zeros((3, 1)), period=0.0),
    dict(sine=np.zeros((3, 1)), cosine=np.zeros((3, 1)), duration=-1.0),
])
def test_invalid_coefficients_are_refused(bad):
    with pytest.raises(InvalidParameter):
        FourierMotion((0.5, 0.5, 0.5), **bad)


def test_times_validated_and_coefficients_read_only():
    with pytest.raises(ShapeError):
        MOTION.evaluate(np.array([0.0, np.nan]))
    with pytest.raises(ValueError):
        MOTION.sine[0, 0] = 1.0
