"""Psp3Params: seed values, validation with the documented error, text overrides."""

import math

import numpy as np
import pytest

from psp3_pin import InvalidParameter, Psp3Params
from psp3_pin.cli._overrides import params_from_overrides


def test_seed_values():
    p = Psp3Params()
    assert p.rail_radii == (0.18, 0.18, 0.18)
    assert p.rail_angles == pytest.approx((0.0, 2 * math.pi / 3, 4 * math.pi / 3))
    assert p.slider_mass == 0.5 and p.platform_mass == 1.0
    assert np.allclose(p.inertia_matrix, np.diag([5.655e-3, 5.655e-3, 1.131e-2]), atol=0)
    assert p.gravity == (0.0, 0.0, -9.81) and p.home_a == (0.5, 0.5, 0.5)
    assert np.allclose(p.rail_points[1], [-0.09, 0.18 * math.sqrt(3) / 2, 0.0])
    with pytest.raises(AttributeError):
        p.slider_mass = 1.0  # frozen


@pytest.mark.parametrize("changes, field", [
    ({"slider_mass": -0.1}, "slider_mass"),
    ({"platform_mass": 0.0}, "platform_mass"),
    ({"slider_mass": float("nan")}, "slider_mass"),
    ({"slider_mass": "heavy"}, "slider_mass"),
    ({"slider_mass": True}, "slider_mass"),
    ({"rail_radii": (0.18, -0.1, 0.18)}, "rail_radii"),
    ({"rail_radii": (0.18, 0.18)}, "rail_radii"),
    ({"rail_angles": (0.0, 0.001, 0.002)}, "rail_angles"),
    ({"rail_angles": (0.0, 3.5, 4.0)}, "rail_angles"),  # a gap over 180 deg
    ({"arm_angles": (0.0, 4.2, 2.1)}, "arm_angles"),    # clockwise
    ({"platform_inertia": ((1e-2, 0, 0), (0, 1e-2, 0), (0, 0, 3e-2))}, "platform_inertia"),
    ({"platform_inertia": ((1e-2, 1e-3, 0), (0, 1e-2, 0), (0, 0, 1e-2))}, "platform_inertia"),
    ({"platform_inertia": ((-1e-3, 0, 0), (0, 1e-2, 0), (0, 0, 1e-2))}, "platform_inertia"),
    ({"platform_inertia": ((1e-2, 0), (0, 1e-2))}, "platform_inertia"),
    ({"angle_limit": math.pi / 2}, "angle_limit"),
    ({"a_limits": (0.8, 0.2)}, "a_limits"),
    ({"b_limits": (0.0, 0.35)}, "b_limits"),
    ({"home_a": (0.5, 0.5, 0.9)}, "home_a"),
    ({"gravity": (0.0, 0.0)}, "gravity"),
])
def test_invalid_values_raise_invalid_parameter_naming_the_field(changes, field):
    with pytest.raises(InvalidParameter) as info:
        Psp3Params(**changes)
    assert field in info.value.name
    assert isinstance(info.value, ValueError)


def test_degenerate_base():
    # rails at 0 and 180 deg +- 1e-5 rad: a sliver of a triangle (area 6.5e-7 m^2)
    with pytest.raises(InvalidParameter) as info:
        Psp3Params(rail_angles=(0.0, math.pi - 1e-5, math.pi + 1e-5))
    assert "degenerate" in str(info.value) or "collinear" in str(info.value)


def test_full_inertia_and_non_symmetric_base_are_accepted():
    inertia = ((6e-3, 4e-4, -2e-4), (4e-4, 5e-3, 3e-4), (-2e-4, 3e-4, 1.0e-2))
    p = Psp3Params(rail_radii=(0.17, 0.19, 0.2), rail_angles=(0.0, 2.0, 4.3),
                   platform_inertia=inertia)
    assert np.allclose(p.inertia_matrix, inertia)
    assert p.replace(slider_mass=0.7).slider_mass == 0.7
    with pytest.raises(InvalidParameter):
        p.replace(slider_mass=-1.0)


def test_text_overrides():
    p = params_from_overrides({"slider_mass": "0.7", "rail_radius": "0.2",
                                   "platform_inertia": "1e-2,1e-2,1.5e-2", "home_a": "0.5,0.5,0.5"})
    assert p.slider_mass == 0.7 and p.rail_radii == (0.2, 0.2, 0.2)
    assert np.allclose(np.diag(p.inertia_matrix), [1e-2, 1e-2, 1.5e-2])
    for bad in ({"wheels": "4"}, {"slider_mass": "x"}, {"slider_mass": "1,2"},
                {"platform_inertia": "1,2"}, {"home_a": "0.5"}):
        with pytest.raises(InvalidParameter):
            params_from_overrides(bad)


@pytest.mark.parametrize("changes", [
    {"rail_radii": (1e160, 1e160, 1e160)}, {"rail_radii": ["a", "b", "c"]},
    {"platform_inertia": ((1 + 1j, 0, 0), (0, 1, 0), (0, 0, 1))}, {"slider_mass": 1e300},
    {"a_limits": [True, False]}, {"home_a": (0.5, 0.5, 1e9)}, {"gravity": (0, 0, -1e9)},
])
def test_values_beyond_any_robot_are_refused(changes):
    with pytest.raises(InvalidParameter):
        Psp3Params(**changes)
