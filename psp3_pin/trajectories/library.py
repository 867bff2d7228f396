"""The named motions: the paper's trajectory, a fast benchmark motion, and a registry.

:func:`seed` is the paper's trajectory (Table 3), :func:`aggressive` a fast, large task-space
motion for tests and benchmarks, and :func:`named` looks them up by name (:data:`NAMES`, for
the command line). Units: SI (m, rad, s).
"""

from __future__ import annotations

import math

import numpy as np

from .. import kinematics as kin
from ..errors import InvalidParameter
from ..model import Psp3Params
from .base import Motion
from .joint import JointSinusoid
from .laws import Sine
from .task import TaskSpaceMotion

__all__ = ["NAMES", "aggressive", "named", "seed"]



def seed(params: Psp3Params | None = None) -> JointSinusoid:
    """The paper's trajectory (Table 3) as displacements of the actuated joints from home.

    The paper gives ``d_1 = 5/3 sin(5 t)``, ``d_2 = 5/6 sin(2 t)``, ``d_3 = 0`` for t in
    [0, 2] s, without units. They are read here as **centimetres** of displacement of each
    actuated joint from its home height: ``a_i(t) = home_a_i + 0.01 d_i(t)`` [m]. Read as metres
    they are impossible for the paper's robot (beyond any stroke, and a platform tilt past
    80 deg). Velocities and accelerations are the exact derivatives.

    Args:
        params: the robot, for ``home_a``; default :class:`Psp3Params` (home 0.5 m).

    Returns:
        the motion, named ``"seed"``, with ``duration = 2`` s.
    """
    params = params or Psp3Params()
    return JointSinusoid(offset=params.home_a, amplitude=(0.01 * 5.0 / 3.0, 0.01 * 5.0 / 6.0, 0.0),
                         omega=(5.0, 2.0, 0.0), duration=2.0, name="seed")


def aggressive(params: Psp3Params | None = None) -> TaskSpaceMotion:
    """A fast, large task-space motion for tests and benchmarks.

    Over 2 s: ``z = z_home + 0.04 sin(2 pi 2.5 t)`` [m] (heave acceleration amplitude
    0.04 (5 pi)^2 = 9.87 m/s^2, about 1 g), ``theta = 18 deg sin(2 pi 1.5 t)``,
    ``phi = 15 deg cos(2 pi 1.0 t)``. ``z_home`` is the height of the home pose
    (0.5 m for the default parameters). With the default parameters it stays within the joint
    limits: a in [0.381, 0.604] m, b in [0.175, 0.203] m, ``|lambda|`` <= 2.4 deg.

    Args:
        params: the robot; default :class:`Psp3Params`.

    Returns:
        the motion, named ``"aggressive"`` (limits are checked when it is evaluated).
    """
    params = params or Psp3Params()
    z_home = float(kin.direct_kinematics(params, np.array(params.home_a),
                                         check_limits=False).position[2])
    return TaskSpaceMotion(
        params,
        z=Sine(z_home, 0.04, 2.0 * math.pi * 2.5),
        theta=Sine(0.0, math.radians(18.0), 2.0 * math.pi * 1.5),
        phi=Sine(0.0, math.radians(15.0), 2.0 * math.pi * 1.0, phase=0.5 * math.pi),
        duration=2.0, name="aggressive")


_REGISTRY = {"seed": seed, "aggressive": aggressive}

#: Names accepted by :func:`named`.
NAMES = tuple(_REGISTRY)


def named(name: str, params: Psp3Params | None = None) -> Motion:
    """A motion by name: ``"seed"`` (:func:`seed`) or ``"aggressive"`` (:func:`aggressive`).

    Raises:
        InvalidParameter: an unknown name; the message lists the valid ones.
    """
    if not isinstance(name, str) or name not in _REGISTRY:
        raise InvalidParameter("trajectory", name, "expected one of " + ", ".join(NAMES))
    return _REGISTRY[name](params)
