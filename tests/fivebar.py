"""A planar five-bar linkage, closed two ways: by a 6-D weld, or by a 3-D point.

Ground pivots O1 = (0, 0, 0) (joint ``crank1``) and O2 = (d, 0, 0) (joint ``crank2``), both
actuated. Leg i: crank O_i-A_i, then the distal link A_i-P (joint ``elbow<i>`` at A_i). The two
distal links meet at P through a revolute (joint ``tip``). All joints turn about y, so the
loop moves in the xz plane.

* ``weld``: the tip revolute is in the tree, at the end of distal link 1, and carries a small
  ``pin`` body (a disc at P, with mass). The pin is welded to the end of distal link 2
  (frames ``loop_1_frame_1`` / ``_2``): 6 closure rows, of which only 3 (x, z and the rotation
  about y) are independent. nv = 5, rank Phi = 3, 2 degrees of freedom.
* ``point``: the pin is rigidly part of distal link 2 (a fixed joint: Pinocchio merges its
  inertia), and the ends of the two distal links are joined by a point closure: 3 rows, rank 2.
  nv = 4. The same mechanism, with the same masses: the same actuator forces.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

CRANK, DISTAL, GROUND = 0.6, 0.8, 1.0
PIN_MASS, PIN_OFFSET = 0.3, 0.05  # the pin's centre of mass is 5 cm from P along the pin

LIM = '<limit lower="-10" upper="10" effort="1" velocity="1"/>'


def _link(name: str, length: float, mass: float, iyy_extra: float = 0.0) -> str:
    i_rod = mass * length**2 / 12.0
    return f"""
  <link name="{name}">
    <inertial><origin xyz="{length / 2} 0 0"/><mass value="{mass}"/>
      <inertia ixx="2e-4" ixy="0" ixz="0" iyy="{i_rod + iyy_extra}" iyz="0"
               izz="{i_rod + 1e-4}"/></inertial>
  </link>"""


def _joint(name: str, parent: str, child: str, x: float) -> str:
    return f"""
  <joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>
    <origin xyz="{x} 0 0"/><axis xyz="0 1 0"/>{LIM}
  </joint>"""


PIN_LINK = f"""
  <link name="pin">
    <inertial><origin xyz="{PIN_OFFSET} 0 0"/><mass value="{PIN_MASS}"/>
      <inertia ixx="3e-4" ixy="0" ixz="0" iyy="5e-4" iyz="0" izz="4e-4"/></inertial>
  </link>"""

_LEGS = f"""
  <link name="ground"/>
  {_link("l_crank1", CRANK, 1.0)}
  {_link("l_distal1", DISTAL, 1.4)}
  {_link("l_crank2", CRANK, 1.2)}
  {_link("l_distal2", DISTAL, 1.1)}
  {PIN_LINK}
  {_joint("crank1", "ground", "l_crank1", 0.0)}
  {_joint("elbow1", "l_crank1", "l_distal1", CRANK)}
  {_joint("crank2", "ground", "l_crank2", GROUND)}
  {_joint("elbow2", "l_crank2", "l_distal2", CRANK)}"""

URDF_WELD = f"""<?xml version="1.0"?>
<robot name="fivebar_weld">{_LEGS}
  {_joint("tip", "l_distal1", "pin", DISTAL)}
  <link name="loop_1_frame_1"/>
  <joint name="at_pin" type="fixed"><parent link="pin"/><child link="loop_1_frame_1"/>
    <origin xyz="0 0 0"/></joint>
  <link name="loop_1_frame_2"/>
  <joint name="at_distal2" type="fixed"><parent link="l_distal2"/>
    <child link="loop_1_frame_2"/><origin xyz="{DISTAL} 0 0"/></joint>
</robot>
"""

URDF_POINT = f"""<?xml version="1.0"?>
<robot name="fivebar_point">{_LEGS}
  <joint name="pin_on_distal2" type="fixed"><parent link="l_distal2"/><child link="pin"/>
    <origin xyz="{DISTAL} 0 0"/></joint>
  <link name="loop_1_point_1"/>
  <joint name="at_distal1" type="fixed"><parent link="l_distal1"/>
    <child link="loop_1_point_1"/><origin xyz="{DISTAL} 0 0"/></joint>
  <link name="loop_1_point_2"/>
  <joint name="at_pin" type="fixed"><parent link="pin"/><child link="loop_1_point_2"/>
    <origin xyz="0 0 0"/></joint>
</robot>
"""

ACTUATED = ["crank1", "crank2"]


def model(kind: str = "weld") -> pin.Model:
    """The open tree of the ``"weld"`` or ``"point"`` five-bar, gravity along -z."""
    m = pin.buildModelFromXML(URDF_WELD if kind == "weld" else URDF_POINT)
    m.gravity = pin.Motion(np.array([0.0, 0.0, -9.81]), np.zeros(3))
    return m


def angles(qa: np.ndarray, up: bool = True) -> dict[str, float]:
    """The joint angles of the assembly with P above (``up``) the line A1 A2, by name."""
    t1, t2 = float(qa[0]), float(qa[1])
    # a rotation theta about +y turns +x towards -z: world angle (x towards z) = -theta
    a1 = np.array([CRANK * np.cos(-t1), CRANK * np.sin(-t1)])
    a2 = np.array([GROUND + CRANK * np.cos(-t2), CRANK * np.sin(-t2)])
    d = a2 - a1
    dist = float(np.hypot(*d))
    h = np.sqrt(max(DISTAL**2 - (dist / 2) ** 2, 0.0))
    normal = np.array([-d[1], d[0]]) / dist
    p = a1 + d / 2 + (h if up else -h) * normal
    w1 = np.arctan2(p[1] - a1[1], p[0] - a1[0])  # world angle of A1 -> P
    w2 = np.arctan2(p[1] - a2[1], p[0] - a2[0])
    return {"crank1": t1, "elbow1": -w1 - t1, "crank2": t2, "elbow2": -w2 - t2,
            "tip": w1 - w2}


def configuration(m: pin.Model, qa: np.ndarray, up: bool = True) -> np.ndarray:
    """The closed configuration of model m (either kind) at qa, in m's joint order."""
    q = pin.neutral(m)
    for name, value in angles(qa, up).items():
        if m.existJointName(name):
            q[m.joints[m.getJointId(name)].idx_q] = value
    return q
