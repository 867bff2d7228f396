"""The ways of opening the robot's loops, and the joint names every cut shares: one owner.

URDF cannot hold loops, so the mechanism is a tree plus closures, and there are three trees:

- ``spherical``: leg 1 complete; the spherical joints of legs 2 and 3 cut (two point
  closures): 9 coordinates, 6 constraints;
- ``platform``: three complete legs, the platform cut into three welded copies (two 6-D
  closures): the paper's 15 coordinates, 12 constraints;
- ``floating``: all three spherical joints opened, the platform a free body (three point
  closures): 13 configuration and 12 velocity coordinates, 9 constraints.

All give the same forces. The actuated joints are ``a1, a2, a3`` on every cut.
"""

from __future__ import annotations

from ..errors import InvalidParameter

__all__ = ["ACTUATED", "CUTS", "FREE_FLYER", "check_cut"]

#: The cuts, in the order used everywhere (URDF files, tables, the ``--cut`` choices).
CUTS = ("spherical", "platform", "floating")

#: Names of the actuated joints, in the order of a, tau_a.
ACTUATED = ("a1", "a2", "a3")

#: Name of the floating cut's free-flyer joint: the platform's pose in {B}.
FREE_FLYER = "platform_free"


def check_cut(cut: object) -> str:
    """``cut`` if it is one of :data:`CUTS`.

    Raises:
        InvalidParameter: another value, with the valid names.
    """
    if not isinstance(cut, str) or cut not in CUTS:
        raise InvalidParameter("cut", cut, "expected one of " + ", ".join(f'"{c}"' for c in CUTS))
    return cut
