"""The one owner of the compiled kernels' data layout: parameters, work buffer, status codes.

Parameters travel to the kernels as one float vector ``par`` of :data:`NPAR` entries, made by
:func:`pack`, with these slices:

- ``V0``: the rail feet V_i, 3 x 3 row-major [m];
- ``BC0``: cot(beta_i) of the angles between the opposite arms (3);
- ``RZ0``: Rz(-alpha_1), 3 x 3 row-major (the platform's orientation from arm 1's direction);
- ``E0``: the arm directions e_i in {T}, 3 x 3 row-major;
- ``MS``, ``MP``: the slider and platform masses [kg];
- ``IP0``: the platform inertia about P in {T}, 3 x 3 row-major [kg m^2];
- ``G0``: gravity in {B} [m/s^2];
- ``LIM0``: a_min, a_max, b_min, b_max [m] and the angle limit [rad], each widened by the
  kinematics' limit tolerance.

The task-space kernel (:mod:`._task`: a, da, dda from (z, theta, phi) and their rates) has a
vector of its own, :data:`TASK_NPAR` entries made by :func:`pack_task`: ``P_V`` the rail feet
(9), ``P_COT`` the cotangents of the arm angles (3), ``P_E`` the arm directions (9), ``P_AL1``
alpha_1, ``P_LIM`` the five limits narrowed by :data:`LIMIT_MARGIN` (a sample must pass them
with that margin), ``P_COND`` the condition bound it certifies (:data:`COND_FRACTION` of the
reference threshold), ``P_MAG`` the largest position, velocity and acceleration the reference
accepts; and a work buffer of :data:`TASK_NWORK` floats. It answers :data:`TASK_OK` or
:data:`REFER` (the reference code decides). Its laws are rows (kind, 4 coefficients) with kind
:data:`LAW_SINE` (offset, amplitude, omega, phase) or :data:`LAW_QUINTIC` (start, goal,
duration, unused).

The intermediates of one sample live in one work buffer of :data:`NWORK` floats (the
``W_*`` offsets: P, R, b, the spheres S_i, the angles, the arm vectors u_i, gravity terms, the
rate matrix and its factors, scratch), so that the inverse dynamics allocates nothing per
sample. Every kernel returns a status: :data:`OK` (0) or the reason a sample was refused, which
:class:`~psp3_pin.fast.FastDynamics` turns into the documented error.
"""

from __future__ import annotations

import math

import numpy as np

from .. import kinematics as kin
from ..kinematics.batch import opposite_arm_angles
from ..kinematics.records import LIMIT_TOL, MAX_ACCELERATION, MAX_POSITION, MAX_VELOCITY
from ..model import Psp3Params

__all__ = ["NPAR", "NWORK", "PIVOT_RATIO", "TASK_NPAR", "TASK_NWORK", "buffers", "pack",
           "pack_task"]

OK, NO_ISOGONIC, FLIPPED, CLOSURE, LIMITS, SINGULAR, NONFINITE = 0, 1, 2, 3, 4, 5, 6

#: A pivot of a rate system smaller than this times the largest is treated as singular.
PIVOT_RATIO = 1e-10

# offsets in the parameter vector (see the module docstring)
V0, BC0, RZ0, E0, MS, MP, IP0, G0, LIM0, NPAR = 0, 9, 12, 21, 30, 31, 32, 41, 44, 49
# offsets in the work buffer
W_P, W_R, W_B, W_S, W_ANG, W_U, W_G, W_X, W_Y, W_C, W_T, NWORK = (
    0, 3, 12, 15, 24, 27, 36, 117, 126, 135, 144, 160)


def pack(params: Psp3Params) -> np.ndarray:
    """The parameter vector of the kernels, shape (49,) (layout in the module docstring)."""
    beta = opposite_arm_angles(params)
    c, s = math.cos(params.arm_angles[0]), math.sin(params.arm_angles[0])
    rz1 = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    tol = LIMIT_TOL
    parts = [params.rail_points.reshape(-1), np.cos(beta) / np.sin(beta), rz1.reshape(-1),
             params.arm_directions.reshape(-1), [params.slider_mass, params.platform_mass],
             params.inertia_matrix.reshape(-1), params.gravity_vector,
             [params.a_limits[0] - tol, params.a_limits[1] + tol, params.b_limits[0] - tol,
              params.b_limits[1] + tol, params.angle_limit + tol]]
    return np.ascontiguousarray(np.concatenate([np.asarray(p, dtype=float) for p in parts]))


def buffers() -> tuple[np.ndarray, np.ndarray]:
    """A fresh work buffer (:data:`NWORK`,) and pivot vector (9,) for one thread of kernels."""
    return np.zeros(NWORK), np.zeros(9, dtype=np.int64)


# --------------------------------------------------------------------------- task space

TASK_OK, REFER = 0, 1  # REFER: let the reference code decide (an error, or a borderline sample)
LAW_SINE, LAW_QUINTIC = 0, 1
# offsets in the task kernel's parameter vector (see the module docstring)
P_V, P_COT, P_E, P_AL1, P_LIM, P_COND, P_MAG, TASK_NPAR = 0, 9, 12, 21, 22, 27, 28, 31
#: Length of the task kernel's float work buffer.
TASK_NWORK = 111
#: Margin by which a sample must pass the limit checks to be accepted by the task kernel
#: [m] / [rad].
LIMIT_MARGIN = 1e-13
#: Fraction of the reference threshold below which the task kernel's condition bound is
#: conclusive.
COND_FRACTION = 0.25


def pack_task(params: Psp3Params) -> np.ndarray:
    """The task kernel's parameter vector, shape (:data:`TASK_NPAR`,) (layout ``P_*``)."""
    al = np.asarray(params.arm_angles, dtype=float)
    beta = np.mod(np.array([al[2] - al[1], al[0] - al[2], al[1] - al[0]]), 2.0 * math.pi)
    tol = LIMIT_TOL - LIMIT_MARGIN
    (alo, ahi), (blo, bhi) = params.a_limits, params.b_limits
    parts = [np.asarray(params.rail_points, dtype=float).reshape(-1),
             np.cos(beta) / np.sin(beta),
             np.asarray(params.arm_directions, dtype=float).reshape(-1), [al[0]],
             [alo - tol, ahi + tol, blo - tol, bhi + tol, params.angle_limit + tol],
             [COND_FRACTION * kin.CONDITION_THRESHOLD],
             [MAX_POSITION, MAX_VELOCITY, MAX_ACCELERATION]]
    return np.ascontiguousarray(np.concatenate([np.asarray(p, dtype=float) for p in parts]))
