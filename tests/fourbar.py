"""A planar four-bar linkage closed by a 3-D point: a chain with a redundant closure row.

Ground pivots O (joint ``crank``) and D = (d, 0, 0) (joint ``rocker``); crank O-A, coupler A-B
(joint ``knee`` at A), rocker D-B. All revolute joints turn about y, so the loop moves in the xz
plane and the y row of the point closure is identically zero: Phi has rank 2 of 3.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

CRANK, COUPLER, ROCKER, GROUND = 0.4, 1.2, 0.8, 1.0


def _link(name: str, length: float, mass: float) -> str:
    i_rod = mass * length**2 / 12.0
    return f"""
  <link name="{name}">
    <inertial><origin xyz="{length / 2} 0 0"/><mass value="{mass}"/>
      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="{i_rod}" iyz="0" izz="{i_rod}"/></inertial>
  </link>"""


LIM = '<limit lower="-10" upper="10" effort="1" velocity="1"/>'

URDF = f"""<?xml version="1.0"?>
<robot name="fourbar">
  <link name="ground"/>
  {_link("l_crank", CRANK, 1.0)}
  {_link("l_coupler", COUPLER, 2.0)}
  {_link("l_rocker", ROCKER, 1.5)}
  <joint name="crank" type="revolute"><parent link="ground"/><child link="l_crank"/>
    <origin xyz="0 0 0"/><axis xyz="0 1 0"/>{LIM}
  </joint>
  <joint name="knee" type="revolute"><parent link="l_crank"/><child link="l_coupler"/>
    <origin xyz="{CRANK} 0 0"/><axis xyz="0 1 0"/>{LIM}
  </joint>
  <joint name="rocker" type="revolute"><parent link="ground"/><child link="l_rocker"/>
    <origin xyz="{GROUND} 0 0"/><axis xyz="0 1 0"/>{LIM}
  </joint>
  <link name="loop_1_point_1"/>
  <joint name="tip_coupler" type="fixed"><parent link="l_coupler"/><child link="loop_1_point_1"/>
    <origin xyz="{COUPLER} 0 0"/></joint>
  <link name="loop_1_point_2"/>
  <joint name="tip_rocker" type="fixed"><parent link="l_rocker"/><child link="loop_1_point_2"/>
    <origin xyz="{ROCKER} 0 0"/></joint>
</robot>
"""


def model() -> pin.Model:
    """The four-bar's open tree, gravity along -z."""
    m = pin.buildModelFromXML(URDF)
    m.gravity = pin.Motion(np.array([0.0, 0.0, -9.81]), np.zeros(3))
    return m


def guess(crank_angle: float, elbow_up: bool = True) -> np.ndarray:
    """A rough configuration near one assembly mode (for Newton's method)."""
    # pinocchio: rotation about +y turns +x towards -z
    ax, az = CRANK * np.cos(crank_angle), -CRANK * np.sin(crank_angle)
    dx, dz = GROUND - ax, -az
    dist = np.hypot(dx, dz)
    base = np.arctan2(dz, dx)
    cos_c = (COUPLER**2 + dist**2 - ROCKER**2) / (2 * COUPLER * dist)
    off = np.arccos(np.clip(cos_c, -1, 1)) * (1 if elbow_up else -1)
    coupler_dir = base - off  # world angle (x towards z) of A->B
    bx, bz = ax + COUPLER * np.cos(coupler_dir), az + COUPLER * np.sin(coupler_dir)
    rocker_dir = np.arctan2(bz, bx - GROUND)
    # joint angle theta about +y maps x to (cos, -sin): world angle = -theta
    q = np.array([crank_angle, -coupler_dir - crank_angle, -rocker_dir])
    return q + 0.05
