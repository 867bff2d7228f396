"""The robot's model: parameters, cuts, URDF and MJCF, and the Pinocchio models of each cut.

- :mod:`.params`: :class:`Psp3Params`, every number of the robot, validated, with units and
  ranges (:data:`PARAMETER_INFO`);
- :mod:`.cuts`: the three cuts and the joint names they share (one owner);
- :mod:`._urdf`: the URDF of each cut, from the parametric xacro;
- :mod:`.builder`: the Pinocchio models and closures of a cut (:func:`build_model`);
- :mod:`.mjcf`: the robot in MJCF, for MuJoCo (the spherical cut with two connects; the
  committed ``robots/psp3/psp3.xml``).

The robot itself, :class:`~psp3_pin.Psp3` (models, closed-form kinematics, configurations and
the closed chains of :mod:`noc`), is :mod:`psp3_pin.robot`, a stage above: it uses
:mod:`psp3_pin.kinematics` and the compiled kernels, which use these parameters.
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
