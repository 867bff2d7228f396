"""A planar parallelogram four-bar with a redundant third link: an overconstrained chain.

Ground pivots O = (0, 0, 0) (joint ``crank``, actuated), E = (e, 0, 0) (joint ``extra``) and
D = (d, 0, 0) (joint ``rocker``), three parallel links of length r, and a coupler of length d
joined to the crank's end by the joint ``knee``. Closures (points): the coupler's end to the
rocker's end (``loop_1_point_*``), and the coupler's point at e to the extra link's end
(``loop_2_point_*``). All joints turn about y (the xz plane). Gruebler's count gives
nv - rank = 4 - 4 = 0 degrees of freedom, but with parallel links of equal length the loops
are dependent: rank Phi = 3 (of 6 rows: two out-of-plane zero rows and one in-plane row), and
the mechanism moves with 1 degree of freedom; the crank angle theta sets every link at theta
(the coupler stays parallel to the ground).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

LINK, GROUND, EXTRA = 0.5, 1.0, 0.4

LIM = '<limit lower="-10" upper="10" effort="1" velocity="1"/>'


def _link(name: str, length: float, mass: float) -> str:
    i_rod = mass * length**2 / 12.0
    return f"""
  <link name="{name}">
    <inertial><origin xyz="{length / 2} 0 0"/><mass value="{mass}"/>
      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="{i_rod}" iyz="0" izz="{i_rod}"/></inertial>
  </link>"""


def _joint(name: str, parent: str, child: str, x: float) -> str:
    return f"""
  <joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>
    <origin xyz="{x} 0 0"/><axis xyz="0 1 0"/>{LIM}
  </joint>"""


def _frame(name: str, parent: str, x: float) -> str:
    return f"""
  <link name="{name}"/>
  <joint name="at_{name}" type="fixed"><parent link="{parent}"/><child link="{name}"/>
    <origin xyz="{x} 0 0"/></joint>"""


URDF = f"""<?xml version="1.0"?>
<robot name="parallelogram">
  <link name="ground"/>
  {_link("l_crank", LINK, 1.0)}
  {_link("l_coupler", GROUND, 2.0)}
  {_link("l_rocker", LINK, 1.5)}
  {_link("l_extra", LINK, 0.7)}
  {_joint("crank", "ground", "l_crank", 0.0)}
  {_joint("knee", "l_crank", "l_coupler", LINK)}
  {_joint("rocker", "ground", "l_rocker", GROUND)}
  {_joint("extra", "ground", "l_extra", EXTRA)}
  {_frame("loop_1_point_1", "l_coupler", GROUND)}
  {_frame("loop_1_point_2", "l_rocker", LINK)}
  {_frame("loop_2_point_1", "l_coupler", EXTRA)}
  {_frame("loop_2_point_2", "l_extra", LINK)}
</robot>
"""


def model() -> pin.Model:
    """The open tree, gravity along -z."""
    m = pin.buildModelFromXML(URDF)
    m.gravity = pin.Motion(np.array([0.0, 0.0, -9.81]), np.zeros(3))
    return m


def configuration(m: pin.Model, theta: float) -> np.ndarray:
    """The closed configuration at crank angle theta: every link at theta, the coupler level."""
    q = pin.neutral(m)
    for name, value in {"crank": theta, "knee": -theta, "rocker": theta,
                        "extra": theta}.items():
        q[m.joints[m.getJointId(name)].idx_q] = value
    return q
