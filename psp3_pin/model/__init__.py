"""The robot's model: parameters, cuts, URDF, Pinocchio models, and the robot itself.

- :mod:`.params`: :class:`Psp3Params`, every number of the robot, validated, with units and
  ranges (:data:`PARAMETER_INFO`);
- :mod:`.cuts`: the three cuts and the joint names they share (one owner);
- :mod:`._urdf`: the URDF of each cut, from the parametric xacro;
- :mod:`.builder`: the Pinocchio models and closures of a cut (:func:`build_model`);
- :mod:`.mjcf`: the robot in MJCF, for MuJoCo (the spherical cut with two connects; the
  committed ``robots/psp3/psp3.xml``);
- :mod:`.robot`: :class:`~psp3_pin.Psp3`, the robot: models, closed-form kinematics,
  configurations and the closed chains of :mod:`noc`.

:class:`Psp3` is exported by :mod:`psp3_pin` itself (``from psp3_pin import Psp3``): this
package's ``__init__`` does not import :mod:`.robot`, which needs :mod:`psp3_pin.kinematics`,
which needs :mod:`.params`.
"""

from __future__ import annotations

from .builder import BuiltModel, build_model
from .cuts import ACTUATED, CUTS, FREE_FLYER, check_cut
from .params import ANGLE_FIELDS, PARAMETER_INFO, Psp3Params

__all__ = [
    "ACTUATED",
    "ANGLE_FIELDS",
    "CUTS",
    "FREE_FLYER",
    "PARAMETER_INFO",
    "BuiltModel",
    "Psp3Params",
    "build_model",
    "check_cut",
]
