"""Ball-screw conversion and actuator sizing against hand computations."""

from __future__ import annotations

import math

import numpy as np
import pytest

from noc.errors import ShapeError
from psp3_pin.actuators import EXAMPLE_NOTE, BallScrew, SizingReport, sizing
from psp3_pin.errors import InvalidParameter


def test_example_is_labelled():
    screw = BallScrew.example()
    assert screw.lead == 0.005 and screw.efficiency == 0.9
    assert screw.rotor_inertia == 0.0 and screw.screw_inertia == 0.0
    assert "example" in repr(screw) and screw.note == EXAMPLE_NOTE
    assert "example default" in repr(BallScrew(lead=0.01))


def test_speed_and_acceleration():
    screw = BallScrew(lead=0.004)
    np.testing.assert_allclose(screw.motor_speed(0.02), 2 * math.pi * 0.02 / 0.004, rtol=1e-15)
    da = np.array([[0.1, -0.2, 0.0], [0.3, 0.0, -0.05]])
    np.testing.assert_allclose(screw.motor_speed(da), 2 * math.pi * da / 0.004, rtol=1e-15)
    np.testing.assert_allclose(screw.motor_acceleration(da), 2 * math.pi * da / 0.004,
                               rtol=1e-15)
    # 1 m/s on a 5 mm lead = 200 rev/s = 12000 rpm
    assert BallScrew.example().motor_speed(1.0) * 60 / (2 * math.pi) == pytest.approx(12000.0)


def test_torque_formula():
    screw = BallScrew(lead=0.005, efficiency=0.8)
    # 100 N on a 5 mm lead at 80 %: 0.5 / (2 pi 0.8) N m
    assert screw.motor_torque(100.0) == pytest.approx(100 * 0.005 / (2 * math.pi * 0.8),
                                                      rel=1e-15)
    force = np.array([[10.0, -20.0, 30.0], [0.0, 5.0, -5.0]])
    np.testing.assert_allclose(screw.motor_torque(force), force * 0.005 / (2 * math.pi * 0.8),
                               rtol=1e-15)
    # the same efficiency whatever the sign of the force (simple model)
    assert screw.motor_torque(-100.0) == pytest.approx(-screw.motor_torque(100.0), rel=1e-15)


def test_inertia_term():
    screw = BallScrew(lead=0.01, efficiency=1.0, rotor_inertia=2e-5, screw_inertia=1e-5)
    assert screw.inertia == pytest.approx(3e-5)
    # no force: only the rotating inertia, J 2 pi dda / lead
    assert screw.motor_torque(0.0, 4.0) == pytest.approx(3e-5 * 2 * math.pi * 4.0 / 0.01,
                                                         rel=1e-14)
    force, dda = np.array([50.0, -10.0, 0.0]), np.array([1.0, 2.0, -3.0])
    want = force * 0.01 / (2 * math.pi) + 3e-5 * 2 * math.pi * dda / 0.01
    np.testing.assert_allclose(screw.motor_torque(force, dda), want, rtol=1e-14)
    with pytest.raises(ShapeError):
        screw.motor_torque(force, dda[:2])
    with pytest.raises(ShapeError):
        screw.motor_torque(np.array([1.0, np.nan, 0.0]))
    with pytest.raises(ShapeError):
        screw.motor_speed("fast")


@pytest.mark.parametrize("bad", [
    dict(lead=0.0), dict(lead=-0.005), dict(lead=math.nan), dict(lead="5mm"), dict(lead=True),
    dict(lead=0.005, efficiency=0.0), dict(lead=0.005, efficiency=1.2),
    dict(lead=0.005, efficiency=-0.5), dict(lead=0.005, rotor_inertia=-1e-6),
    dict(lead=0.005, screw_inertia=-1e-6), dict(lead=0.005, screw_inertia=math.inf),
])
def test_invalid_screw(bad):
    with pytest.raises(InvalidParameter):
        BallScrew(**bad)


def test_efficiency_one_is_valid():
    assert BallScrew(lead=0.005, efficiency=1).efficiency == 1.0


def test_sizing_constant_force():
    t = np.linspace(0.0, 2.0, 11)
    force = np.tile([10.0, -20.0, 0.0], (11, 1))
    da = np.tile([0.1, 0.2, -0.3], (11, 1))
    report = sizing(t, force, da)
    assert isinstance(report, SizingReport)
    assert report.duration == 2.0 and report.samples == 11
    np.testing.assert_allclose(report.peak_force, [10, 20, 0], rtol=1e-15)
    np.testing.assert_allclose(report.rms_force, [10, 20, 0], rtol=1e-14)
    np.testing.assert_allclose(report.peak_power, [1, 4, 0], rtol=1e-14)
    np.testing.assert_allclose(report.rms_power, [1, 4, 0], rtol=1e-14)
    np.testing.assert_allclose(report.peak_speed, [0.1, 0.2, 0.3], rtol=1e-15)
    assert report.screw is None and report.peak_torque is None and report.rms_torque is None
    assert "peak |force| [N]" in report.table() and "torque" not in report.table()


def test_sizing_sinusoid_with_screw():
    n, period = 4001, 0.5
    t = np.linspace(0.0, 2.0, n)  # four whole periods
    w = 2 * math.pi / period
    amp = np.array([100.0, 50.0, 10.0])
    force = amp * np.sin(w * t)[:, None]
    vel = np.array([0.2, 0.1, 0.05])
    da = vel * np.cos(w * t)[:, None]
    dda = -vel * w * np.sin(w * t)[:, None]
    screw = BallScrew(lead=0.005, efficiency=0.9, rotor_inertia=1e-5)
    report = sizing(t, force, da, dda, screw)
    np.testing.assert_allclose(report.peak_force, amp, rtol=1e-6)
    np.testing.assert_allclose(report.rms_force, amp / math.sqrt(2), rtol=1e-6)
    # F da = amp vel sin cos = amp vel sin(2wt) / 2: peak amp vel / 2, RMS amp vel / (2 sqrt 2)
    np.testing.assert_allclose(report.peak_power, amp * vel / 2, rtol=1e-6)
    np.testing.assert_allclose(report.rms_power, amp * vel / (2 * math.sqrt(2)), rtol=1e-6)
    np.testing.assert_allclose(report.peak_speed, vel, rtol=1e-15)
    # torque = (amp lead / (2 pi eta) - J 2 pi vel w / lead) sin(wt): one sinusoid
    tau_amp = np.abs(amp * 0.005 / (2 * math.pi * 0.9) - 1e-5 * 2 * math.pi * vel * w / 0.005)
    np.testing.assert_allclose(report.peak_torque, tau_amp, rtol=1e-6)
    np.testing.assert_allclose(report.rms_torque, tau_amp / math.sqrt(2), rtol=1e-6)
    np.testing.assert_allclose(report.peak_motor_speed, 2 * math.pi * vel / 0.005, rtol=1e-15)
    np.testing.assert_allclose(report.peak_motor_rpm, 60 * vel / 0.005, rtol=1e-14)
    table = report.table()
    lines = table.splitlines()
    assert "leg 1" in lines[0] and "leg 3" in lines[0]
    assert any(line.startswith("peak motor speed [rpm]") for line in lines)
    assert "BallScrew" in table and str(report) == table
    with pytest.raises(ValueError):
        report.peak_force[0] = 0.0  # read-only


def test_sizing_validation():
    t = np.linspace(0.0, 1.0, 5)
    good = np.ones((5, 3))
    with pytest.raises(ShapeError):
        sizing(t, np.ones((4, 3)), good)
    with pytest.raises(ShapeError):
        sizing(t, good, np.ones((5, 2)))
    with pytest.raises(ShapeError):
        sizing(t, good, good, np.ones((5,)))
    with pytest.raises(ShapeError):
        sizing(t[:1], good[:1], good[:1])
    with pytest.raises(ShapeError):
        sizing(t[:, None], good, good)
    with pytest.raises(ShapeError) as info:
        sizing(np.array([0.0, 0.1, 0.3, 0.2, 0.4]), good, good)
    assert info.value.row == 3
    bad = good.copy()
    bad[2, 1] = np.nan
    with pytest.raises(ShapeError) as info:
        sizing(t, bad, good)
    assert info.value.row == 2
    with pytest.raises(InvalidParameter):
        sizing(t, good, good, screw="ballscrew")
    with pytest.raises(InvalidParameter):
        sizing(t, good, good, screw=BallScrew(lead=0.005, rotor_inertia=1e-5))  # needs dda
    assert sizing(t, good, good, screw=BallScrew.example()).peak_torque is not None
