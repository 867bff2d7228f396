"""The names a robot file refers to, checked against the names it defines, before Pinocchio.

Pinocchio's parsers follow some references loosely: an MJCF ``<connect site2="nosuchsite">``
is silently joined to the world, so that a five-bar's arm is pinned to a fixed point and every
force computed afterwards belongs to another mechanism. MuJoCo refuses such a file, and so do
we: every name an element refers to must be defined in the file, else one
:class:`~noc.errors.InvalidFile` names the file, the line, the element, the attribute, the
missing name and the closest names that exist.

- URDF (:func:`check_urdf_tree`): each joint's ``<parent link>`` and ``<child link>``, a
  ``<mimic joint>``, a ``<transmission>``'s ``<joint name>``; the links must form one tree
  (one root, each link the child of at most one joint, no loop), no deeper than
  ``MAX_DEPTH`` (measured without recursion).
- MJCF (:func:`check_mjcf_references`): the references of MuJoCo's schema listed in
  :data:`MJCF_REFERENCES` (equality constraints, actuators, tendons, sensors, contact pairs
  and exclusions, cameras and lights, assets and default classes).
"""

from __future__ import annotations

from collections.abc import Iterable
from xml.etree.ElementTree import Element

from ..errors import InvalidFile, bounded
from ._common import closest, settings

__all__ = ["MJCF_REFERENCES", "check_mjcf_references", "check_urdf_tree"]

#: MJCF attribute -> the kind of name it refers to (in any element, except as noted below).
MJCF_REFERENCES = {
    "body1": "body", "body2": "body", "body": "body", "site1": "site", "site2": "site",
    "site": "site", "refsite": "site", "joint1": "joint", "joint2": "joint", "joint": "joint",
    "jointinparent": "joint", "geom1": "geom", "geom2": "geom", "geom": "geom",
    "tendon1": "tendon", "tendon2": "tendon", "tendon": "tendon", "actuator": "actuator",
    "mesh": "mesh", "material": "material", "texture": "texture", "hfield": "hfield",
    "class": "class", "childclass": "class", "target": "body",
}
# where the kinds are defined: (the section the element is under, its tags)
_DEFINED = {
    "body": ("worldbody", ("body",)), "site": ("worldbody", ("site",)),
    "joint": ("worldbody", ("joint", "freejoint")), "geom": ("worldbody", ("geom",)),
    "tendon": ("tendon", ("fixed", "spatial")), "mesh": ("asset", ("mesh",)),
    "material": ("asset", ("material",)), "texture": ("asset", ("texture",)),
    "hfield": ("asset", ("hfield",)),
}
_ACTUATOR_SECTIONS = ("actuator",)
_OBJTYPES = {"body": "body", "xbody": "body", "geom": "geom", "site": "site"}


def _sections(root: Element, tag: str) -> Iterable[Element]:
    """Every element under the top-level sections ``<tag>`` of ``root``."""
    for section in root.findall(tag):
        yield from section.iter()


def _asset_name(elem: Element) -> str:
    """An element's name; a mesh, texture or hfield without one is named after its file."""
    name = elem.get("name")
    if not name and elem.tag in ("mesh", "texture", "hfield") and elem.get("file"):
        stem = elem.get("file", "").replace("\\", "/").rsplit("/", 1)[-1]
        name = stem.rsplit(".", 1)[0] if "." in stem else stem
    return name or ""


def _mjcf_names(root: Element) -> dict[str, list[str]]:
    """Each kind of MJCF name -> the names the file defines, in the file's order."""
    names: dict[str, list[str]] = {kind: [] for kind in (*_DEFINED, "actuator", "class")}
    for kind, (section, tags) in _DEFINED.items():
        names[kind] = [_asset_name(e) for e in _sections(root, section)
                       if e.tag in tags and _asset_name(e)]
    names["body"].insert(0, "world")  # the world body, always there
    names["actuator"] = [e.get("name", "") for e in _sections(root, "actuator")
                         if e.get("name")]
    names["class"] = ["main"] + [e.get("class", "") for e in _sections(root, "default")
                                 if e.tag == "default" and e.get("class")]
    return names


def _repeated(names: list[str]) -> str:
    """The first name of ``names`` that appears twice (there is one)."""
    seen: set[str] = set()
    for n in names:
        if n in seen:
            return n
        seen.add(n)
    raise ValueError("no repeated name")


def _check_unique(root: Element, name: str, lines: dict[Element, int],
                  names: dict[str, list[str]]) -> None:
    """No two elements of one kind share a name (MuJoCo: "repeated name")."""
    for kind, listed in names.items():
        if len(set(listed)) == len(listed):
            continue
        twice = _repeated(listed)
        tags = _DEFINED.get(kind, ("", (kind,)))[1] if kind != "class" else ("default",)
        attr = "class" if kind == "class" else "name"
        where = [e for e in root.iter() if e.tag in tags and e.get(attr) == twice]
        raise InvalidFile(name, f'two {kind}s are named "{bounded(twice)}" (lines '
                          f"{', '.join(str(lines.get(e, '?')) for e in where[:2])}); MuJoCo "
                          "refuses a repeated name, and a reference to it would be ambiguous: "
                          "rename one", lines.get(where[1]) if len(where) > 1 else None)


def check_mjcf_references(root: Element, name: str, lines: dict[Element, int]) -> None:
    """Every name an element of an MJCF file refers to is defined in it.

    Raises:
        InvalidFile: two elements of one kind with the same name, or the first reference to a
            name that is not defined, naming the line, the element, the attribute, the name,
            and the closest names of that kind.
    """
    names = _mjcf_names(root)
    _check_unique(root, name, lines, names)
    sets = {kind: set(v) for kind, v in names.items()}
    for elem in root.iter():
        for attr, raw in elem.attrib.items():
            kind = MJCF_REFERENCES.get(attr)
            if attr in ("objname", "refname"):  # a sensor's object, typed by objtype/reftype
                kind = _OBJTYPES.get(elem.get("objtype" if attr == "objname" else "reftype", ""))
            if kind is None or (attr == "class" and elem.tag == "default"):
                continue  # <default class="x"> defines the class x
            if attr == "target" and elem.tag not in ("camera", "light"):
                continue
            if raw in sets[kind]:
                continue
            label = f'<{elem.tag}{" " + bounded(elem.get("name")) if elem.get("name") else ""}>'
            raise InvalidFile(name, f'{label} {attr}="{bounded(raw)}": no {kind} of that '
                              "name in the file (MuJoCo refuses such a reference)"
                              f"{closest(raw, names[kind], kind)}", lines.get(elem))


def check_urdf_tree(root: Element, name: str, lines: dict[Element, int]) -> None:
    """The links and joints of a URDF form one tree, and every name they refer to exists.

    Raises:
        InvalidFile: two links or two joints of the same name; a joint's parent or child
            link, a mimic joint or a transmission joint that is not in the file (with the
            closest names), a link that is the child of two joints, a loop of joints, more
            than one root link, or a tree deeper than ``MAX_DEPTH`` links.
    """
    links = [link.get("name", "") for link in root.findall("link")]
    link_set = set(links)
    joints = root.findall("joint")
    joint_names = [j.get("name", "") for j in joints]
    joint_set = set(joint_names)
    for kind, listed, elems in (("link", links, root.findall("link")),
                                ("joint", joint_names, joints)):
        if len(set(listed)) != len(listed):
            twice = _repeated(listed)
            where = [e for e in elems if e.get("name", "") == twice]
            raise InvalidFile(name, f'two {kind}s are named "{bounded(twice)}"; a URDF needs '
                              "unique names: rename one", lines.get(where[1]))
    parent_of: dict[str, str] = {}
    for joint in joints:
        label = f"<joint {bounded(joint.get('name', ''))}>"
        line = lines.get(joint)
        ends = {}
        for side in ("parent", "child"):
            elem = joint.find(side)
            link = None if elem is None else elem.get("link")
            if link is None:
                raise InvalidFile(name, f"{label}: no <{side} link=...>; a joint joins a parent "
                                  "link to a child link", line)
            if link not in link_set:
                raise InvalidFile(name, f'{label} <{side} link="{bounded(link)}">: no link '
                                  f"of that name in the file{closest(link, links, 'link')}",
                                  lines.get(elem, line))
            ends[side] = link
        if ends["child"] in parent_of:
            raise InvalidFile(name, f'{label}: link "{bounded(ends["child"])}" is already '
                              "the child of another joint; a URDF is a tree (write a loop as "
                              "a closure)", line)
        parent_of[ends["child"]] = ends["parent"]
        mimic = joint.find("mimic")
        if mimic is not None and mimic.get("joint") not in joint_set:
            raw = mimic.get("joint") or ""
            raise InvalidFile(name, f'{label} <mimic joint="{bounded(raw)}">: no joint of '
                              f"that name in the file{closest(raw, joint_names, 'joint')}",
                              lines.get(mimic, line))
    for transmission in root.findall("transmission"):
        for elem in transmission.findall("joint"):
            raw = elem.get("name") or ""
            if raw not in joint_set:
                raise InvalidFile(name, f'<transmission> <joint name="{bounded(raw)}">: no '
                                  f"joint of that name in the file"
                                  f"{closest(raw, joint_names, 'joint')}", lines.get(elem))
    roots = [link for link in links if link not in parent_of]
    if len(links) > 1 and len(roots) != 1:
        what = (f"{len(roots)} root links ({', '.join(bounded(r) for r in roots[:5])}"
                f"{', ...' if len(roots) > 5 else ''})" if roots else "no root link (a loop)")
        raise InvalidFile(name, f"the links do not form one tree: {what}; join every link to "
                          "one root by a joint")
    _check_depth(parent_of, name, settings().MAX_DEPTH)


def _check_depth(parent_of: dict[str, str], name: str, max_depth: int) -> None:
    """The depth of each link (iteratively, each link once); refuse loops and deep trees."""
    depth: dict[str, int] = {}
    for start in parent_of:
        path = []
        link = start
        while link in parent_of and link not in depth:
            path.append(link)
            if len(path) > len(parent_of):
                raise InvalidFile(name, f'the joints make a loop through link "{bounded(start)}"; '
                                  "a URDF is a tree (write a loop as a closure)")
            link = parent_of[link]
        base = depth.get(link, 0)
        for k, item in enumerate(reversed(path), start=1):
            depth[item] = base + k
        if depth.get(start, 0) > max_depth:
            raise InvalidFile(name, f"too deep: a chain of {depth[start]} joints from the root "
                              f"link; at most {max_depth} are accepted (noc.loaders.MAX_DEPTH)")
