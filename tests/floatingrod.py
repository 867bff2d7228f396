"""A rod positioner with a floating base: a free rigid body closed to two actuated sliders.

Not the 3-PSP: a 2-DOF mechanism whose moving body is a free body (URDF ``floating`` joint, a
Pinocchio free-flyer: nq 7, nv 6), closed by one point closure and one weld.

* ``s1``, ``s2``: actuated prismatic joints, axis +z, at V1 = (-D, 0, 0) and V2 = (D, E, 0);
  their carriages ``carriage1``, ``carriage2`` (mass ``M_SLIDER``) put S_i = V_i + s_i z.
* ``rod_free``: the rod, a free body with its frame origin at its end A, its axis +x; mass
  ``M_ROD``, centre of mass ``ROD_COM`` and a full (non-diagonal) inertia in the rod frame.
* A ball joint at A: point closure ``loop_1_point_1`` (rod origin) / ``loop_1_point_2``
  (carriage 1 origin), so A = S_1.
* A universal joint at S_2 on carriage 2: ``u_y`` (axis y, a URDF ``continuous`` joint:
  Pinocchio's unbounded revolute, nq 2 = (cos, sin), nv 1), then ``u_z`` (axis z), child
  ``cradle``. The rod slides through a collar: ``slide`` (prismatic, axis +x of the rod, origin
  A) carries ``collar``, welded to the cradle: ``loop_2_frame_1`` (collar) /
  ``loop_2_frame_2`` (cradle).

So the rod's axis passes through S_2 at distance b = |S_2 - S_1| from A, its direction
u = (S_2 - S_1) / b is that of the cradle's x axis, u = Ry(alpha) Rz(beta) e_x, and the weld
forbids any spin of the rod about its own axis (which two point closures alone would leave
free). Velocities: 6 (rod) + 2 (sliders) + 2 (universal) + 1 (slide) = 11; constraints
3 + 6 = 9; degrees of freedom 2 = the two actuated sliders. No massless leaf: every body has
mass, so ``pin.constraintDynamics`` needs no regularisation.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

D, E = 0.3, 0.15  # rail feet [m]
M_SLIDER, M_ROD, M_CRADLE, M_COLLAR = 0.5, 2.0, 0.2, 0.1  # [kg]
ROD_COM = (0.3, 0.01, -0.005)  # [m], in the rod frame
ROD_INERTIA = ((0.004, 0.0005, -0.0003), (0.0005, 0.06, 0.0002), (-0.0003, 0.0002, 0.062))
LIM = 'effort="100" velocity="10"'


def _inertia(mass: float, com: tuple[float, float, float],
             inertia: tuple[tuple[float, ...], ...]) -> str:
    (ixx, ixy, ixz), (_, iyy, iyz), (_, _, izz) = inertia
    return (f'<inertial><origin xyz="{com[0]} {com[1]} {com[2]}"/><mass value="{mass}"/>'
            f'<inertia ixx="{ixx}" ixy="{ixy}" ixz="{ixz}" iyy="{iyy}" iyz="{iyz}" '
            f'izz="{izz}"/></inertial>')


_SMALL = ((1e-4, 0.0, 0.0), (0.0, 1.2e-4, 0.0), (0.0, 0.0, 1.4e-4))

URDF = f"""<?xml version="1.0"?>
<robot name="floatingrod">
  <link name="ground"/>
  <link name="carriage1">{_inertia(M_SLIDER, (0, 0, 0), ((0, 0, 0),) * 3)}</link>
  <link name="carriage2">{_inertia(M_SLIDER, (0, 0, 0), ((0, 0, 0),) * 3)}</link>
  <joint name="s1" type="prismatic"><parent link="ground"/><child link="carriage1"/>
    <origin xyz="{-D} 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="2" {LIM}/></joint>
  <joint name="s2" type="prismatic"><parent link="ground"/><child link="carriage2"/>
    <origin xyz="{D} {E} 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="2" {LIM}/></joint>
  <link name="yoke"/>
  <joint name="u_y" type="continuous"><parent link="carriage2"/><child link="yoke"/>
    <origin xyz="0 0 0"/><axis xyz="0 1 0"/><limit {LIM}/></joint>
  <link name="cradle">{_inertia(M_CRADLE, (0.02, 0.0, 0.01), _SMALL)}
    <visual><geometry><box size="0.05 0.04 0.04"/></geometry></visual></link>
  <joint name="u_z" type="revolute"><parent link="yoke"/><child link="cradle"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1.4" upper="1.4" {LIM}/></joint>
  <link name="rod">{_inertia(M_ROD, ROD_COM, ROD_INERTIA)}
    <visual><origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.01" length="1.0"/></geometry></visual></link>
  <joint name="rod_free" type="floating"><parent link="ground"/><child link="rod"/>
    <origin xyz="0 0 0"/></joint>
  <link name="collar">{_inertia(M_COLLAR, (0.0, 0.0, 0.0), _SMALL)}</link>
  <joint name="slide" type="prismatic"><parent link="rod"/><child link="collar"/>
    <origin xyz="0 0 0"/><axis xyz="1 0 0"/><limit lower="0.05" upper="1.5" {LIM}/></joint>
  <link name="loop_1_point_1"/>
  <joint name="a_rod" type="fixed"><parent link="rod"/><child link="loop_1_point_1"/></joint>
  <link name="loop_1_point_2"/>
  <joint name="a_carriage" type="fixed"><parent link="carriage1"/>
    <child link="loop_1_point_2"/></joint>
  <link name="loop_2_frame_1"/>
  <joint name="b_collar" type="fixed"><parent link="collar"/><child link="loop_2_frame_1"/>
  </joint>
  <link name="loop_2_frame_2"/>
  <joint name="b_cradle" type="fixed"><parent link="cradle"/><child link="loop_2_frame_2"/>
  </joint>
</robot>
"""

ACTUATED = ("s1", "s2")


def model() -> pin.Model:
    """The open tree (nq = 13, nv = 11), gravity along -z."""
    m = pin.buildModelFromXML(URDF)
    m.gravity = pin.Motion(np.array([0.0, 0.0, -9.81]), np.zeros(3))
    return m


def closed_form(m: pin.Model, s: np.ndarray) -> np.ndarray:
    """The assembled configuration q (nq,) for slider positions s = (s1, s2) [m].

    The branch with cos(beta) > 0 and the rod pointing from S_1 towards S_2 (b > 0).
    """
    s = np.asarray(s, dtype=float)
    s1 = np.array([-D, 0.0, s[0]])
    s2 = np.array([D, E, s[1]])
    b = float(np.linalg.norm(s2 - s1))
    u = (s2 - s1) / b
    beta = float(np.arcsin(u[1]))
    alpha = float(np.arctan2(-u[2], u[0]))
    rot = pin.utils.rotate("y", alpha) @ pin.utils.rotate("z", beta)
    quat = pin.Quaternion(rot)
    quat.normalize()
    values = {"s1": [s[0]], "s2": [s[1]], "u_y": [np.cos(alpha), np.sin(alpha)], "u_z": [beta],
              "rod_free": np.concatenate([s1, quat.coeffs()]), "slide": [b]}
    q = np.zeros(m.nq)
    for name, value in values.items():
        joint = m.joints[m.getJointId(name)]
        q[joint.idx_q:joint.idx_q + joint.nq] = value
    return q
