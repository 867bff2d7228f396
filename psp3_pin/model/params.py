"""The parameters of the 3-PSP robot, with the paper's numerical example as defaults.

All quantities are SI: metres, kilograms, radians, seconds. Frames: the base frame {B} has its
origin at the centre of the rail circle, z up; the platform frame {T} has its origin at the
platform centre P. How each seed value follows from the paper is recorded in ``urdf/README.md``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import InvalidParameter
from ..validation import finite_number, pair, real_array, triple

__all__ = ["ANGLE_FIELDS", "MAX_LENGTH", "MAX_MASS", "PARAMETER_INFO", "Psp3Params"]

_THIRDS = (0.0, 2.0 * math.pi / 3.0, 4.0 * math.pi / 3.0)
_SEED_INERTIA = ((5.655e-3, 0.0, 0.0), (0.0, 5.655e-3, 0.0), (0.0, 0.0, 1.131e-2))


#: Bounds beyond any physical 3-PSP, refused before they can overflow: lengths [m], masses [kg].
MAX_LENGTH, MAX_MASS = 1e3, 1e6


def _ccw_gaps(angles: tuple[float, float, float]) -> np.ndarray:
    a = np.asarray(angles)
    return np.mod(np.array([a[1] - a[0], a[2] - a[1], a[0] - a[2]]), 2.0 * math.pi)


@dataclass(frozen=True)
class Psp3Params:
    """Every parameter of the 3-PSP robot. Frozen; validated on construction.

    Attributes:
        rail_radii: distance of each rail i from the z axis of {B}, shape (3,) [m].
        rail_angles: angle g_i of each rail about z of {B}, counter-clockwise, shape (3,) [rad].
            Rail i is the vertical line through ``r_i (cos g_i, sin g_i, 0)``.
        arm_angles: direction of each platform arm in {T}, counter-clockwise, shape (3,) [rad].
            The paper's star has its arms 120 deg apart.
        slider_mass: mass of each slider (centre of mass at the spherical-joint centre) [kg].
        platform_mass: mass of the platform (centre of mass at P) [kg].
        platform_inertia: inertia of the platform about P in {T}, 3x3 symmetric [kg m^2].
        gravity: gravity acceleration in {B}, shape (3,) [m/s^2].
        home_a: actuated positions of the home pose, shape (3,) [m].
        a_limits: (lower, upper) of each actuated joint a_i [m].
        angle_limit: bound on ``|theta_i|``, ``|phi_i|``, ``|lambda_i|`` of each spherical
            joint [rad].
        b_limits: (lower, upper) of each passive prismatic joint b_i [m].
        actuator_effort: force limit of each actuator, written to the URDF [N] (example value:
            the paper gives none).
        actuator_velocity: speed limit of each actuator, written to the URDF [m/s] (example
            value).

    Lengths beyond :data:`MAX_LENGTH` (1 km) and masses or inertias beyond :data:`MAX_MASS`
    (1e6 kg, kg m^2) are refused: no 3-PSP is that large, and they would overflow.

    Raises:
        InvalidParameter: a value is out of range; the message says what is valid.
    """

    rail_radii: tuple[float, float, float] = (0.18, 0.18, 0.18)
    rail_angles: tuple[float, float, float] = _THIRDS
    arm_angles: tuple[float, float, float] = _THIRDS
    slider_mass: float = 0.5
    platform_mass: float = 1.0
    platform_inertia: tuple[tuple[float, float, float], ...] = field(
        default=_SEED_INERTIA)
    gravity: tuple[float, float, float] = (0.0, 0.0, -9.81)
    home_a: tuple[float, float, float] = (0.5, 0.5, 0.5)
    a_limits: tuple[float, float] = (0.2, 0.8)
    angle_limit: float = math.radians(45.0)
    b_limits: tuple[float, float] = (0.05, 0.35)
    actuator_effort: float = 500.0
    actuator_velocity: float = 2.0

    def __post_init__(self) -> None:
        def put(name: str, value: object) -> None:
            object.__setattr__(self, name, value)

        for name in ("rail_radii", "rail_angles", "arm_angles", "gravity", "home_a"):
            put(name, triple(name, getattr(self, name)))
        for name in ("a_limits", "b_limits"):
            put(name, pair(name, getattr(self, name)))
        for name in ("slider_mass", "platform_mass", "angle_limit", "actuator_effort",
                     "actuator_velocity"):
            put(name, finite_number(name, getattr(self, name)))

        if min(self.rail_radii) <= 0.0 or max(self.rail_radii) > MAX_LENGTH:
            raise InvalidParameter("rail_radii", self.rail_radii,
                                   f"each radius must be in (0, {MAX_LENGTH:g}] m")
        for name in ("home_a", "a_limits", "b_limits", "gravity"):
            if max(abs(v) for v in getattr(self, name)) > MAX_LENGTH:
                raise InvalidParameter(name, getattr(self, name),
                                       f"each entry must be within +-{MAX_LENGTH:g}")
        for name in ("slider_mass", "platform_mass"):
            if getattr(self, name) > MAX_MASS:
                raise InvalidParameter(name, getattr(self, name),
                                       f"must be at most {MAX_MASS:g} kg")
        if self.slider_mass < 0.0:
            raise InvalidParameter("slider_mass", self.slider_mass, "must be >= 0 kg")
        if self.platform_mass <= 0.0:
            raise InvalidParameter("platform_mass", self.platform_mass, "must be > 0 kg")
        if not 0.0 < self.angle_limit < math.pi / 2.0:
            raise InvalidParameter("angle_limit", self.angle_limit,
                                   "must be in (0, pi/2) rad: the spherical joint's gimbal "
                                   "singularity is at pi/2")
        if self.actuator_effort <= 0.0 or self.actuator_velocity <= 0.0:
            raise InvalidParameter("actuator_effort/actuator_velocity",
                                   (self.actuator_effort, self.actuator_velocity), "must be > 0")
        if self.b_limits[0] <= 0.0:
            raise InvalidParameter("b_limits", self.b_limits,
                                   "the lower limit must be > 0 m: a collar cannot reach P")
        self._check_inertia()
        self._check_angles()
        self._check_base()
        for i, a in enumerate(self.home_a):
            if not self.a_limits[0] <= a <= self.a_limits[1]:
                raise InvalidParameter("home_a", self.home_a,
                                       f"a{i + 1} must be within a_limits {self.a_limits}")

    def _check_inertia(self) -> None:
        raw = self.platform_inertia
        inertia = real_array("platform_inertia", raw, (3, 3), "a finite real 3x3 matrix")
        if np.abs(inertia).max() > MAX_MASS:
            raise InvalidParameter("platform_inertia", raw,
                                   f"entries must be at most {MAX_MASS:g} kg m^2")
        scale = max(float(np.abs(inertia).max()), 1e-300)
        if np.abs(inertia - inertia.T).max() > 1e-12 * scale:
            raise InvalidParameter("platform_inertia", raw, "must be symmetric")
        principal = np.linalg.eigvalsh(inertia)
        if principal[0] < -1e-12 * scale:
            raise InvalidParameter("platform_inertia", raw,
                                   f"must be positive semi-definite (eigenvalues {principal})")
        i1, i2, i3 = principal
        if i1 + i2 < i3 - 1e-12 * scale:
            raise InvalidParameter("platform_inertia", raw,
                                   "principal moments must satisfy the triangle inequality "
                                   f"(I1 + I2 >= I3); got {principal}")
        put = tuple(tuple(float(v) for v in row) for row in 0.5 * (inertia + inertia.T))
        object.__setattr__(self, "platform_inertia", put)

    def _check_angles(self) -> None:
        for name in ("rail_angles", "arm_angles"):
            gaps = _ccw_gaps(getattr(self, name))
            if not (np.all(gaps > 1e-6) and np.all(gaps < math.pi - 1e-6)
                    and abs(gaps.sum() - 2.0 * math.pi) < 1e-9):
                raise InvalidParameter(
                    name, getattr(self, name),
                    "the three angles must go counter-clockwise with each gap in (0, 180) deg")

    def _check_base(self) -> None:
        v = self.rail_points
        u, w = v[1, :2] - v[0, :2], v[2, :2] - v[0, :2]
        area = 0.5 * abs(float(u[0] * w[1] - u[1] * w[0]))
        size = max(self.rail_radii)
        if area < 1e-4 * size**2:
            raise InvalidParameter("rail_radii/rail_angles", (self.rail_radii, self.rail_angles),
                                   f"the three rails are (nearly) collinear (triangle area "
                                   f"{area:.3g} m^2); the base is degenerate")

    # ----------------------------------------------------------------------------- derived

    @property
    def rail_points(self) -> np.ndarray:
        """V_i, the foot of each rail in {B}, shape (3, 3) (row i is rail i+1) [m]."""
        r = np.asarray(self.rail_radii)
        g = np.asarray(self.rail_angles)
        return np.stack([r * np.cos(g), r * np.sin(g), np.zeros(3)], axis=1)

    @property
    def arm_directions(self) -> np.ndarray:
        """e_i, the unit direction of each platform arm in {T}, shape (3, 3) (row i: arm i+1)."""
        g = np.asarray(self.arm_angles)
        return np.stack([np.cos(g), np.sin(g), np.zeros(3)], axis=1)

    @property
    def inertia_matrix(self) -> np.ndarray:
        """The platform inertia about P in {T} as an array, shape (3, 3) [kg m^2]."""
        return np.array(self.platform_inertia)

    @property
    def gravity_vector(self) -> np.ndarray:
        """Gravity in {B}, shape (3,) [m/s^2]."""
        return np.array(self.gravity)

    def replace(self, **changes: object) -> Psp3Params:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    @classmethod
    def symmetric(cls, rail_radius: float = 0.18, **kwargs: object) -> Psp3Params:
        """Parameters with all three rails at the same radius [m], 120 deg apart."""
        return cls(rail_radii=(rail_radius,) * 3, **kwargs)

    @classmethod
    def field_names(cls) -> list[str]:
        """The names of all parameters."""
        return [f.name for f in dataclasses.fields(cls)]


#: The fields that are angles: radians in the API, degrees on the command line.
ANGLE_FIELDS = ("rail_angles", "arm_angles", "angle_limit")

#: name -> (unit, what is valid) of every parameter, for ``psp3 params`` and the docs. Units
#: are those of the API; angles are given in degrees on the command line.
PARAMETER_INFO: dict[str, tuple[str, str]] = {
    "rail_radius": ("m", f"(0, {MAX_LENGTH:g}]; sets all three rail_radii"),
    "rail_radii": ("m", f"3 values, each in (0, {MAX_LENGTH:g}]; the rails not collinear"),
    "rail_angles": ("rad", "3 values counter-clockwise, each gap in (0, 180) deg"),
    "arm_angles": ("rad", "3 values counter-clockwise, each gap in (0, 180) deg"),
    "slider_mass": ("kg", f"[0, {MAX_MASS:g}]"),
    "platform_mass": ("kg", f"(0, {MAX_MASS:g}]"),
    "platform_inertia": ("kg m^2", "3 (diagonal) or 9 values; symmetric, positive "
                         "semi-definite, principal moments satisfying I1 + I2 >= I3"),
    "gravity": ("m/s^2", f"3 values, each within +-{MAX_LENGTH:g}"),
    "home_a": ("m", "3 values, each within a_limits"),
    "a_limits": ("m", f"lower < upper, within +-{MAX_LENGTH:g}"),
    "angle_limit": ("rad", "(0, 90) deg"),
    "b_limits": ("m", f"0 < lower < upper <= {MAX_LENGTH:g}"),
    "actuator_effort": ("N", "> 0 (example value; the paper gives none)"),
    "actuator_velocity": ("m/s", "> 0 (example value; the paper gives none)"),
}
