"""Loop closures: how a Pinocchio tree is closed into a mechanism.

A :class:`Closure` joins two frames of the tree, c1 (``frame1``) and c2 (``frame2``), through a
joint that was cut. Its *kind* says which relative motions of c2 with respect to c1 the cut joint
forbids; each kind is a set of rows of the relative twist of the two frames, expressed in c1:

=============  =====  ==============================================================
kind           rows   what is kept (``axis`` a, given in frame1's coordinates)
=============  =====  ==============================================================
point          3      the origins coincide (a ball joint was cut)
frame          6      a weld: the frames coincide (a rigid connection was cut)
revolute       5      origins coincide, relative rotation only about a
prismatic      5      no relative rotation, relative translation only along a
cylindrical    4      rotation about and translation along the line through c1's origin along a
universal      4      origins coincide, no relative rotation about a x a2 (the cross axes:
                      a fixed in body 1, ``axis2`` fixed in body 2, given in frame2's coordinates)
planar         3      c2's origin stays in the plane through c1's origin normal to a, relative
                      rotation only about a
distance       1      the origins stay ``length`` apart (a rod with two ball ends)
=============  =====  ==============================================================

An axis is fixed in both bodies: in frame2's coordinates it is the same vector at the reference
pose, where the closure is assembled (for ``universal``, ``axis2`` is given in frame2's own
coordinates). The constraint equations phi(q) = 0 of the paper (eq. 2) are the stacked closure
residuals.

A :class:`JointCoupling` ties two one-dof joints by a polynomial (MuJoCo's ``<equality joint>``):
one row, ``q1 - offset1 = sum_k polycoef[k] (q2 - offset2)^k``.

Frame-name convention for models that carry their closures: a pair of frames named
``loop_<id>_<kind>_1`` and ``loop_<id>_<kind>_2`` (``<kind>`` is ``point`` or ``frame``) is one
closure; :func:`find_closures` collects them.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Literal

import numpy as np
import pinocchio as pin

from ..errors import InvalidChain, UnknownName, bounded, shown

__all__ = ["CLOSURE_FRAME_PATTERN", "CLOSURE_KINDS", "Closure", "JointCoupling", "find_closures"]

#: Regular expression of the frame names that :func:`find_closures` recognises.
CLOSURE_FRAME_PATTERN = re.compile(
    r"^loop_(?P<id>[A-Za-z0-9]+)_(?P<kind>point|frame)_(?P<side>[12])$")

#: The closure kinds and their number of scalar constraints (rows of phi and Phi).
CLOSURE_KINDS: dict[str, int] = {"point": 3, "frame": 6, "revolute": 5, "prismatic": 5,
                                 "cylindrical": 4, "universal": 4, "planar": 3, "distance": 1}
_AXIS_KINDS = frozenset({"revolute", "prismatic", "cylindrical", "universal", "planar"})

Kind = Literal["point", "frame", "revolute", "prismatic", "cylindrical", "universal", "planar",
               "distance"]


def _unit(value: object, what: str) -> tuple[float, float, float]:
    """A unit 3-vector from ``value`` (any non-zero finite 3-vector), else InvalidChain."""
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        v = np.zeros(0)
    if v.shape != (3,) or not np.all(np.isfinite(v)) or not np.linalg.norm(v) > 1e-12:
        raise InvalidChain(f"{what} must be a non-zero finite 3-vector, e.g. (0, 0, 1); got "
                           f"{shown(value)}")
    v = v / np.linalg.norm(v)
    return (float(v[0]), float(v[1]), float(v[2]))


@dataclass(frozen=True)
class Closure:
    """One loop closure between two frames of a Pinocchio model.

    Attributes:
        frame1: name of the first frame (c1; the rows are expressed in it).
        frame2: name of the second frame (c2).
        kind: one of :data:`CLOSURE_KINDS` (see the module notes); default ``"point"``.
        axis: the kind's axis (a unit 3-vector in frame1's coordinates; normalized on the way
            in) for revolute, prismatic, cylindrical, universal (body 1's cross axis) and
            planar (the plane's normal); None for the other kinds.
        axis2: universal only: body 2's cross axis in frame2's coordinates, perpendicular to
            ``axis`` at the reference pose; None otherwise.
        length: distance only: the fixed distance between the origins [m]; None takes the
            distance at the chain's reference pose. Zero is refused by the chain (a rod of
            no length is a point closure).

    Raises:
        InvalidChain: an unknown kind, the same frame twice, a missing or needless axis, an
            axis that is not a non-zero finite 3-vector, or a negative length.
    """

    frame1: str
    frame2: str
    kind: Kind = "point"
    axis: tuple[float, float, float] | None = None
    axis2: tuple[float, float, float] | None = None
    length: float | None = None

    def __post_init__(self) -> None:
        if self.kind not in CLOSURE_KINDS:
            raise InvalidChain(f"closure kind must be one of {', '.join(CLOSURE_KINDS)}; got "
                               f"{shown(self.kind)}")
        if not isinstance(self.frame1, str) or not isinstance(self.frame2, str):
            raise InvalidChain(f"closure frames must be names (str); got {shown(self.frame1)}, "
                               f"{shown(self.frame2)}")
        if self.frame1 == self.frame2:
            raise InvalidChain("a closure joins two different frames; got "
                               f'"{bounded(self.frame1)}" twice')
        where = f'{self.kind} closure "{bounded(self.frame1)}" -- "{bounded(self.frame2)}"'
        if self.kind in _AXIS_KINDS:
            if self.axis is None:
                raise InvalidChain(f"the {where} needs an axis (a 3-vector in frame1's "
                                   "coordinates), e.g. axis=(0, 0, 1)")
            object.__setattr__(self, "axis", _unit(self.axis, f"the axis of the {where}"))
        elif self.axis is not None:
            raise InvalidChain(f"the {where} takes no axis; got {shown(self.axis)} (only "
                               "revolute, prismatic, cylindrical, universal and planar do)")
        if self.kind == "universal":
            if self.axis2 is None:
                raise InvalidChain(f"the {where} needs axis2, body 2's cross axis in frame2's "
                                   "coordinates, e.g. axis2=(0, 1, 0)")
            object.__setattr__(self, "axis2", _unit(self.axis2, f"axis2 of the {where}"))
        elif self.axis2 is not None:
            raise InvalidChain(f"the {where} takes no axis2 (only universal does); got "
                               f"{shown(self.axis2)}")
        if self.kind == "distance":
            if self.length is not None:
                if not (isinstance(self.length, (int, float)) and math.isfinite(self.length)
                        and self.length >= 0.0):
                    raise InvalidChain(f"the length of the {where} must be a finite number "
                                       f">= 0 [m]; got {shown(self.length)}")
                object.__setattr__(self, "length", float(self.length))
        elif self.length is not None:
            raise InvalidChain(f"the {where} takes no length (only distance does); got "
                               f"{shown(self.length)}")

    @property
    def size(self) -> int:
        """Number of scalar constraints (rows): see :data:`CLOSURE_KINDS`."""
        return CLOSURE_KINDS[self.kind]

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


@dataclass(frozen=True)
class JointCoupling:
    """A polynomial coupling of two one-dof joints (one row), MuJoCo's ``<equality joint>``.

    The row is ``(q1 - offset1) - sum_k polycoef[k] (q2 - offset2)^k = 0``; with ``joint2``
    None, joint1 is held at ``offset1 + polycoef[0]``.

    Attributes:
        joint1: name of the coupled one-dof joint.
        joint2: name of the driving one-dof joint, or None.
        polycoef: the polynomial's coefficients (c0, c1, ...), at most 5 [rad or m per
            rad^k or m^k]; default (0, 1): q1 - offset1 = q2 - offset2.
        offset1, offset2: the joints' reference values (MuJoCo's qpos0) [rad or m].

    Raises:
        InvalidChain: joint names that are not str, the same joint twice, or coefficients
            that are not 1 to 5 finite numbers.
    """

    joint1: str
    joint2: str | None = None
    polycoef: tuple[float, ...] = (0.0, 1.0)
    offset1: float = 0.0
    offset2: float = 0.0

    kind = "coupling"

    def __post_init__(self) -> None:
        if not isinstance(self.joint1, str) or not (self.joint2 is None
                                                    or isinstance(self.joint2, str)):
            raise InvalidChain(f"coupled joints must be names (str); got {shown(self.joint1)}, "
                               f"{shown(self.joint2)}")
        if self.joint1 == self.joint2:
            raise InvalidChain(f'a joint coupling joins two different joints; got '
                               f'"{bounded(self.joint1)}" twice')
        try:
            c = tuple(float(x) for x in self.polycoef)
        except (TypeError, ValueError):
            c = ()
        if not 1 <= len(c) <= 5 or not all(map(math.isfinite, c)):
            raise InvalidChain(f"polycoef must be 1 to 5 finite numbers; got "
                               f"{shown(self.polycoef)}")
        object.__setattr__(self, "polycoef", c)
        for name in ("offset1", "offset2"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise InvalidChain(f"{name} must be a finite number; got {shown(v)}")
            object.__setattr__(self, name, float(v))

    @property
    def size(self) -> int:
        """Number of scalar constraints: 1."""
        return 1

    @property
    def frame1(self) -> str:
        """joint1's name: a coupling has no frames; listings of closures show its joints."""
        return self.joint1

    @property
    def frame2(self) -> str:
        """joint2's name (``"(none)"`` without joint2), as :attr:`frame1`."""
        return "(none)" if self.joint2 is None else self.joint2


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
