"""The robot as Pinocchio models: URDF text -> ``pin.Model``, geometry models and loop closures.

One :class:`BuiltModel` per cut of the loops (``docs/architecture.md``):

* ``"spherical"``: 9 joints (a1, a2, a3, theta1, phi1, lambda1, b1, b2, b3), two point closures
  ``loop_<i>_point_1`` (collar i) / ``loop_<i>_point_2`` (slider i), i = 2, 3.
* ``"platform"``: 15 joints (three complete legs), two weld closures ``loop_<i>_frame_1`` (on
  ``platform1``) / ``loop_<i>_frame_2`` (on ``platform<i>``), i = 2, 3.
* ``"floating"``: 7 joints (a1, a2, a3, the free-flyer ``platform_free``, b1, b2, b3), three
  point closures ``loop_<i>_point_1`` (collar i) / ``loop_<i>_point_2`` (slider i), i = 1, 2, 3.
  The URDF's ``floating`` joint is read by ``pin.buildModelFromXML`` as a
  ``JointModelFreeFlyer`` (nq = 7: position of P in {B}, then the quaternion (x, y, z, w) of R;
  nv = 6: [R^T dP; R^T omega], the platform's velocity in its own frame {T}), so nq = 13 and
  nv = 12.

In the spherical and platform cuts every joint is one-dimensional, so nq = nv; the floating
cut has nq = nv + 1. Pinocchio orders the joints depth-first, not as listed above: address them
by name (``model.getJointId(name)``, ``model.joints[j].idx_q`` / ``idx_v``).
Units are SI; the base frame {B} is Pinocchio's world frame, z up; ``model.gravity`` is set from
:attr:`Psp3Params.gravity` [m/s^2]. Every cut has massless leaf bodies (collars 2, 3, platforms
2, 3, or collars 1, 2, 3), so the tree's mass matrix is singular: use the closed chain (``noc``),
not ``pin.aba`` on the tree.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from noc.model.closures import Closure, find_closures

from ..errors import InvalidParameter
from ._urdf import urdf_string
from .cuts import ACTUATED, CUTS, check_cut
from .params import Psp3Params

__all__ = ["ACTUATED", "CUTS", "BuiltModel", "build_model"]


@dataclass(frozen=True, eq=False)
class BuiltModel:
    """The Pinocchio models of the robot for one set of parameters and one cut.

    Instances returned by :func:`build_model` are cached and shared between callers: do not
    mutate ``model``, ``visual_model`` or ``collision_model`` (Pinocchio objects cannot be made
    read-only). Call :meth:`copy` for models of your own to change.

    Attributes:
        cut: ``"spherical"``, ``"platform"`` or ``"floating"``.
        urdf: the URDF text the models were built from.
        model: the kinematic tree, with ``gravity`` set [m/s^2 in {B}].
        visual_model: primitives (boxes, cylinders, spheres) coloured for a viewer.
        collision_model: the same primitives, for collision checking.
        closures: the loop closures carried by the tree's frames, sorted by loop id.
        actuated: names of the actuated joints, ``("a1", "a2", "a3")``.
    """

    cut: str
    urdf: str
    model: pin.Model
    visual_model: pin.GeometryModel
    collision_model: pin.GeometryModel
    closures: tuple[Closure, ...]
    actuated: tuple[str, ...] = ACTUATED

    def copy(self) -> BuiltModel:
        """A deep copy whose Pinocchio models the caller owns and may change."""
        return BuiltModel(self.cut, self.urdf, self.model.copy(), self.visual_model.copy(),
                          self.collision_model.copy(), self.closures, self.actuated)


def build_model(params: Psp3Params | None = None, cut: str = "spherical") -> BuiltModel:
    """The Pinocchio models of the robot (cached per ``(params, cut)``; do not mutate them).

    Args:
        params: the robot parameters; ``None`` means ``Psp3Params()`` (the paper's example).
        cut: ``"spherical"`` (9 joints, point closures), ``"platform"`` (15 joints, welds) or
            ``"floating"`` (free-flyer platform, nq = 13, nv = 12, three point closures).

    Returns:
        the shared, cached :class:`BuiltModel`; use :meth:`BuiltModel.copy` to modify it.

    Raises:
        InvalidParameter: ``params`` is not a :class:`Psp3Params`, or ``cut`` is unknown.
    """
    if params is None:
        params = Psp3Params()
    if not isinstance(params, Psp3Params):
        raise InvalidParameter("params", params, "expected a Psp3Params or None")
    check_cut(cut)
    return _build(params, cut)


@functools.lru_cache(maxsize=32)
def _build(params: Psp3Params, cut: str) -> BuiltModel:
    urdf = urdf_string(params, cut)
    model = pin.buildModelFromXML(urdf)
    model.gravity = pin.Motion(np.array(params.gravity, dtype=float), np.zeros(3))
    visual = pin.buildGeomFromUrdfString(model, urdf, pin.GeometryType.VISUAL)
    collision = pin.buildGeomFromUrdfString(model, urdf, pin.GeometryType.COLLISION)
    return BuiltModel(cut=cut, urdf=urdf, model=model, visual_model=visual,
                      collision_model=collision, closures=find_closures(model))
