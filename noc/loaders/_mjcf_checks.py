"""The checks of an MJCF file before Pinocchio reads it (private to :mod:`noc.loaders.mjcf`).

In order: the streaming screen (size, XML safety, depth and counts: :mod:`._screen`), no
``<include>``, one top-level body, the numbers (finite; masses and inertias physical, by the
validation every loader shares: :mod:`._inertia`), the names every element refers to
(:mod:`._references`), the velocity coordinates of the file's joints (within
``MAX_CHAIN_NV``, as Pinocchio's MJCF parser takes memory cubic in them) and the number of
closures (``MAX_CLOSURES``). Nothing here recurses.

A static body (no joint in it or above it: welded to the world) needs no inertia, as in
MuJoCo; Pinocchio's parser, under ``<compiler inertiafromgeom="false">``, refuses a body
without ``<inertial>``. :func:`text_for_pinocchio` gives such bodies a zero ``<inertial>`` in
the text that Pinocchio reads (the file itself is never changed), and a *moving* body without
one is refused here with the fix.
"""

from __future__ import annotations

import math
import re
from xml.etree.ElementTree import Element

from ..errors import InvalidFile, bounded, shown
from ._common import settings
from ._inertia import check_inertia, check_mass, full_inertia
from ._references import check_mjcf_references
from ._screen import Screened, insert_after_start_tag, screen

__all__ = ["screen_mjcf", "text_for_pinocchio"]

_EQUALITIES = ("connect", "weld", "joint")
_NUMERIC = ("polycoef", "pos", "quat", "euler", "axisangle", "xyaxes", "zaxis", "axis", "mass",
            "diaginertia", "fullinertia", "anchor", "relpose", "range", "ref", "gravity",
            "fromto", "size", "density", "gear")
_TOKEN = re.compile(r"[+-]?((\d+\.?\d*|\.\d+)([eE][+-]?\d+)?|nan|inf|infinity)", re.IGNORECASE)
_DOFS = {"hinge": 1, "slide": 1, "ball": 3, "free": 6}
# elements of <worldbody> whose contents Pinocchio's parser drops, and the fix
_DROPPED = {
    "frame": "move its children into its parent body, with the frame's pos and orientation "
             "composed into theirs",
    "replicate": "write the replicated bodies out",
    "attach": "write the attached model's bodies out",
    "composite": "write its bodies out", "flexcomp": "write its bodies out",
}
_ZERO_INERTIAL = b'<inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>'
_PLACEMENT = ("pos", "quat", "euler", "axisangle", "xyaxes", "zaxis")
#: The body that wraps a placed top-level body in the copy Pinocchio reads (a frame of the model).
ROOT_WRAP = b'<body name="noc_mjcf_root">'


def _label(elem: Element) -> str:
    """``<tag name>`` of an element, for messages."""
    return f'<{elem.tag}{" " + bounded(elem.get("name")) if elem.get("name") else ""}>'


def _numbers(elem: Element, key: str, raw: str, name: str, line: int | None) -> list[float]:
    """The numbers of an attribute, else :class:`InvalidFile`."""
    where = f"{_label(elem)} {key}"
    tokens = raw.split()
    if not tokens or not all(_TOKEN.fullmatch(t) for t in tokens):
        raise InvalidFile(name, f"{where}={shown(raw)} is not a list of numbers", line)
    values = [float(t) for t in tokens]
    if not all(math.isfinite(v) for v in values):
        raise InvalidFile(name, f"{where}={shown(raw)} is not finite; give finite numbers", line)
    return values


def _check_numbers(root: Element, name: str, lines: dict[Element, int]) -> None:
    """Numeric attributes are finite; masses, densities and inertias physical."""
    owner = {inertial: body for body in root.iter("body")
             if (inertial := body.find("inertial")) is not None}
    for elem in root.iter():
        line = lines.get(elem)
        values = {key: _numbers(elem, key, elem.get(key, ""), name, line)
                  for key in _NUMERIC if elem.get(key) is not None}
        for key in ("mass", "density"):
            if key in values and min(values[key]) < 0.0:
                raise InvalidFile(name, f"{_label(elem)} {key}={shown(elem.get(key))} is "
                                  "negative; a mass or density must be >= 0", line)
        if elem.tag != "inertial":
            continue
        what = f"{_label(owner[elem])} <inertial>" if elem in owner else _label(elem)
        if "mass" in values:
            check_mass(values["mass"][0], name, what, line)
        if "diaginertia" in values:
            d = values["diaginertia"]
            if len(d) != 3:
                raise InvalidFile(name, f"{what}: diaginertia must be 3 numbers", line)
            if min(d) < 0.0:
                raise InvalidFile(name, f"{what}: diaginertia={shown(elem.get('diaginertia'))} "
                                  "is negative; a principal moment of inertia must be >= 0",
                                  line)
            check_inertia(full_inertia(*d), name, what + " diaginertia", line)
        if "fullinertia" in values:
            f = values["fullinertia"]
            if len(f) != 6:
                raise InvalidFile(name, f"{what}: fullinertia must be 6 numbers (ixx iyy izz "
                                  "ixy ixz iyz)", line)
            check_inertia(full_inertia(*f), name, what + " fullinertia", line)


def _top_level_bodies(worldbody: Element) -> list[Element]:
    """The bodies directly under ``<worldbody>``."""
    return [child for child in worldbody if child.tag == "body"]


def _moving(root: Element) -> dict[Element, bool]:
    """Each body of the world: whether it moves (a joint in it or in a body above it)."""
    moving: dict[Element, bool] = {}
    stack = [(child, False) for wb in root.findall("worldbody") for child in wb]
    while stack:
        elem, above = stack.pop()
        if elem.tag == "body":
            above = above or any(c.tag in ("joint", "freejoint") for c in elem)
            moving[elem] = above
        stack.extend((child, above) for child in elem)
    return moving


def _dofs(root: Element) -> int:
    """The velocity coordinates of the joints of the file's bodies."""
    n = 0
    for body in (b for wb in root.findall("worldbody") for b in wb.iter("body")):
        for child in body:
            if child.tag == "freejoint":
                n += 6
            elif child.tag == "joint":
                n += _DOFS.get(child.get("type", "hinge"), 1)
    return n


def screen_mjcf(text: str, name: str) -> Screened:
    """Parse and check the MJCF text before Pinocchio reads it.

    Raises:
        InvalidFile: as :func:`noc.loaders.read_mjcf` says, naming the element and the line.
    """
    pkg = settings()
    screened = screen(text, name, "mujoco", "an MJCF file",
                      {"body": (pkg.MAX_BODIES, "MAX_BODIES", "bodies"),
                       "joint": (pkg.MAX_JOINTS, "MAX_JOINTS", "joints")})
    root, lines = screened.root, screened.lines
    for tag, fix in _DROPPED.items():
        elem = next((e for wb in root.findall("worldbody") for e in wb.iter(tag)), None)
        if elem is not None:
            raise InvalidFile(name, f"<{tag}> is not supported: Pinocchio 4.1's MJCF parser "
                              "drops what is inside it without a word (MuJoCo reads it), which "
                              f"would make another mechanism; {fix}", lines.get(elem))
    include = root.find(".//include")
    if include is not None:
        raise InvalidFile(name, f"<include file={shown(include.get('file'))}> is not "
                          "supported; inline the included file", lines.get(include))
    bodies = [b for wb in root.findall("worldbody") for b in _top_level_bodies(wb)]
    if len(bodies) > 1:
        names = ", ".join(f'"{bounded(b.get("name", "?"))}" (line {lines.get(b)})'
                          for b in bodies[1:6]) + (", ..." if len(bodies) > 6 else "")
        raise InvalidFile(
            name, f"{len(bodies)} top-level bodies under <worldbody>: Pinocchio's MJCF parser "
            f"reads only the first one and would silently drop {names}. Nest all of them under "
            'one world-fixed root body (a <body name="base"> with no joint; it needs no '
            "inertia), which changes nothing physically", lines.get(bodies[1]))
    _check_numbers(root, name, lines)
    check_mjcf_references(root, name, lines)
    n_joints = sum(1 for wb in root.findall("worldbody") for body in wb.iter("body")
                   for child in body if child.tag in ("joint", "freejoint"))
    if n_joints > pkg.MAX_JOINTS:
        raise InvalidFile(name, f"too large: {n_joints} joints; at most {pkg.MAX_JOINTS} are "
                          "accepted (noc.loaders.MAX_JOINTS)")
    nv = _dofs(root)
    if nv > pkg.MAX_CHAIN_NV:
        raise InvalidFile(name, f"too large: its joints have {nv} velocity coordinates; at "
                          f"most {pkg.MAX_CHAIN_NV} are accepted (noc.loaders.MAX_CHAIN_NV), "
                          "as Pinocchio's MJCF parser takes memory cubic in them (0.4 GB at "
                          "200, 24 GB at 1000)")
    for block in root.findall("equality"):
        for elem in block:
            if elem.tag not in _EQUALITIES:
                raise InvalidFile(name, f"{_label(elem)} in <equality> is not supported: noc "
                                  "reads <connect>, <weld> and <joint> only, and Pinocchio "
                                  "ignores the others without a word, which would make another "
                                  "mechanism; remove it or write it as one of those",
                                  lines.get(elem))
            if elem.get("active", "true") != "true":
                raise InvalidFile(name, f"{_label(elem)} in <equality> has active="
                                  f"{shown(elem.get('active'))}: an inactive constraint is not "
                                  "a closure of the mechanism; remove it, or make it active",
                                  lines.get(elem))
            if elem.tag == "joint":
                coef = elem.get("polycoef")
                if coef is not None and len(coef.split()) > 5:
                    raise InvalidFile(name, f"{_label(elem)} polycoef={shown(coef)}: at most 5 "
                                      "coefficients (MuJoCo's quartic)", lines.get(elem))
                if elem.get("joint1") is None:
                    raise InvalidFile(name, f"{_label(elem)} in <equality> has no joint1; give "
                                      "the coupled joint (joint1) and the driving one (joint2)",
                                      lines.get(elem))
    n_closures = sum(1 for block in root.findall("equality") for e in block
                     if e.tag in _EQUALITIES)
    if n_closures > pkg.MAX_CLOSURES:
        raise InvalidFile(name, f"too many closures: {n_closures} <connect>, <weld> and "
                          f"<joint>; at most {pkg.MAX_CLOSURES} are accepted "
                          "(noc.loaders.MAX_CLOSURES)")
    return screened


def _placed_root(root: Element) -> Element | None:
    """The ``<worldbody>`` whose one top-level body has a placement and no free joint, if any.

    Pinocchio 4.1's MJCF parser drops the placement (``pos`` and orientation) of the first
    body under ``<worldbody>``: a tilted or raised root would silently turn gravity or move
    the whole robot. Wrapped in a body without placement (in the copy Pinocchio reads), it is
    read as MuJoCo reads it. A root with a free joint is left as it is (its placement is the
    free joint's start).
    """
    for wb in root.findall("worldbody"):
        bodies = _top_level_bodies(wb)
        if len(bodies) != 1:
            continue
        body = bodies[0]
        free = body.find("freejoint") is not None or any(
            j.get("type") == "free" for j in body.findall("joint"))
        if not free and any(body.get(a) is not None for a in _PLACEMENT):
            return wb
    return None


def text_for_pinocchio(text: str, screened: Screened, name: str) -> bytes | None:
    """The text Pinocchio should read, or ``None`` if it is the file as it is.

    Under ``<compiler inertiafromgeom="false">`` Pinocchio refuses a body without
    ``<inertial>``; a static body gets a zero one (its inertia does not enter the dynamics:
    it is welded to the world), and a moving body without one is refused. A top-level body
    with a placement is wrapped in a body ``noc_mjcf_root`` without one
    (:func:`_placed_root`), so that Pinocchio keeps its placement as MuJoCo does.

    Raises:
        InvalidFile: a moving body without ``<inertial>`` under ``inertiafromgeom="false"``.
    """
    root, lines = screened.root, screened.lines
    static = []
    if any(c.get("inertiafromgeom") == "false" for c in root.findall("compiler")):
        for body, moving in _moving(root).items():
            if body.find("inertial") is not None:
                continue
            if moving:
                raise InvalidFile(name, f"{_label(body)} moves but has no <inertial>, and "
                                  '<compiler inertiafromgeom="false"> takes none from its '
                                  'geoms: give it <inertial pos="..." mass="..." '
                                  'diaginertia="..."/> (a static body, with no joint in it or '
                                  "above it, needs none)", lines.get(body))
            static.append(body)
    placed = _placed_root(root)
    if not static and placed is None:
        return None
    data = text.encode("utf-8")
    for body in sorted(static, key=lambda b: screened.offsets[b], reverse=True):
        data = insert_after_start_tag(data, screened.offsets[body], _ZERO_INERTIAL, "body")
    if placed is not None:  # the offsets before it are unchanged by the insertions after it
        end = data.rfind(b"</worldbody>")
        data = data[:end] + b"</body>" + data[end:]
        data = insert_after_start_tag(data, screened.offsets[placed],
                                      ROOT_WRAP + _ZERO_INERTIAL, "worldbody")
    return data
