"""Frame-name conventions by which a tree carries its loop closures.

Two conventions are recognised, and may be mixed in one model:

- ours (:data:`noc.closures.CLOSURE_FRAME_PATTERN`): ``loop_<id>_<kind>_1`` and
  ``loop_<id>_<kind>_2``, ``<kind>`` being ``point`` or ``frame``;
- onshape-to-robot's (:data:`ONSHAPE_FRAME_PATTERN`): a mate named ``closing_<name>`` is
  exported as the frames ``closing_<name>_1`` and ``closing_<name>_2`` (dummy links on fixed
  joints in a URDF). The kind is not in the names: onshape-to-robot itself writes a MuJoCo
  ``connect`` (a point) for ball and revolute mates and a ``weld`` for fastened ones. We read
  them as **point** closures by default, the most common case (a ball mate; a closure frame
  at a spherical joint's centre) and the one that cannot over-constrain a loop; pass
  ``onshape_kind="frame"`` for welds. A revolute mate is exported with a second pair
  ``closing_<name>_1_z`` / ``closing_<name>_2_z`` 0.1 m along the hinge axis: it is one more
  point closure (two points make a hinge), named ``closing_<name>_z``; with
  ``onshape_kind="frame"`` the second pair is redundant and is skipped.
"""

from __future__ import annotations

import re
from typing import Literal

import pinocchio as pin

from ..errors import InvalidChain, shown
from ..model.closures import Closure, find_closures

__all__ = ["ONSHAPE_FRAME_PATTERN", "OnshapeKind", "detect_closures", "onshape_closures"]

#: The frame names of onshape-to-robot's closures: ``closing_<name>_<1|2>[_z]``.
ONSHAPE_FRAME_PATTERN = re.compile(r"^closing_(?P<name>.+)_(?P<side>[12])(?P<hinge>_z)?$")

#: The kind of the ``closing_`` pairs: ``"point"`` (3 rows) or ``"frame"`` (a 6-D weld).
OnshapeKind = Literal["point", "frame"]


def onshape_closures(model: pin.Model, kind: OnshapeKind = "point") -> tuple[Closure, ...]:
    """The closures of the frame pairs ``closing_<name>_1`` / ``closing_<name>_2``.

    Args:
        model: the tree.
        kind: the kind of every pair, ``"point"`` or ``"frame"``.

    Returns:
        the closures sorted by name (a hinge's ``_z`` pair after its main pair).

    Raises:
        InvalidChain: ``kind`` is neither, or a pair has only one of its two frames.
    """
    if kind not in ("point", "frame"):
        raise InvalidChain(f'onshape_kind must be "point" or "frame"; got {shown(kind)}')
    pairs: dict[str, dict[str, str]] = {}
    for frame in model.frames:
        match = ONSHAPE_FRAME_PATTERN.match(frame.name)
        if not match:
            continue
        if match["hinge"] and kind == "frame":
            continue  # a weld of the main pair already fixes the hinge axis
        key = match["name"] + (match["hinge"] or "")
        pairs.setdefault(key, {})[match["side"]] = frame.name
    closures = []
    for key in sorted(pairs):
        pair = pairs[key]
        if set(pair) != {"1", "2"}:
            raise InvalidChain(f"closure closing_{key} needs the frames closing_{key}_1 and "
                               f"closing_{key}_2 (onshape-to-robot); found only "
                               f"{sorted(pair.values())}")
        closures.append(Closure(pair["1"], pair["2"], kind))
    return tuple(closures)


def detect_closures(model: pin.Model, onshape_kind: OnshapeKind = "point"
                    ) -> tuple[Closure, ...]:
    """Every closure that the frame names of ``model`` carry: ours, then onshape-to-robot's.

    Raises:
        InvalidChain: an incomplete pair, or one of our ids with two kinds
            (:func:`~noc.closures.find_closures`, :func:`onshape_closures`).
    """
    return find_closures(model) + onshape_closures(model, onshape_kind)
