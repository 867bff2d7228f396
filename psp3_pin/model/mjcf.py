"""The 3-PSP in MuJoCo's MJCF, generated from :class:`Psp3Params`: an independent engine.

:func:`mjcf_string` writes the robot as one MuJoCo tree with the joints of the URDF's
``spherical`` cut (``urdf/README.md``), plus two ``<connect>`` equality constraints for the
opened spherical joints of legs 2 and 3, plus a ``<motor>`` on each actuated joint:

```
base (fixed root body, the frame {B})
  slider1  [a1: slide +z at V_1]                   slider mass m_s at S_1
    platform [theta1, phi1, lambda1: hinges x, y, z at S_1; b1: slide -e_1]   {T} at P
      collar2  [b2: slide +e_2]   site loop_2_point_1 at S_2 (platform side)
      collar3  [b3: slide +e_3]   site loop_3_point_1 at S_3
  slider2  [a2: slide +z at V_2]                   site loop_2_point_2 at S_2 (base side)
  slider3  [a3: slide +z at V_3]                   site loop_3_point_2 at S_3
connect loop_2: site loop_2_point_1 = site loop_2_point_2;  connect loop_3 likewise
motor a1, a2, a3: force [N] along +z on slider i, gear 1
```

The joint coordinates are those of Pinocchio's spherical cut, name for name (nq = nv = 9, all
one-dof, the same signs and zeros), so a state maps by joint name with no conversion.

**The spherical joint as three hinges, not a ``ball``.** MuJoCo applies the joints of one body
in their order, each about its axis in the frame the previous ones rotated: three hinges
x, y, z give R = Rx(theta) Ry(phi) Rz(lambda), the URDF's convention, and the hinges and the
slide b1 all sit on the platform body, so the URDF's massless links sph1_x, sph1_y and collar1
disappear (MuJoCo would refuse them, see below). A ``ball`` joint would need a quaternion and a
body-frame angular velocity in qpos/qvel and a conversion of q, dq, ddq both ways; the hinges
need none, and the angles stay within ``angle_limit`` < 90 deg, far from the gimbal singularity.

**No massless moving body: the masses are redistributed exactly.** MuJoCo refuses a body
with a joint whose mass or rotational inertia is zero ("mass and inertia of moving bodies must
be larger than mjMINVAL"). The URDF's collars 2 and 3 are massless and its sliders have zero
rotational inertia. Instead of tiny fictitious masses, the MJCF moves inertia between bodies that
move together, which leaves the closed chain's dynamics unchanged (the tree's M changes, the
constrained motion and the actuator forces do not):

* slider i (i = 2, 3) keeps half of the slider mass; the other half is on collar i, at its
  origin. Both origins are S_i whenever the loop is closed (the connect), so the point mass
  m_s at S_i is the same (kinetic energy 1/2 m_s |dS_i|^2, potential -m_s g . S_i);
* each collar i (2, 3) has a quarter of the platform's rotational inertia J_P (about its own
  origin, in its frame), and the platform keeps half: a collar slides along an arm without
  rotating relative to the platform, so it has the platform's angular velocity, and
  1/2 w^T (J_P / 2 + J_P / 4 + J_P / 4) w = 1/2 w^T J_P w. The factors 1/2 and 1/4 are powers
  of two: the scaled values are exact in binary, and J_P/2, J_P/4 keep J_P's triangle
  inequality (an equality for the flat platform, I_xx + I_yy = I_zz), which MuJoCo checks;
* each slider gets the rotational inertia :data:`SLIDER_ROTATIONAL_INERTIA` [kg m^2] times
  the identity: a slider only translates (its one joint is a vertical slide on the fixed base),
  so its rotational inertia never enters the dynamics.

Hence ``slider_mass`` must be > 0 (a zero slider mass leaves nothing to give the moving
sliders and collars: :class:`~psp3_pin.errors.InvalidParameter`).

**Other settings.** Gravity from :attr:`Psp3Params.gravity` [m/s^2 in {B}]; angles in radians
(``<compiler angle="radian">``); every inertial is explicit (``inertiafromgeom="false"``:
the geoms are visual only, with no mass and no contact, and contacts are disabled); joint
ranges from ``a_limits``, ``angle_limit``, ``b_limits`` (inactive along the test motions);
motors with ``ctrlrange`` +-``actuator_effort`` [N]; a dense constraint Jacobian (``efc_J`` is
(nefc, nv)). The solver settings of the connects (``solref``, ``solimp``), the time step and
the integrator are arguments: MuJoCo's constraints are soft, and ``robots/psp3/README.md``
records how closely the simulation tracks the motion for several settings.

The model has one root body ``base`` under ``<worldbody>`` (with an explicit zero inertial:
Pinocchio's parser wants one on every body), so that Pinocchio's MJCF parser, which reads only
the first top-level body, sees the whole tree: ``pin.buildModelAndConstraintsFromMJCF`` gives
nq = nv = 9 with theta1, phi1, lambda1, b1 as one composite joint ``Composite_theta1`` and the
two connects as point constraints between the sites' frames. Numbers are written as
``repr(float(x))``: the file holds the parameters exactly. Units SI (m, kg, kg m^2, rad, N, s).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..errors import InvalidParameter
from .params import Psp3Params

__all__ = [
    "COLLAR_INERTIA_SHARE",
    "COLLAR_MASS_SHARE",
    "DEFAULT_SOLIMP",
    "DEFAULT_SOLREF",
    "SLIDER_ROTATIONAL_INERTIA",
    "body_inertias",
    "committed_mjcf_path",
    "mjcf_string",
    "regenerate",
]

#: Share of slider i's mass (i = 2, 3) carried by collar i at S_i (the rest stays on slider i).
COLLAR_MASS_SHARE = 0.5
#: Share of the platform's rotational inertia carried by each of collars 2 and 3.
COLLAR_INERTIA_SHARE = 0.25
#: Rotational inertia of each slider [kg m^2] (times the identity): never excited, any value > 0.
SLIDER_ROTATIONAL_INERTIA = 1e-4
#: Default ``solref`` (time constant [s], damping ratio) and ``solimp`` of the connects.
DEFAULT_SOLREF = (0.002, 1.0)
DEFAULT_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)

_REPO_DIR = Path(__file__).resolve().parents[2] / "robots" / "psp3"
_INTEGRATORS = ("Euler", "RK4", "implicit", "implicitfast")


def _num(value: float) -> str:
    return repr(float(value))


def _vec(values: Sequence[float] | np.ndarray) -> str:
    return " ".join(_num(v) for v in values)


def _full_inertia(j: np.ndarray) -> str:
    """MuJoCo's ``fullinertia`` order: ixx iyy izz ixy ixz iyz."""
    return _vec([j[0, 0], j[1, 1], j[2, 2], j[0, 1], j[0, 2], j[1, 2]])


def body_inertias(params: Psp3Params | None = None) -> dict[str, tuple[float, np.ndarray]]:
    """The mass and rotational inertia of each MJCF body (the redistribution of the module doc).

    Args:
        params: the robot; default :class:`Psp3Params` (the paper's example).

    Returns:
        body name -> (mass [kg], rotational inertia (3, 3) about the body's origin, in the body
        frame [kg m^2]), for ``slider1..3``, ``platform``, ``collar2``, ``collar3``. The centre
        of mass of every body is its origin (S_i for sliders and collars, P for the platform).
        Summed per rigid point, they are the URDF's: slider2 + collar2 = ``slider_mass`` at
        S_2, platform + collar2 + collar3 = ``platform_inertia``.

    Raises:
        InvalidParameter: ``params`` is not a :class:`Psp3Params`, or ``slider_mass`` is 0.
    """
    params = _check_params(params)
    ms = params.slider_mass
    jp = params.inertia_matrix
    slider_j = SLIDER_ROTATIONAL_INERTIA * np.eye(3)
    moving = (1.0 - COLLAR_MASS_SHARE) * ms
    return {
        "slider1": (ms, slider_j),
        "slider2": (moving, slider_j),
        "slider3": (moving, slider_j),
        "platform": (params.platform_mass, (1.0 - 2.0 * COLLAR_INERTIA_SHARE) * jp),
        "collar2": (COLLAR_MASS_SHARE * ms, COLLAR_INERTIA_SHARE * jp),
        "collar3": (COLLAR_MASS_SHARE * ms, COLLAR_INERTIA_SHARE * jp),
    }


def _check_params(params: object) -> Psp3Params:
    if params is None:
        params = Psp3Params()
    if not isinstance(params, Psp3Params):
        raise InvalidParameter("params", params, "expected a Psp3Params or None")
    if params.slider_mass <= 0.0:
        raise InvalidParameter("slider_mass", params.slider_mass,
                               "the MJCF needs a slider mass > 0 kg: MuJoCo refuses moving "
                               "bodies without mass, and the sliders carry the collars' share")
    return params


def _check_pair(name: str, value: Sequence[float], size: int) -> tuple[float, ...]:
    try:
        out = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise InvalidParameter(name, value, f"expected {size} finite numbers") from None
    if len(out) != size or not all(math.isfinite(v) for v in out):
        raise InvalidParameter(name, value, f"expected {size} finite numbers")
    return out


def mjcf_string(params: Psp3Params | None = None, *, timestep: float = 1e-4,
                integrator: str = "RK4", solref: Sequence[float] = DEFAULT_SOLREF,
                solimp: Sequence[float] = DEFAULT_SOLIMP) -> str:
    """The MJCF text of the 3-PSP (spherical cut with two connects) for a parameter set.

    Args:
        params: the robot; default :class:`Psp3Params` (the paper's example).
        timestep: MuJoCo's time step [s], > 0.
        integrator: ``"Euler"``, ``"RK4"``, ``"implicit"`` or ``"implicitfast"``.
        solref: the connects' (time constant [s], damping ratio); MuJoCo needs the time
            constant >= 2 timesteps to honour it.
        solimp: the connects' impedance (d0, dwidth, width [m], midpoint, power).

    Returns:
        the MJCF document (ends with a newline). Joints a1..a3, theta1, phi1, lambda1,
        b1..b3 [m, rad], the same coordinates as Pinocchio's spherical cut; sites
        ``loop_<i>_point_<1|2>`` (i = 2, 3) at the connect points; motors named a1..a3.

    Raises:
        InvalidParameter: invalid params (or ``slider_mass`` = 0), timestep, integrator,
            solref or solimp.
    """
    params = _check_params(params)
    if (isinstance(timestep, bool) or not isinstance(timestep, int | float)
            or not math.isfinite(timestep) or timestep <= 0.0):
        raise InvalidParameter("timestep", timestep, "must be a finite number > 0 s")
    if integrator not in _INTEGRATORS:
        raise InvalidParameter("integrator", integrator,
                               "expected one of " + ", ".join(_INTEGRATORS))
    solref = _check_pair("solref", solref, 2)
    solimp = _check_pair("solimp", solimp, 5)
    bodies = body_inertias(params)
    v = params.rail_points
    e = params.arm_directions
    lim = params.angle_limit
    a_lo, a_hi = params.a_limits
    b_lo, b_hi = params.b_limits
    eff = params.actuator_effort

    def inertial(name: str, indent: str) -> str:
        mass, j = bodies[name]
        return (f'{indent}<inertial pos="0 0 0" mass="{_num(mass)}" '
                f'fullinertia="{_full_inertia(j)}"/>')

    def slider(i: int, indent: str) -> list[str]:
        return [
            f'{indent}<joint name="a{i}" type="slide" axis="0 0 1" '
            f'range="{_num(a_lo)} {_num(a_hi)}"/>',
            inertial(f"slider{i}", indent),
            f'{indent}<geom name="slider{i}" type="box" size="0.025 0.025 0.035" '
            f'pos="0 0 -0.057" rgba="0.15 0.35 0.8 1"/>',
            f'{indent}<geom name="ball{i}" type="sphere" size="0.022" rgba="0.85 0.15 0.15 1"/>',
        ]

    def collar(i: int) -> list[str]:
        ind = "        "
        return [
            f'      <body name="collar{i}">',
            f'{ind}<joint name="b{i}" type="slide" axis="{_vec(e[i - 1])}" '
            f'range="{_num(b_lo)} {_num(b_hi)}"/>',
            inertial(f"collar{i}", ind),
            f'{ind}<geom name="collar{i}" type="cylinder" size="0.014 0.04" '
            f'zaxis="{_vec(e[i - 1])}" rgba="0.95 0.6 0.1 1"/>',
            f'{ind}<site name="loop_{i}_point_1" pos="0 0 0" size="0.005"/>',
            "      </body>",
        ]

    arms = [f'      <geom name="arm{i}" type="capsule" size="0.008" '
            f'fromto="0 0 0 {_vec(b_hi * e[i - 1])}" rgba="0.2 0.7 0.3 1"/>' for i in (1, 2, 3)]
    rails = [f'    <geom name="rail{i}" type="cylinder" size="0.008 0.5" '
             f'pos="{_vec(v[i - 1] + [0.0, 0.0, 0.5])}" rgba="0.75 0.75 0.78 1"/>'
             for i in (1, 2, 3)]
    lines = [
        '<mujoco model="psp3">',
        "  <!-- GENERATED by psp3_pin.model.mjcf.mjcf_string(Psp3Params()); do not edit.",
        "       See robots/psp3/README.md for how it is made and where its numbers come from. -->",
        '  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>',
        f'  <option gravity="{_vec(params.gravity)}" timestep="{_num(timestep)}" '
        f'integrator="{integrator}" jacobian="dense">',
        '    <flag contact="disable"/>',
        "  </option>",
        "  <default>",
        '    <geom contype="0" conaffinity="0"/>',
        f'    <equality solref="{_vec(solref)}" solimp="{_vec(solimp)}"/>',
        "  </default>",
    ]
    inner = [
        '    <inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>',
        '    <geom name="base_plate" type="cylinder" '
        f'size="{_num(max(params.rail_radii) + 0.07)} 0.01" pos="0 0 -0.01" '
        'rgba="0.35 0.35 0.38 1"/>',
        *rails,
        f'    <body name="slider1" pos="{_vec(v[0])}">',
        *slider(1, "      "),
        '      <body name="platform">',
        *[f'        <joint name="{name}1" type="hinge" axis="{axis}" '
          f'range="{_num(-lim)} {_num(lim)}"/>'
          for name, axis in (("theta", "1 0 0"), ("phi", "0 1 0"), ("lambda", "0 0 1"))],
        f'        <joint name="b1" type="slide" axis="{_vec(-e[0])}" '
        f'range="{_num(b_lo)} {_num(b_hi)}"/>',
        inertial("platform", "        "),
        '        <geom name="hub" type="cylinder" size="0.045 0.01" rgba="0.2 0.7 0.3 1"/>',
        *[("  " + a) for a in arms],
        *[("  " + line) for line in collar(2)],
        *[("  " + line) for line in collar(3)],
        "      </body>",
        "    </body>",
    ]
    for i in (2, 3):
        inner += [f'    <body name="slider{i}" pos="{_vec(v[i - 1])}">',
                  *slider(i, "      "),
                  f'      <site name="loop_{i}_point_2" pos="0 0 0" size="0.005"/>',
                  "    </body>"]
    lines += [
        "  <worldbody>",
        '    <body name="base">',
        *[("  " + line) for line in inner],
        "    </body>",
        "  </worldbody>",
        "  <equality>",
        '    <connect name="loop_2" site1="loop_2_point_1" site2="loop_2_point_2"/>',
        '    <connect name="loop_3" site1="loop_3_point_1" site2="loop_3_point_2"/>',
        "  </equality>",
        "  <actuator>",
        *[f'    <motor name="a{i}" joint="a{i}" gear="1" ctrlrange="{_num(-eff)} {_num(eff)}"/>'
          for i in (1, 2, 3)],
        "  </actuator>",
        "</mujoco>",
    ]
    return "\n".join(lines) + "\n"


def committed_mjcf_path() -> Path:
    """The path of the committed MJCF, ``<repo>/robots/psp3/psp3.xml`` (source checkouts only)."""
    return _REPO_DIR / "psp3.xml"


def regenerate(directory: str | Path = _REPO_DIR) -> Path:
    """Write ``psp3.xml`` (``mjcf_string()`` with the default parameters) into a directory.

    Args:
        directory: where to write (created if missing); by default ``<repo>/robots/psp3``.

    Returns:
        the path written.
    """
    out_dir = Path(directory)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "psp3.xml"
    with open(path, "w", encoding="utf-8", newline="\n") as handle:
        handle.write(mjcf_string())
    return path
