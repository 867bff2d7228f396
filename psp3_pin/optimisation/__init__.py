"""Optimised point-to-point motions of the 3-PSP: least actuator force between two poses.

- :mod:`.basis`: the motion, a quintic plus bumps that keep the boundary conditions exactly
  (:class:`SplineMotion`);
- :mod:`.problem`: the cost (integral of the squared forces, or the peak force in epigraph
  form) and the constraints (joint, speed and force limits, the workspace), with exact
  gradients through :meth:`psp3_pin.fast.FastDynamics.inverse_derivatives`
  (:class:`MotionProblem`);
- :mod:`.solve`: :func:`optimise` (SLSQP) and its result :class:`OptimisedMotion`;
- :mod:`.figure`: :func:`comparison_figure`, the optimised motion against the quintic.

Units SI: m, s, N, rad; heights along z of {B}.
"""

from __future__ import annotations

from .basis import MAX_BASIS, SplineMotion, bumps
from .figure import comparison_figure
from .problem import GROUPS, MAX_SAMPLES, OBJECTIVES, REJECTED, MotionProblem, simpson_weights
from .solve import ACTIVE_TOL, OptimisedMotion, actuators_at, optimise

__all__ = [
    "ACTIVE_TOL",
    "GROUPS",
    "MAX_BASIS",
    "MAX_SAMPLES",
    "OBJECTIVES",
    "REJECTED",
    "MotionProblem",
    "OptimisedMotion",
    "SplineMotion",
    "actuators_at",
    "bumps",
    "comparison_figure",
    "optimise",
    "simpson_weights",
]
