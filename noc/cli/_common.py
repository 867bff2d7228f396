"""What every ``noc`` command shares (private): the robot options, ``--q-guess``, the errors.

One owner for each rule of the command line, so that the commands cannot drift apart:

- the robot is ``--urdf FILE [--closures FILE.yaml]`` or ``--mjcf FILE`` (:func:`load_robot`),
  through the public loaders :func:`noc.chain_from_urdf` and :func:`noc.chain_from_mjcf`;
- ``--q-guess v1,v2,...`` is a full configuration, nq values in the order of
  :func:`configuration_names` (what ``noc info`` prints), passed to the API's ``q_guess``;
- outputs follow :mod:`noc.cli.output`, signals :mod:`noc.cli.signals`, progress and memory
  :mod:`noc.cli.resources`;
- every error is a :class:`UsageError` (or another :class:`noc.NocError`): one line on
  stderr, exit status 2; a failed check is :class:`CheckFailed`, exit status 1.
"""

from __future__ import annotations

import argparse
import math
import re
import sys
import warnings
from collections.abc import Sequence

import numpy as np
import pinocchio as pin

import noc

from .output import short

__all__ = ["CheckFailed", "Parser", "UsageError", "add_robot", "configuration_names",
           "inputs", "joint_unit", "load_robot", "parse_q_guess", "rank", "warn"]

_NUMBER = re.compile(r"[+-]?((\d+\.?\d*|\.\d+)([eE][+-]?\d+)?)")

#: Names of the coordinates of the multi-coordinate joints of Pinocchio, by ``shortname()``.
_COORDINATES = {
    "JointModelFreeFlyer": ("x", "y", "z", "qx", "qy", "qz", "qw"),
    "JointModelSpherical": ("qx", "qy", "qz", "qw"),
    "JointModelPlanar": ("x", "y", "cos", "sin"),
    "JointModelRUBX": ("cos", "sin"), "JointModelRUBY": ("cos", "sin"),
    "JointModelRUBZ": ("cos", "sin"), "JointModelRevoluteUnboundedUnaligned": ("cos", "sin"),
}


class UsageError(noc.NocError, ValueError):
    """A bad command line or input file of the ``noc`` command (exit status 2)."""


class CheckFailed(UsageError):
    """An independent check of a run failed (exit status 1)."""


class Parser(argparse.ArgumentParser):
    """argparse whose usage errors are one line with a hint to ``--help``."""

    def error(self, message: str):  # noqa: D102 (argparse's hook)
        raise UsageError(f"{message} (see {self.prog} --help)")


def warn(command: str, text: str) -> None:
    """One warning line on stderr, ``noc <command>: warning: ...``."""
    print(f"noc {command}: warning: {' '.join(text.split())}", file=sys.stderr)


def add_robot(p: argparse.ArgumentParser, q_guess: bool = True) -> None:
    """The options that name the robot, ``--q-guess`` (if it completes poses) and --debug."""
    g = p.add_argument_group("robot (one of --urdf, --mjcf)")
    g.add_argument("--urdf", metavar="FILE", help="the robot's URDF")
    g.add_argument("--closures", metavar="FILE.yaml",
                   help="with --urdf: a closure file in the example-parallel-robots format "
                        "(closed_loop, type, name_mot); without it the closures come from the "
                        "frame names loop_<id>_<kind>_1/_2 or closing_<name>_1/_2")
    g.add_argument("--onshape-kind", choices=("point", "frame"), default="point",
                   help="with --urdf: the kind of the onshape-to-robot closing_ pairs "
                        "(default point)")
    g.add_argument("--mjcf", metavar="FILE", help="the robot's MJCF (MuJoCo XML)")
    g.add_argument("--actuated", metavar="J1,J2,...",
                   help="the actuated joints, comma-separated (default: the closure file's "
                        "name_mot, or the MJCF's <actuator> joints)")
    if q_guess:
        g.add_argument("--q-guess", metavar="V1,V2,...",
                       help="a full configuration near the assembly mode wanted: nq numbers, "
                            "comma-separated, in the order of the configuration names that "
                            "'noc info' prints [m, rad] (a row of 'noc modes'); the first "
                            "sample is reached from it by continuation and each later one "
                            "from the previous, in its mode (default: the mode of the "
                            "reference pose that 'noc info' prints); write --q-guess=-0.5,... "
                            "when the first value is negative")
    p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                   help="show the traceback on errors")


def inputs(args: argparse.Namespace) -> dict[str, str | None]:
    """Option -> input file of the robot options (for :func:`noc.cli.output.check_distinct`)."""
    return {"--urdf": args.urdf, "--closures": args.closures, "--mjcf": args.mjcf}


def load_robot(args: argparse.Namespace) -> noc.ClosedChain:
    """The chain named by ``--urdf [--closures]`` or ``--mjcf``, with ``--actuated``.

    The loaders' warnings are printed as one line each on stderr.

    Raises:
        UsageError: neither or both of --urdf and --mjcf, --closures without --urdf, or an
            empty --actuated.
        NocError: as the loaders.
    """
    if bool(args.urdf) == bool(args.mjcf):
        raise UsageError("give the robot as --urdf FILE [--closures FILE.yaml] or as --mjcf "
                         f"FILE (see noc {args.command} --help)")
    actuated = None
    if args.actuated is not None:
        actuated = [a.strip() for a in args.actuated.split(",")]
        if not all(actuated):
            raise UsageError(f"--actuated {short(args.actuated, 60)!r}: give joint names "
                             "separated by commas")
    if args.mjcf and args.closures:
        raise UsageError("--closures is for a URDF; an MJCF holds its closures in <equality>")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        if args.mjcf:
            chain = noc.chain_from_mjcf(args.mjcf, actuated)
        else:
            chain = noc.chain_from_urdf(args.urdf, actuated, closures=args.closures,
                                        onshape_kind=args.onshape_kind)
    for w in caught:
        warn(args.command, str(w.message))
    return chain


def configuration_names(model: pin.Model) -> list[str]:
    """A name for each entry of a configuration q (nq,), in the order of q.

    The joint's name for a one-coordinate joint; ``<joint>[x]``, ``[qx]``, ``[cos]``... (or
    ``[k]``) for the coordinates of the others (free-flyer, spherical, planar, unbounded).
    """
    names = []
    for j in range(1, model.njoints):
        joint, name = model.joints[j], model.names[j]
        if joint.nq == 1:
            names.append(name)
            continue
        parts = _COORDINATES.get(joint.shortname(), tuple(str(k) for k in range(joint.nq)))
        if len(parts) != joint.nq:
            parts = tuple(str(k) for k in range(joint.nq))
        names += [f"{name}[{p}]" for p in parts]
    return names


def parse_q_guess(text: str | None, chain: noc.ClosedChain) -> np.ndarray | None:
    """The ``--q-guess`` configuration (nq,), or ``None`` when not given.

    Raises:
        UsageError: not nq plain finite decimals separated by commas (the message lists the
            configuration names), or a zero quaternion block.
    """
    if text is None:
        return None
    names = configuration_names(chain.model)
    words = [w.strip() for w in text.split(",")]
    listed = ", ".join(names)
    if len(words) != chain.nq:
        raise UsageError(f"--q-guess has {len(words)} values; give nq = {chain.nq}, in the "
                         f"order {short(listed, 300)}")
    values = []
    for name, word in zip(names, words, strict=True):
        if _NUMBER.fullmatch(word) is None or not math.isfinite(float(word)):
            raise UsageError(f"--q-guess: {short(word, 40)!r} for {name} is not a finite "
                             f"decimal number; the values are, in order, {short(listed, 300)}")
        values.append(float(word))
    q = np.array(values)
    normalized = pin.normalize(chain.model, q)
    if not pin.isNormalized(chain.model, normalized, 1e-10):
        raise UsageError("--q-guess: a quaternion or unit-complex block is zero; give a "
                         "configuration on the joints' manifold")
    return normalized


def number(raw: str, where: str) -> float:
    """A plain finite decimal of a CSV cell, else :class:`UsageError`."""
    text = raw.strip()
    if _NUMBER.fullmatch(text) is None:
        raise UsageError(f"{where}: {short(raw, 40)!r} is not a finite decimal number")
    return float(text)


def rank(A: np.ndarray) -> int:
    """The numerical rank of A (singular values above 1e-9 of the largest, and of 1)."""
    if A.size == 0:
        return 0
    s = np.linalg.svd(A, compute_uv=False)
    return int(np.sum(s > 1e-9 * max(float(s[0]), 1.0)))


def joint_unit(model: pin.Model, name: str) -> str:
    """``"N"`` for a joint that only translates, ``"N m"`` otherwise (its generalized force).

    Decided from the joint's motion subspace at the neutral configuration (the angular rows
    zero: a prismatic joint, whatever Pinocchio calls it, ``PZ`` or ``PrismaticUnaligned``).
    """
    joint = model.joints[model.getJointId(name)]
    data = joint.createData()
    joint.calc(data, pin.neutral(model))
    return "N" if not np.any(np.asarray(data.S)[3:]) else "N m"


def speed_unit(model: pin.Model, name: str) -> str:
    """``"m/s"`` for a joint that only translates, ``"rad/s"`` otherwise."""
    return "m/s" if joint_unit(model, name) == "N" else "rad/s"


def joints_of(values: Sequence[str]) -> str:
    """Names joined for a message."""
    return ", ".join(values)
