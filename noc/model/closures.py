"""Loop closures: how a Pinocchio tree is closed into a mechanism.

A closure joins two frames of the tree. ``kind="point"`` makes their origins coincide (3 scalar
constraints: a spherical joint was cut); ``kind="frame"`` welds them (6 scalar constraints: a
rigid connection was cut). The constraint equations phi(q) = 0 of the paper (eq. 2) are the
stacked closure residuals.

Frame-name convention for models that carry their closures: a pair of frames named
``loop_<id>_<kind>_1`` and ``loop_<id>_<kind>_2`` (``<kind>`` is ``point`` or ``frame``) is one
closure; :func:`find_closures` collects them.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Literal

import pinocchio as pin

from ..errors import InvalidChain, UnknownName, bounded, shown

__all__ = ["CLOSURE_FRAME_PATTERN", "Closure", "find_closures"]

#: Regular expression of the frame names that :func:`find_closures` recognises.
CLOSURE_FRAME_PATTERN = re.compile(
    r"^loop_(?P<id>[A-Za-z0-9]+)_(?P<kind>point|frame)_(?P<side>[12])$")

_SIZES = {"point": 3, "frame": 6}


@dataclass(frozen=True)
class Closure:
    """One loop closure between two frames of a Pinocchio model.

    Attributes:
        frame1: name of the first frame.
        frame2: name of the second frame.
        kind: ``"point"`` (origins coincide, 3 rows) or ``"frame"`` (a 6-D weld, 6 rows).

    Raises:
        InvalidChain: an unknown kind, or the same frame twice.
    """

    frame1: str
    frame2: str
    kind: Literal["point", "frame"] = "point"

    def __post_init__(self) -> None:
        if self.kind not in _SIZES:
            raise InvalidChain(f'closure kind must be "point" or "frame"; got {shown(self.kind)}')
        if not isinstance(self.frame1, str) or not isinstance(self.frame2, str):
            raise InvalidChain(f"closure frames must be names (str); got {shown(self.frame1)}, "
                               f"{shown(self.frame2)}")
        if self.frame1 == self.frame2:
            raise InvalidChain("a closure joins two different frames; got "
                               f'"{bounded(self.frame1)}" twice')

    @property
    def size(self) -> int:
        """Number of scalar constraints: 3 for a point, 6 for a weld."""
        return _SIZES[self.kind]

    def frame_ids(self, model: pin.Model) -> tuple[int, int]:
        """The frame indices of ``frame1`` and ``frame2`` in ``model``.

        Raises:
            UnknownName: a frame is not in the model (the message lists those that are).
        """
        ids = []
        for name in (self.frame1, self.frame2):
            if not model.existFrame(name):
                raise UnknownName(name, "frame", [f.name for f in model.frames])
            ids.append(model.getFrameId(name))
        return ids[0], ids[1]


def find_closures(model: pin.Model) -> tuple[Closure, ...]:
    """The closures that a model carries as frame pairs ``loop_<id>_<kind>_{1,2}``.

    Returns:
        the closures sorted by id.

    Raises:
        InvalidChain: a frame of a pair is missing, or one id has two kinds.
    """
    found: dict[str, dict[str, str]] = {}
    kinds: dict[str, str] = {}
    for frame in model.frames:
        match = CLOSURE_FRAME_PATTERN.match(frame.name)
        if not match:
            continue
        cid, kind, side = match["id"], match["kind"], match["side"]
        if kinds.setdefault(cid, kind) != kind:
            raise InvalidChain(f"loop {cid} has frames of two kinds ({kinds[cid]}, {kind})")
        found.setdefault(cid, {})[side] = frame.name
    closures = []
    for cid in sorted(found):
        pair = found[cid]
        if set(pair) != {"1", "2"}:
            raise InvalidChain(f"loop {cid} needs frames loop_{cid}_{kinds[cid]}_1 and _2; found "
                               f"only {sorted(pair.values())}")
        closures.append(Closure(pair["1"], pair["2"], kinds[cid]))  # type: ignore[arg-type]
    return tuple(closures)
