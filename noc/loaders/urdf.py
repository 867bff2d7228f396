"""URDF files: safe reading, physical checks, and the closed chain of a URDF.

URDF has no loops, so a closed chain is written as a tree plus its closures: a closure file
(the example-parallel-robots YAML, :mod:`noc.loaders.closure_file`), or frame pairs that follow
a naming convention (ours ``loop_<id>_<kind>_{1,2}``, onshape-to-robot's
``closing_<name>_{1,2}``; :mod:`noc.loaders.conventions`). :func:`chain_from_urdf` reads the
file safely and returns the :class:`~noc.chain.ClosedChain`.

Safety: the XML is screened with ``defusedxml`` before Pinocchio parses it: no document type
declarations with entities (so no entity expansion bombs), no external entities, and nothing is
fetched from the network. A malformed file raises :class:`~noc.errors.InvalidFile` naming the
file, the line and the column.

Physical checks: every ``<inertial>`` must have a finite mass >= 0 [kg] (zero is a massless
link), finite inertia entries [kg m^2] forming a symmetric positive semi-definite matrix whose
principal moments satisfy the triangle inequality (each at most the sum of the other two, up to
:data:`INERTIA_RTOL` of the trace), and a finite origin. After Pinocchio has built the model,
its masses are compared with the file's, link by link (summed over the links that Pinocchio
merges onto one joint through fixed joints), so that a link or inertial the URDF parser dropped
is an error rather than a silently lighter robot.

Size limits (in :mod:`noc.loaders`): a file of more than ``MAX_FILE_BYTES``, ``MAX_ELEMENTS``
XML elements, ``MAX_JOINTS`` joints or ``MAX_BODIES`` links, or nested deeper than
``MAX_DEPTH`` (elements, or links from the root), is refused before Pinocchio parses it, in a
streaming pass that stops at the first element beyond a limit; every name a joint refers to
(parent and child links, mimic joints, transmissions) must be defined in the file; a
chain of more than ``MAX_CHAIN_NV`` velocity coordinates is refused before its ``pin.Data`` is
made (Pinocchio's ``Data`` holds third-order derivative tensors: about 64 nv^3 bytes, 0.5 GB at
nv = 200, 64 GB at nv = 1000). A ``MemoryError`` of Pinocchio is an
:class:`~noc.errors.InvalidFile` too.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Sequence
from pathlib import Path
from xml.etree.ElementTree import Element

import numpy as np
import pinocchio as pin

from ..errors import InvalidChain, InvalidFile, bounded, shown
from ..model.chain import ClosedChain, Completion
from ..model.closures import Closure
from ._common import check_actuated, check_closures, make_chain, settings
from ._inertia import INERTIA_RTOL, check_inertia, check_mass, full_inertia
from ._references import check_urdf_tree
from ._screen import screen
from .closure_file import read_closure_file
from .conventions import OnshapeKind, detect_closures

__all__ = ["INERTIA_RTOL", "chain_from_urdf", "read_urdf"]

_INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
# a number as URDF parsers read it (no underscores, no padding); nan and inf are read to be
# refused with their own message
_NUMBER = re.compile(r"[+-]?((\d+\.?\d*|\.\d+)([eE][+-]?\d+)?|nan|inf|infinity)",
                     re.IGNORECASE)


def _parse_number(raw: str) -> float:
    """A decimal number of a URDF attribute, [unit of the attribute].

    Raises:
        ValueError: not a plain decimal number (or nan or inf).
    """
    if _NUMBER.fullmatch(raw) is None:
        raise ValueError(raw)
    return float(raw)


def _number(elem: Element, key: str, what: str, name: str, lines: dict[Element, int]) -> float:
    """The attribute ``key`` of ``elem`` as a finite float, else :class:`InvalidFile`."""
    raw = elem.get(key)
    line = lines.get(elem)
    if raw is None:
        raise InvalidFile(name, f"{what}: <{elem.tag}> has no {key} attribute", line)
    try:
        value = _parse_number(raw)
    except ValueError:
        raise InvalidFile(name, f"{what}: {key}={shown(raw)} is not a number", line) from None
    if not math.isfinite(value):
        raise InvalidFile(name, f"{what}: {key}={shown(raw)} is not finite; give a finite number",
                          line)
    return value


def _check_inertial(link: Element, name: str, lines: dict[Element, int]) -> float:
    """Validate the ``<inertial>`` of a link; return its mass [kg] (0 without inertial).

    Raises:
        InvalidFile: a missing, non-finite or negative mass, a missing or non-finite inertia
            entry or origin, or an inertia matrix that is not positive semi-definite or whose
            principal moments violate the triangle inequality.
    """
    inertial = link.find("inertial")
    if inertial is None:
        return 0.0
    what = f'link "{bounded(link.get("name"))}"'
    mass_elem = inertial.find("mass")
    if mass_elem is None:
        raise InvalidFile(name, f"{what}: <inertial> has no <mass>; give <mass value=...> [kg]",
                          lines.get(inertial))
    mass = check_mass(_number(mass_elem, "value", what + " mass", name, lines), name, what,
                      lines.get(mass_elem))
    origin = inertial.find("origin")
    if origin is not None:
        for key in ("xyz", "rpy"):
            raw = origin.get(key)
            if raw is None:
                continue
            try:
                values = [_parse_number(v) for v in raw.split()]
            except ValueError:
                values = []
            if len(values) != 3 or not all(math.isfinite(v) for v in values):
                raise InvalidFile(name, f"{what}: inertial origin {key}={shown(raw)} must be three "
                                  "finite numbers", lines.get(origin))
    inertia = inertial.find("inertia")
    if inertia is None:
        raise InvalidFile(name, f"{what}: <inertial> has no <inertia>; give ixx, ixy, ixz, iyy, "
                          "iyz, izz [kg m^2]", lines.get(inertial))
    ixx, ixy, ixz, iyy, iyz, izz = (_number(inertia, k, what + " inertia", name, lines)
                                    for k in _INERTIA_KEYS)
    check_inertia(full_inertia(ixx, iyy, izz, ixy, ixz, iyz), name, what, lines.get(inertia))
    return mass


def _check_masses(masses: list[tuple[Element, float]], model: pin.Model, name: str,
                  lines: dict[Element, int]) -> None:
    """Check that Pinocchio's model has the links and masses of the file.

    Each link's mass must appear on the joint that carries its body frame, summed over the
    links that Pinocchio merges through fixed joints, and the total mass must be the file's.

    Args:
        masses: each ``<link>`` of the file with its mass [kg] (from :func:`_check_inertial`).
        model: the model Pinocchio built from the file.
        name: the file's name, for the errors.
        lines: the line of each element.

    Raises:
        InvalidFile: a link with mass has no body frame, a joint's mass differs from the sum of
            its links' masses, or an inertia of the model is not finite.
    """
    expected = np.zeros(model.njoints)
    links = {}
    for link, mass in masses:
        link_name = link.get("name", "")
        links[link_name] = link
        if mass == 0.0:
            continue
        if not model.existFrame(link_name, pin.FrameType.BODY):
            raise InvalidFile(name, f'Pinocchio dropped link "{bounded(link_name)}" (mass '
                              f"{mass:g} kg): it is not in the model built from the file; "
                              "check that it is connected to the tree by a joint", lines.get(link))
        expected[model.frames[model.getFrameId(link_name, pin.FrameType.BODY)].parentJoint] \
            += mass
    total = float(expected.sum())
    for j in range(model.njoints):
        inertia = model.inertias[j]
        got = float(inertia.mass)
        if not (math.isfinite(got) and np.all(np.isfinite(inertia.lever))
                and np.all(np.isfinite(inertia.inertia))):
            raise InvalidFile(name, f'the model Pinocchio built has a non-finite inertia on '
                              f'joint "{bounded(model.names[j])}"')
        if not math.isclose(got, expected[j], rel_tol=1e-9, abs_tol=1e-12 * total):
            carried = [f.name for f in model.frames
                       if f.type == pin.FrameType.BODY and f.parentJoint == j
                       and f.name in links]
            raise InvalidFile(
                name, "Pinocchio dropped or changed an inertial: joint "
                f'"{bounded(model.names[j])}" carries {got:g} kg, but its links '
                f"{[bounded(c) for c in carried]} have {expected[j]:g} kg in the file; check "
                "their <inertial> elements",
                lines.get(links[carried[0]]) if carried else None)
    got_total = float(sum(model.inertias[j].mass for j in range(model.njoints)))
    if not math.isclose(got_total, total, rel_tol=1e-9, abs_tol=1e-12):
        raise InvalidFile(name, f"the model Pinocchio built has a total mass of {got_total:g} "
                          f"kg, the file {total:g} kg")


def _read(source: str | os.PathLike) -> tuple[pin.Model, str, str]:
    """Read and check a URDF: (model, text, the name used in errors)."""
    max_bytes = settings().MAX_FILE_BYTES
    if isinstance(source, str) and source.lstrip().startswith("<"):
        text, name = source, "<string>"
        if len(text) > max_bytes:
            raise InvalidFile(name, f"too large: {len(text)} characters; at most "
                              f"{max_bytes} are accepted (noc.loaders.MAX_FILE_BYTES)")
    else:
        path = Path(source)
        name = str(path)
        try:
            size = path.stat().st_size
            if size > max_bytes:
                raise InvalidFile(name, f"too large: {size} bytes; at most {max_bytes} "
                                  "are accepted (noc.loaders.MAX_FILE_BYTES)")
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise InvalidFile(name, "no such file") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise InvalidFile(name, f"cannot be read ({exc})") from None
    pkg = settings()
    screened = screen(text, name, "robot", "a URDF",
                      {"link": (pkg.MAX_BODIES, "MAX_BODIES", "links"),
                       "joint": (pkg.MAX_JOINTS, "MAX_JOINTS", "joints", 2)})
    root, lines = screened.root, screened.lines
    check_urdf_tree(root, name, lines)
    # before Pinocchio, whose URDF parser drops a bad inertial with a message on stderr only
    masses = [(link, _check_inertial(link, name, lines)) for link in root.findall("link")]
    try:
        model = pin.buildModelFromXML(text)
    except (RuntimeError, ValueError) as exc:
        raise InvalidFile(name, f"Pinocchio cannot build a model from it: {exc}") from None
    except MemoryError:
        raise InvalidFile(name, "Pinocchio ran out of memory building the model; the model "
                          "is too large for this machine") from None
    _check_masses(masses, model, name, lines)
    return model, text, name


def read_urdf(source: str | os.PathLike) -> tuple[pin.Model, str]:
    """Read a URDF file (or URDF text) safely into a Pinocchio model.

    Args:
        source: a path to a ``.urdf`` file, or the URDF text itself (starting with ``<``).

    Returns:
        the model (open tree) and the URDF text.

    Raises:
        InvalidFile: missing or unreadable file, malformed XML (with line and column),
            forbidden XML constructs, a file beyond the limits of :mod:`noc.loaders`
            (``MAX_FILE_BYTES``, ``MAX_ELEMENTS``, ``MAX_DEPTH``, ``MAX_BODIES`` links,
            ``MAX_JOINTS`` joints), a joint's parent or child link, a mimic or transmission
            joint that the file does not define (with the closest names), links that do not
            form one tree, a non-physical ``<inertial>`` (a mass that is
            negative or not finite, inertia entries that are not finite, an inertia that is not
            positive semi-definite or violates the triangle inequality; naming the link and
            the line), a file Pinocchio cannot build a model from (or runs out of memory on),
            or a model whose masses differ from the file's (a link or inertial dropped).
    """
    model, text, _ = _read(source)
    return model, text


def chain_from_urdf(source: str | os.PathLike, actuated: Sequence[str] | None = None, *,
                    closures: str | os.PathLike | Sequence[Closure] | None = None,
                    onshape_kind: OnshapeKind = "point",
                    completion: Completion | None = None,
                    q_reference: np.ndarray | None = None,
                    gravity: Sequence[float] = (0.0, 0.0, -9.81)) -> ClosedChain:
    """The closed chain of a URDF and its closures.

    The closures come from, in this order:

    - ``closures`` as the path of a closure file in the example-parallel-robots YAML format
      (:func:`~noc.loaders.closure_file.read_closure_file`): its ``closed_loop`` frame pairs
      and ``type``; its ``joint_name`` / ``joint_type`` retype joints (spherical, universal,
      fixed); and the actuated joints default to its ``name_mot``;
    - ``closures`` as a sequence of :class:`~noc.closures.Closure`;
    - else the frame names (:func:`~noc.loaders.conventions.detect_closures`): our
      ``loop_<id>_<kind>_{1,2}`` and onshape-to-robot's ``closing_<name>_{1,2}`` (point
      closures, or welds with ``onshape_kind="frame"``).

    Without ``q_reference`` the reference pose is the file's zero pose (``pin.neutral``) if it
    closes the loops, else the closed pose closest to it with every joint free, motors
    included (:func:`noc.model.reference.closest_closed_pose`: damped least squares from the
    zero pose and seeded perturbations of it); if none closes them, an
    :class:`~noc.errors.InvalidFile` names each closure left open and its residual.

    Args:
        source: a URDF file or URDF text (see :func:`read_urdf`).
        actuated: names of the actuated joints, in the order of ``qa`` and ``tau_a``; default
            the closure file's ``name_mot`` (required without a closure file).
        closures: a closure file, a sequence of closures, or ``None`` (frame names).
        onshape_kind: the kind of the ``closing_`` pairs: ``"point"`` (a ball or a hinge
            closure, the default) or ``"frame"`` (a fastened closure).
        completion, q_reference: as :class:`~noc.chain.ClosedChain`.
        gravity: gravity in the base frame [m/s^2].

    Raises:
        InvalidFile: as :func:`read_urdf` and
            :func:`~noc.loaders.closure_file.read_closure_file`; a closure file whose frames
            are not in the model (naming the key, with the closest frame names) or join two
            frames of one body, whose ``name_mot`` or ``joint_name`` are not joints of it;
            closures (from the frame names or given) joining two frames of one body, or
            (given) naming a frame that is not in the model; more than ``MAX_CLOSURES``
            closures; a model of more than ``MAX_CHAIN_NV`` velocity coordinates, or Pinocchio
            running out of memory on the chain's data; closures that no pose closes (naming
            each closure left open and its residual [m, rad]).
        InvalidChain: no actuated joints given and no closure file to take them from (a
            URDF without closures is told first that none was found, where closures are
            looked for and how to give them); a frame-name pair that is incomplete or has two
            kinds.
        InvalidChain, UnknownName: as :class:`~noc.chain.ClosedChain`.
    """
    model, _, name = _read(source)
    if closures is None:
        found = detect_closures(model, onshape_kind)
    elif isinstance(closures, (str, os.PathLike)):
        description = read_closure_file(closures)
        model = description.apply(model)
        check_closures(model, description.closures, description.path, description.keys)
        if actuated is None:
            if description.actuated is None:
                raise InvalidFile(description.path, "missing key name_mot: give the actuated "
                                  "joints there, or as actuated=[...]")
            check_actuated(model, description.actuated, description.path, "name_mot")
            actuated = description.actuated
        found = description.closures
    else:
        found = tuple(closures)
    if closures is None or not isinstance(closures, (str, os.PathLike)):
        check_closures(model, found, name, [f"closure {c.frame1} / {c.frame2}" for c in found])
    limit = settings().MAX_CLOSURES
    if len(found) > limit:
        raise InvalidFile(name, f"too many closures: {len(found)}; at most {limit} are "
                          "accepted (noc.loaders.MAX_CLOSURES)")
    none_found = closures is None and not found
    if actuated is None:
        raise InvalidChain(f"{name}: " + (f"{NO_CLOSURE}; and give the actuated joints "
                                          if none_found else "give the actuated joints ")
                           + "(actuated=[...], or --actuated on the command line); only a "
                           "closure file (closures=robot.yaml) gives them by default, as its "
                           "name_mot")
    try:
        return make_chain(model, found, actuated, name, completion=completion,
                          q_reference=q_reference, gravity=gravity)
    except InvalidChain as exc:
        if none_found and exc.args and isinstance(exc.args[0], str):
            exc.args = (f"{name}: {NO_CLOSURE}; {exc.args[0]}", *exc.args[1:])
        raise


#: What a URDF without closures is told (before any count of degrees of freedom).
NO_CLOSURE = ("no closure found: a URDF is a tree, and none of its frames is a closure pair "
              "(loop_<id>_point_1/_2 or loop_<id>_frame_1/_2, or onshape-to-robot's "
              "closing_<name>_1/_2); give the closures as a closure file (closures=robot.yaml, "
              "or --closures robot.yaml on the command line, with closed_loop, type and "
              "name_mot), as a list of noc.Closure, or name frame pairs by a convention. "
              "Without closures the chain is the open tree")
