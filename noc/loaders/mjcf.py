"""MJCF (MuJoCo XML) files: the tree, its equality constraints as closures, its actuators.

Pinocchio 4.1 builds the model and the constraints (``pin.buildModelAndConstraintsFromMJCF``):
an ``<equality><connect/>`` becomes a point closure, a ``<weld/>`` a 6-D weld, each between
two (joint, placement) anchors. Here each anchor becomes a frame of the model: an existing
frame at that placement on that joint (a site, a body) if there is one, else a new frame
``mjcf_connect_<k>_<1|2>`` / ``mjcf_weld_<k>_<1|2>`` (k counts the constraints of each kind in
Pinocchio's order). MuJoCo's own semantics hold: a ``connect`` given by ``body1``, ``body2``
and ``anchor`` (in body1's frame), or a ``weld`` without ``relpose``, is met at the file's
zero pose, the anchor on body2 being where body1's anchor is at that pose; with
``site1``/``site2`` the two sites are joined. An ``<equality><joint joint1 joint2
polycoef>``, which Pinocchio ignores, is read here as a :class:`~noc.JointCoupling` in
MuJoCo's semantics: ``joint1 - qpos0_1 = poly(joint2 - qpos0_2)``, qpos0 the joints' ``ref``.
An equality with ``active="false"`` is refused (it is no closure). The actuated joints are
by default the ``joint`` of each element of ``<actuator>``, in the file's order. Gravity is
the file's ``<option gravity>`` (default 0 0 -9.81 m/s^2).

The file is screened before Pinocchio reads it: its size,
XML safety, nesting depth and counts of bodies, joints, velocity coordinates and closures within
the limits of :mod:`noc.loaders`, in one pass that does not recurse; numbers finite, masses and
inertias physical (mass >= 0; ``diaginertia`` or ``fullinertia`` positive semi-definite and
within the triangle inequality: the validation the URDF loader uses); and every name an
element refers to (``site1``/``site2``, ``body1``/``body2``, ``joint1``/``joint2`` of an
``<equality>``, an actuator's ``joint``, a tendon's, a sensor's, a class, an asset) defined in
the file, as MuJoCo requires: Pinocchio would join a missing site to the world. Also:

- Pinocchio 4.1's parser reads only the **first** body under ``<worldbody>`` and silently
  drops the others (a four-bar with its crank and rocker as two top-level bodies loads with
  2 joints of 3). A file with more than one top-level body is refused with the fix: nest them
  under one world-fixed root body (a ``<body>`` without joint, which changes nothing).
- Pinocchio 4.1's parser also drops the placement (``pos`` and orientation) of that first
  body: a raised or tilted root would move the robot or turn its gravity without a word. Such
  a body (without a free joint) is wrapped, in the copy Pinocchio reads, in a body
  ``noc_mjcf_root`` without placement, so that the model is placed as MuJoCo places it.
- A static body (no joint in it or above it) needs no ``<inertial>``, as in MuJoCo, also under
  ``<compiler inertiafromgeom="false">``, where Pinocchio's parser would refuse it (it is
  given a zero one in a copy that Pinocchio reads); a moving body there needs one.
- ``<include>`` is refused (inline the file): the screening could not see what it includes;
  so are ``<frame>``, ``<replicate>``, ``<attach>``, ``<composite>`` and ``<flexcomp>``, whose
  bodies Pinocchio 4.1's parser drops without a word (MuJoCo reads them).
- after Pinocchio, every named body must be in the model, and every body with joints must
  have given one joint (several joints in one body make a Pinocchio composite joint, which
  cannot be actuated; a ``UnknownName``-like error says so if one is).
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path
from xml.etree.ElementTree import Element

import numpy as np
import pinocchio as pin

from ..errors import InvalidChain, InvalidFile, bounded
from ..model.chain import ClosedChain, Completion
from ..model.closures import Closure, JointCoupling
from ._common import check_actuated, check_closures, make_chain, read_text
from ._mjcf_checks import screen_mjcf, text_for_pinocchio

__all__ = ["chain_from_mjcf", "read_mjcf"]

_ACTUATORS = ("motor", "position", "velocity", "general", "intvelocity", "damper", "cylinder",
              "muscle", "adhesion")


def _check_model(root: Element, model: pin.Model, name: str, lines: dict[Element, int]) -> None:
    """Every named body of the file is in the model, with one Pinocchio joint per moving body."""
    bodies = [b for wb in root.findall("worldbody") for b in wb.iter("body")]
    for body in bodies:
        body_name = body.get("name")
        if body_name and not model.existFrame(body_name, pin.FrameType.BODY):
            raise InvalidFile(name, f'Pinocchio dropped body "{bounded(body_name)}": it is not '
                              "in the model built from the file", lines.get(body))
    moving = sum(1 for b in bodies if b.find("joint") is not None or b.find("freejoint")
                 is not None)
    if model.njoints - 1 != moving:
        raise InvalidFile(name, f"Pinocchio built {model.njoints - 1} joints for {moving} "
                          "moving bodies; check the file's bodies and joints")
    for j in range(model.njoints):
        inertia = model.inertias[j]
        if not (math.isfinite(inertia.mass) and np.all(np.isfinite(inertia.inertia))
                and np.all(np.isfinite(inertia.lever))):
            raise InvalidFile(name, f'the model Pinocchio built has a non-finite inertia on '
                              f'joint "{bounded(model.names[j])}"')


def read_mjcf(path: str | os.PathLike
              ) -> tuple[pin.Model, tuple[Closure | JointCoupling, ...], Element]:
    """Read an MJCF file safely: the model (with a frame per constraint anchor), the closures.

    Args:
        path: the ``.xml`` file.

    Returns:
        the model (open tree; anchor frames added), its closures (connect: ``"point"``,
        weld: ``"frame"``; then each ``<equality><joint>`` as a
        :class:`~noc.JointCoupling`), and the file's parsed root element ``<mujoco>``.

    Raises:
        InvalidFile: a missing, unreadable or too large file, malformed XML, forbidden XML
            constructs, a root other than ``<mujoco>``, a file beyond the limits of
            :mod:`noc.loaders` (depth, elements, bodies, joints, velocity coordinates,
            closures), ``<include>``, more than one top-level body, a non-finite number, a
            negative mass, an inertia that is not positive semi-definite or violates the
            triangle inequality, a reference to a name that the file does not define (with
            the closest names), a moving body without ``<inertial>`` under
            ``inertiafromgeom="false"``, a file Pinocchio cannot read (or drops bodies of), a
            constraint with an offset or joining two frames of one body.
    """
    model, closures, root, _ = _read(path)
    return model, closures, root


def _read(path: str | os.PathLike
          ) -> tuple[pin.Model, tuple[Closure | JointCoupling, ...], Element, dict[Element, int]]:
    """:func:`read_mjcf`, with the parsed root element and the line of each element."""
    text, name = read_text(path, "MJCF file")
    screened = screen_mjcf(text, name)
    root, lines = screened.root, screened.lines
    patched = text_for_pinocchio(text, screened, name)
    try:
        if patched is None:
            model, points, welds = pin.buildModelAndConstraintsFromMJCF(os.fspath(path))
        else:  # static bodies given a zero <inertial>, in a copy: the file is not changed
            with tempfile.TemporaryDirectory(prefix="noc-mjcf-") as folder:
                copy = Path(folder) / "model.xml"
                copy.write_bytes(patched)
                model, points, welds = pin.buildModelAndConstraintsFromMJCF(str(copy))
    except (RuntimeError, ValueError) as exc:
        raise InvalidFile(name, "Pinocchio cannot build a model from it: "
                          f"{_pinocchio_message(exc)}") from None
    except MemoryError:
        raise InvalidFile(name, "Pinocchio ran out of memory building the model") from None
    _check_model(root, model, name, lines)
    closures, keys = [], []
    for kind, tag, constraints in (("point", "connect", points), ("frame", "weld", welds)):
        elements = [e for block in root.findall("equality") for e in block if e.tag == tag]
        for k, cm in enumerate(constraints):
            sites = ((elements[k].get("site1"), elements[k].get("site2"))
                     if len(elements) == len(constraints) else (None, None))
            key = f"<equality> {tag} {k}"
            if np.abs(np.asarray(cm.desired_constraint_offset)).max(initial=0.0) > 0.0:
                raise InvalidFile(name, f"{key}: a constraint with an offset is not supported")
            if cm.joint1_id == cm.joint2_id:
                raise InvalidFile(name, f'{key}: both anchors are on the body of joint '
                                  f'"{bounded(model.names[cm.joint1_id])}", so it closes no loop')
            frames = [_anchor_frame(model, joint, placement, f"mjcf_{tag}_{k}_{side}",
                                    sites[side - 1])
                      for side, (joint, placement) in enumerate(
                          ((cm.joint1_id, cm.joint1_placement),
                           (cm.joint2_id, cm.joint2_placement)), start=1)]
            closures.append(Closure(frames[0], frames[1], kind))  # type: ignore[arg-type]
            keys.append(key)
    check_closures(model, closures, name, keys)
    return model, tuple(closures) + _couplings(model, root, name, lines), root, lines


def _couplings(model: pin.Model, root: Element, name: str,
               lines: dict[Element, int]) -> tuple[JointCoupling, ...]:
    """The ``<equality><joint>`` couplings, in MuJoCo's semantics (Pinocchio ignores them).

    ``joint1 - qpos0_1 = sum_k polycoef[k] (joint2 - qpos0_2)^k`` (default polycoef
    ``0 1 0 0 0``; without joint2, joint1 is held at ``qpos0_1 + polycoef[0]``); qpos0 is the
    joints' ``ref`` (Pinocchio's ``qpos0`` reference configuration).

    Raises:
        InvalidFile: a coupled joint that is not a one-dof joint of the model, or the same
            joint twice.
    """
    refs = {e.key(): np.array(e.data(), dtype=float) for e in model.referenceConfigurations}
    q0 = refs.get("qpos0", pin.neutral(model))
    found = []
    elements = [e for block in root.findall("equality") for e in block if e.tag == "joint"]
    for k, elem in enumerate(elements):
        where = f"<equality> joint {k}"
        names = [elem.get("joint1"), elem.get("joint2")]
        offsets = [0.0, 0.0]
        for side, joint in enumerate(names):
            if joint is None:
                continue
            jm = (model.joints[model.getJointId(joint)] if model.existJointName(joint)
                  else None)
            if jm is None or jm.nq != 1 or jm.nv != 1:
                raise InvalidFile(name, f'{where}: joint{side + 1} "{bounded(joint)}" is not a '
                                  "one-dof joint of the model (a hinge or a slide)",
                                  lines.get(elem))
            offsets[side] = float(q0[jm.idx_q])
        coef = [float(x) for x in elem.get("polycoef", "0 1 0 0 0").split()] or [0.0]
        try:
            found.append(JointCoupling(names[0], names[1], tuple(coef), *offsets))
        except InvalidChain as exc:
            raise InvalidFile(name, f"{where}: {exc}", lines.get(elem)) from None
    return tuple(found)


def _pinocchio_message(exc: BaseException) -> str:
    """The message of a Pinocchio error without its C++ location (the last lines)."""
    text = str(exc)
    return text.split("message:", 1)[1].strip() if "message:" in text else text


def _anchor_frame(model: pin.Model, joint: int, placement: pin.SE3, new_name: str,
                  named: str | None = None) -> str:
    """The name of a frame on ``joint`` at ``placement``: an existing one, else a new one.

    ``named`` (the site the file's constraint names, if any) is preferred when it is such a
    frame; otherwise a site there, then a body there.
    """
    if named is not None and model.existFrame(named):
        frame = model.frames[model.getFrameId(named)]
        if frame.parentJoint == joint and frame.placement.isApprox(placement, 1e-12):
            return named
    for ftype in (pin.FrameType.OP_FRAME, pin.FrameType.BODY):  # a site first, then a body
        for frame in model.frames:
            if (frame.parentJoint == joint and frame.type == ftype
                    and frame.placement.isApprox(placement, 1e-12)):
                return frame.name
    model.addFrame(pin.Frame(new_name, joint, placement, pin.FrameType.OP_FRAME), False)
    return new_name


def _gravity(root: Element) -> tuple[float, float, float]:
    """``<option gravity>`` [m/s^2], default (0, 0, -9.81)."""
    option = root.find("option")
    raw = None if option is None else option.get("gravity")
    if raw is None:
        return (0.0, 0.0, -9.81)
    values = [float(v) for v in raw.split()]
    return (values[0], values[1], values[2]) if len(values) == 3 else (math.nan,) * 3


def actuated_joints(root: Element, name: str, lines: dict[Element, int]) -> list[str]:
    """The ``joint`` of each ``<actuator>`` element, in the file's order.

    Raises:
        InvalidFile: no actuator, or one that drives a tendon, site or body (not a joint).
    """
    found = []
    for block in root.findall("actuator"):
        for k, act in enumerate(block):
            if act.tag not in _ACTUATORS and act.tag != "plugin":
                continue
            joint = act.get("joint") or act.get("jointinparent")
            if joint is None:
                raise InvalidFile(name, f"<actuator> {act.tag} {act.get('name') or k}: drives no "
                                  "joint (a tendon, site or body transmission); give the "
                                  "actuated joints (actuated=[...])", lines.get(act))
            if joint not in found:
                found.append(joint)
    if not found:
        raise InvalidFile(name, "no <actuator> element drives a joint; give the actuated "
                          "joints (actuated=[...])")
    return found


def chain_from_mjcf(path: str | os.PathLike, actuated: Sequence[str] | None = None, *,
                    completion: Completion | None = None,
                    q_reference: np.ndarray | None = None,
                    gravity: Sequence[float] | None = None) -> ClosedChain:
    """The closed chain of an MJCF file: its tree, equality constraints and actuators.

    Without ``q_reference`` the reference pose, which picks the default assembly mode, is the
    file's own, as MuJoCo's: the ``qpos`` of its first ``<key>`` (in ``<keyframe>``), else
    ``qpos0`` (the joints' ``ref``) if it is not the zero pose, else the zero pose; if it does
    not close the loops, the closed pose closest to it with every joint free
    (:func:`noc.model.reference.closest_closed_pose`; no pose closes them: an
    :class:`~noc.errors.InvalidFile` naming the closures left open).

    Args:
        path: the MJCF ``.xml`` file.
        actuated: names of the actuated joints; default the joints of ``<actuator>``.
        completion, q_reference: as :class:`~noc.chain.ClosedChain`.
        gravity: gravity in the base frame [m/s^2]; default the file's ``<option gravity>``.

    Raises:
        InvalidFile: as :func:`read_mjcf`; no actuator to take the actuated joints from, an
            actuator's joint that is not a one-dof joint of the model (with the closest joint
            names); a chain of more than ``MAX_CHAIN_NV`` velocity coordinates.
        InvalidChain, UnknownName: as :class:`~noc.chain.ClosedChain`.
    """
    model, closures, root, lines = _read(path)
    name = str(path)
    if actuated is None:
        actuated = actuated_joints(root, name, lines)
        check_actuated(model, actuated, name, "<actuator> joint")
    elif isinstance(actuated, str):
        raise InvalidChain("actuated must be a list of joint names, not one string")
    g = _gravity(root) if gravity is None else gravity
    q_file = None if q_reference is not None else _file_pose(model, root, name, lines)
    return make_chain(model, closures, actuated, name, completion=completion,
                      q_reference=q_reference, q_file=q_file, gravity=g)


def _file_pose(model: pin.Model, root: Element, name: str,
               lines: dict[Element, int]) -> np.ndarray | None:
    """The first keyframe's qpos, else a non-zero qpos0, else None (the zero pose).

    A named key is read as Pinocchio's parser converts it (``model.referenceConfigurations``);
    an unnamed one, which the parser drops, directly when every joint has nq = nv.

    Raises:
        InvalidFile: the first key's qpos has not nq finite numbers.
    """
    refs = {e.key(): np.array(e.data(), dtype=float) for e in model.referenceConfigurations}
    for block in root.findall("keyframe"):
        for key in block.findall("key"):
            if key.get("qpos") is None:
                continue
            label = key.get("name")
            if label and label in refs:
                q = refs[label]
            else:
                try:
                    q = np.array([float(x) for x in key.get("qpos", "").split()])
                except ValueError:
                    q = np.zeros(0)
            if model.nq != model.nv and not (label and label in refs):
                return refs.get("qpos0")
            if q.shape != (model.nq,) or not np.all(np.isfinite(q)):
                raise InvalidFile(name, f"<key> {bounded(label or '')}: qpos must have "
                                  f"{model.nq} finite numbers (nq)", lines.get(key))
            return q
    q0 = refs.get("qpos0")
    if q0 is None or np.array_equal(q0, pin.neutral(model)):
        return None
    return q0
