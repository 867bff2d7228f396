"""Closure files in the example-parallel-robots format (a ``robot.yaml`` beside ``robot.urdf``).

The format (Gepetto's example-parallel-robots, ``completeRobotLoader``)::

    closed_loop: [[frame_A, frame_B], ...]   # required: the frame pairs, one per closure
    type: ['3d', '6d', revolute, ...]        # required: one per pair (see below)
    name_mot: [joint, ...]                   # the actuated joints (required unless given)
    joint_name: [joint, ...]                 # optional, with joint_type: joints to retype
    joint_type: [SPHERICAL | FIXED | UJOINT_<AB>, ...]
    axis: [null, [0, 1, 0], ...]             # optional (our extension): one per pair
    axis2: [...]                             # optional, universal closures only
    length: [...]                            # optional, distance closures only [m]

Frame names are Pinocchio frame names: a link's name (often a light dummy link on a fixed
joint, as onshape-to-robot exports frames), a fixed joint's name, or a joint's name (its joint
frame, on the child side). ``type`` is ``3d`` / ``3D`` (a point closure), ``6d`` / ``6D``
(a 6-D weld), or the name of a kind of :data:`noc.CLOSURE_KINDS` (``point``, ``frame``,
``revolute``, ``prismatic``, ``cylindrical``, ``universal``, ``planar``, ``distance``),
case-insensitive. The original loader reads any other string as a weld; we refuse it, since
a misspelt kind would silently weld a ball joint. ``axis``, ``axis2`` and ``length`` have
one entry per pair, ``null`` where the closure takes none: ``axis[k]`` ``[x, y, z]`` in the
coordinates of the pair's first frame (revolute, prismatic, cylindrical, universal, planar),
``axis2[k]`` in the second frame's (universal), ``length[k]`` [m] (distance; ``null`` takes
the distance at the reference pose). A missing, needless or malformed entry is an error naming
the key, the closure and the line.

Retyping (as the original loader): ``SPHERICAL`` replaces the joint by a spherical joint
(nq 4, nv 3) at its placement; ``UJOINT_<AB>`` (A, B two different axes of X, Y, Z) by two
revolute joints about the joint frame's axes A then B, named ``<joint>_<A>`` and
``<joint>_<B>`` (the joint's own name stays a frame at the second one); ``FIXED`` locks the
joint at zero (``pin.buildReducedModel``). Retyped models keep their inertias and frames but
not their joint limits (which the dynamics does not use).

Read with ``yaml.SafeLoader``, within limits: at most ``noc.loaders.MAX_YAML_BYTES``, nested at
most ``MAX_YAML_DEPTH`` levels, and at most ``MAX_YAML_NODES`` values once the aliases are
expanded (counted as the file is read, so that a file of nested aliases is refused at once);
every error is an :class:`~noc.errors.InvalidFile` naming the
file, the key (``closed_loop[2][1]``, ``type[0]``, ``axis[1]``, ...) and, where the file has
one, the line.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field

import pinocchio as pin
import yaml

from ..errors import InvalidChain, InvalidFile, bounded, shown
from ..model.closures import Closure
from ._closure_kinds import OPTION_KEYS, closure_kind, closure_options
from ._common import closest, read_text, settings

__all__ = ["JOINT_TYPES", "ClosureFile", "read_closure_file"]

#: The joint types of ``joint_type`` (besides ``UJOINT_<AB>`` with A != B among X, Y, Z).
JOINT_TYPES = ("SPHERICAL", "FIXED", "UJOINT_XY", "UJOINT_XZ", "UJOINT_YX", "UJOINT_YZ",
               "UJOINT_ZX", "UJOINT_ZY")

_UJOINT = re.compile(r"^UJOINT_(?P<a>[XYZ])(?P<b>[XYZ])$")
_REVOLUTE = {"X": pin.JointModelRX, "Y": pin.JointModelRY, "Z": pin.JointModelRZ}
_KNOWN_KEYS = {"closed_loop", "type", "name_mot", "joint_name", "joint_type", *OPTION_KEYS}


@dataclass(frozen=True)
class ClosureFile:
    """The contents of a closure file, checked for shape (not yet against a model).

    Attributes:
        path: the file, for errors.
        closures: one closure per ``closed_loop`` pair (``frame1`` the pair's first name).
        keys: the key of each closure in the file (``closed_loop[k]``), for errors.
        actuated: ``name_mot``, or ``None`` if the file has none.
        joint_types: joint name -> its new type, from ``joint_name`` / ``joint_type``.
    """

    path: str
    closures: tuple[Closure, ...]
    keys: tuple[str, ...]
    actuated: tuple[str, ...] | None
    joint_types: dict[str, str] = field(default_factory=dict)

    def apply(self, model: pin.Model) -> pin.Model:
        """``model`` with the joints of ``joint_types`` retyped (``model`` itself if none).

        Raises:
            InvalidFile: a ``joint_name`` that is not a joint of the model (with the closest
                names), or a retyped joint that is not a one-dof joint.
        """
        if not self.joint_types:
            return model
        names = list(model.names)[1:]
        for k, joint in enumerate(self.joint_types):
            if not model.existJointName(joint):
                raise InvalidFile(self.path, f'joint_name[{k}]: "{bounded(joint)}" is not a '
                                  "joint of the model" + closest(joint, names, "joint"))
            jm = model.joints[model.getJointId(joint)]
            if jm.nv != 1:
                raise InvalidFile(self.path, f'joint_name[{k}]: joint "{bounded(joint)}" has '
                                  f"nv={jm.nv}; only a one-dof joint can be retyped")
        return _retype(model, self.joint_types)


def _retype(model: pin.Model, joint_types: dict[str, str]) -> pin.Model:
    """A copy of ``model`` with joints retyped (SPHERICAL, UJOINT_AB) and locked (FIXED)."""
    new = pin.Model()
    new.name = model.name
    new.gravity = model.gravity
    last = {0: 0}  # old joint id -> new joint id that carries its body
    for j in range(1, model.njoints):
        name, kind = model.names[j], joint_types.get(model.names[j])
        parent, placement = last[model.parents[j]], model.jointPlacements[j]
        ujoint = _UJOINT.match(kind) if kind else None
        if ujoint:
            first = new.addJoint(parent, _REVOLUTE[ujoint["a"]](), placement,
                                 f"{name}_{ujoint['a']}")
            jid = new.addJoint(first, _REVOLUTE[ujoint["b"]](), pin.SE3.Identity(),
                               f"{name}_{ujoint['b']}")
            for axis, joint in ((ujoint["a"], first), (ujoint["b"], jid)):
                new.addFrame(pin.Frame(f"{name}_{axis}", joint, pin.SE3.Identity(),
                                       pin.FrameType.JOINT), False)
        else:
            jm = pin.JointModelSpherical() if kind == "SPHERICAL" else model.joints[j]
            jid = new.addJoint(parent, jm, placement, name)
        new.appendBodyToJoint(jid, model.inertias[j], pin.SE3.Identity())
        last[j] = jid
    for frame in list(model.frames)[1:]:  # the universe frame exists already
        ftype = frame.type
        if ftype == pin.FrameType.JOINT and _UJOINT.match(joint_types.get(frame.name, "")):
            ftype = pin.FrameType.OP_FRAME  # the joint's name stays, at its second axis
        new.addFrame(pin.Frame(frame.name, last[frame.parentJoint], frame.placement, ftype,
                               frame.inertia), False)
    fixed = [new.getJointId(n) for n, kind in joint_types.items() if kind == "FIXED"]
    if fixed:
        new = pin.buildReducedModel(new, fixed, pin.neutral(new))
    return new


class _TooLarge(yaml.MarkedYAMLError):
    """The document expands beyond the limits (nodes counted with their aliases, or depth)."""


class _BoundedLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that counts the nodes as it composes them, aliases expanded.

    An alias counts as the whole node it refers to, so a document of nested aliases (a
    "billion laughs") is refused when its expanded size passes ``MAX_YAML_NODES``, after
    composing at most that many nodes; the nesting depth is bounded by ``MAX_YAML_DEPTH``
    before the (recursive) composer goes deeper.
    """

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        pkg = settings()
        self._max_nodes, self._max_depth = pkg.MAX_YAML_NODES, pkg.MAX_YAML_DEPTH
        self._nodes = self._depth = 0
        self._sizes: dict[int, int] = {}  # id(node) -> its expanded size

    def _count(self, n: int, mark: yaml.Mark | None) -> None:
        self._nodes += n
        if self._nodes > self._max_nodes:
            raise _TooLarge(problem=f"more than {self._max_nodes} values once its aliases are "
                            "expanded (noc.loaders.MAX_YAML_NODES); a closure file needs a "
                            "few per closure: write the values out, without nested aliases",
                            problem_mark=mark)

    def compose_node(self, parent: yaml.Node | None, index: object) -> yaml.Node:
        """Compose a node (see ``yaml.composer.Composer``), counting it and its aliases."""
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent):
            anchored = self.anchors.get(event.anchor)
            self._count(1 if anchored is None else self._sizes.get(id(anchored), 1),
                        event.start_mark)
            return super().compose_node(parent, index)
        self._depth += 1
        if self._depth > self._max_depth:
            raise _TooLarge(problem=f"nested more than {self._max_depth} levels deep "
                            "(noc.loaders.MAX_YAML_DEPTH); a closure file is a mapping of "
                            "lists of names", problem_mark=event.start_mark)
        before = self._nodes
        self._count(1, event.start_mark)
        node = super().compose_node(parent, index)
        self._sizes[id(node)] = self._nodes - before
        self._depth -= 1
        return node


def _load(path: str | os.PathLike) -> tuple[dict, str, dict[str, tuple[int, list[int]]]]:
    """The top-level mapping of a YAML file, read safely within the limits, and its lines.

    ``yaml.SafeLoader`` (no Python objects), the expanded node count and the depth bounded
    (:class:`_BoundedLoader`), the file at most ``MAX_YAML_BYTES``. The lines (1-based) are,
    for each top-level key, its own line and the line of each entry of its list.
    """
    pkg = settings()
    limit, limit_name = min((pkg.MAX_YAML_BYTES, "MAX_YAML_BYTES"),
                            (pkg.MAX_FILE_BYTES, "MAX_FILE_BYTES"))
    text, name = read_text(path, "closure file (YAML)", limit, limit_name)
    try:
        loader = _BoundedLoader(text)
        try:
            node = loader.get_single_node()
            data = None if node is None else loader.construct_document(node)
        finally:
            loader.dispose()
    except _TooLarge as exc:
        mark = exc.problem_mark
        raise InvalidFile(name, f"refused: {exc.problem}", None if mark is None else mark.line + 1,
                          None if mark is None else mark.column + 1) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark
        raise InvalidFile(name, f"malformed YAML: {exc.problem}",
                          None if mark is None else mark.line + 1,
                          None if mark is None else mark.column + 1) from None
    except yaml.YAMLError as exc:
        raise InvalidFile(name, f"malformed YAML: {exc}") from None
    if not isinstance(data, dict):
        raise InvalidFile(name, "a closure file must be a mapping with the keys closed_loop, "
                          f"type and name_mot; got {type(data).__name__}")
    lines: dict[str, tuple[int, list[int]]] = {}
    for key, value in node.value:
        if isinstance(key, yaml.ScalarNode):
            items = value.value if isinstance(value, yaml.SequenceNode) else []
            lines[key.value] = (key.start_mark.line + 1,
                                [item.start_mark.line + 1 for item in items])
    return data, name, lines


def _names(data: dict, key: str, name: str) -> list[str]:
    """``data[key]`` as a list of strings, else :class:`InvalidFile` naming the key."""
    value = data[key]
    if not isinstance(value, list):
        raise InvalidFile(name, f"{key}: must be a list; got {type(value).__name__}")
    for k, item in enumerate(value):
        if not isinstance(item, str) or not item:
            raise InvalidFile(name, f"{key}[{k}]: {shown(item)} is not a name (a non-empty string)")
    return value


def read_closure_file(path: str | os.PathLike) -> ClosureFile:
    """Read an example-parallel-robots closure file (``robot.yaml``).

    Args:
        path: the YAML file.

    Returns:
        its closures, actuated joints and joint types (:class:`ClosureFile`).

    Raises:
        InvalidFile: naming the file and the key: a missing, unreadable or too large file,
            malformed YAML (with line and column), not a mapping, a missing ``closed_loop`` or
            ``type``, an unknown key, a pair that is not two frame names, a pair of one
            frame twice, ``closed_loop`` and ``type`` (or ``joint_name`` and ``joint_type``)
            of different lengths, an unknown closure or joint type, an ``axis``, ``axis2`` or
            ``length`` entry missing for a closure that needs it, given to one that takes
            none, or malformed (with the closure and the line), a name that is not a
            string, more than ``MAX_CLOSURES`` pairs, or a file beyond the YAML limits
            (``MAX_YAML_BYTES``, ``MAX_YAML_DEPTH``, ``MAX_YAML_NODES`` with its aliases
            expanded).
    """
    data, name, lines = _load(path)
    unknown = sorted(map(str, set(data) - _KNOWN_KEYS))
    if unknown:
        raise InvalidFile(name, f"unknown key {unknown[0]}; the keys of the format are "
                          f"{', '.join(sorted(_KNOWN_KEYS))}")
    for key in ("closed_loop", "type"):
        if key not in data:
            raise InvalidFile(name, f"missing key {key}: a closure file needs closed_loop "
                              "(the frame pairs) and type (3d, 6d or a closure kind for each)")
    pairs = data["closed_loop"]
    if not isinstance(pairs, list):
        raise InvalidFile(name, f"closed_loop: must be a list of frame pairs; got "
                          f"{type(pairs).__name__}")
    if len(pairs) > settings().MAX_CLOSURES:
        raise InvalidFile(name, f"too many closures: closed_loop has {len(pairs)} pairs; at "
                          f"most {settings().MAX_CLOSURES} are accepted "
                          "(noc.loaders.MAX_CLOSURES)")
    types = _names(data, "type", name)
    type_lines = lines.get("type", (None, []))[1]
    if len(types) != len(pairs):
        raise InvalidFile(name, f"closed_loop has {len(pairs)} pairs but type has "
                          f"{len(types)} entries; give one type per pair")
    kinds = [closure_kind(t, k, name, type_lines[k] if k < len(type_lines) else None)
             for k, t in enumerate(types)]
    pair_lines = lines.get("closed_loop", (None, []))[1]
    for k, pair in enumerate(pairs):
        line = pair_lines[k] if k < len(pair_lines) else None
        key = f"closed_loop[{k}]"
        if not (isinstance(pair, list) and len(pair) == 2):
            raise InvalidFile(name, f"{key}: must be a pair of frame names [A, B]; got "
                              f"{shown(pair)}", line)
        for side, frame in enumerate(pair):
            if not isinstance(frame, str) or not frame:
                raise InvalidFile(name, f"{key}[{side}]: {shown(frame)} is not a frame name",
                                  line)
        if pair[0] == pair[1]:
            raise InvalidFile(name, f'{key}: the pair joins frame "{bounded(pair[0])}" to itself',
                              line)
    closures, keys = [], []
    options = closure_options(data, lines, pairs, kinds, name)
    for k, (pair, kind, extra) in enumerate(zip(pairs, kinds, options, strict=True)):
        try:
            closures.append(Closure(pair[0], pair[1], kind, **extra))  # type: ignore[arg-type]
        except InvalidChain as exc:
            raise InvalidFile(name, f"closed_loop[{k}]: {exc}",
                              pair_lines[k] if k < len(pair_lines) else None) from None
        keys.append(f"closed_loop[{k}]")
    actuated = tuple(_names(data, "name_mot", name)) if "name_mot" in data else None
    joint_types: dict[str, str] = {}
    if ("joint_name" in data) != ("joint_type" in data):
        present, missing = (("joint_name", "joint_type") if "joint_name" in data
                            else ("joint_type", "joint_name"))
        raise InvalidFile(name, f"missing key {missing}: {present} needs {missing} (one type "
                          "per joint)")
    if "joint_name" in data:
        joints, types = _names(data, "joint_name", name), _names(data, "joint_type", name)
        if len(joints) != len(types):
            raise InvalidFile(name, f"joint_name has {len(joints)} entries but joint_type has "
                              f"{len(types)}; give one type per joint")
        for k, (joint, kind) in enumerate(zip(joints, types, strict=True)):
            if kind not in JOINT_TYPES:
                raise InvalidFile(name, f"joint_type[{k}]: unknown joint type {shown(kind)}; the "
                                  f"types are {', '.join(JOINT_TYPES)}")
            if joint in joint_types:
                raise InvalidFile(name, f'joint_name[{k}]: joint "{bounded(joint)}" is given twice')
            joint_types[joint] = kind
    return ClosureFile(name, tuple(closures), tuple(keys), actuated, joint_types)
