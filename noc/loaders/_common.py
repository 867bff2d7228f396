"""What every loader shares: the package's limits, name look-ups, and making the chain.

The limits (``MAX_FILE_BYTES``, ``MAX_JOINTS``, ``MAX_CHAIN_NV``) and the chain class are read
from the :mod:`noc.loaders` package at call time, so that changing ``noc.loaders.MAX_FILE_BYTES``
changes it for every format.
"""

from __future__ import annotations

import difflib
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType

import numpy as np
import pinocchio as pin

from ..errors import InvalidFile, bounded, shown
from ..model.chain import ClosedChain, Completion
from ..model.closures import Closure
from ..model.reference import ClosureProbe, LoopsLeftOpen, closest_closed_pose

__all__ = ["TOL", "closest", "make_chain", "read_text", "settings"]

#: The closure residual a file's reference pose is closed to [m, rad] (a chain's default tol).
TOL = 1e-12


def settings() -> ModuleType:
    """The :mod:`noc.loaders` package, which holds the limits and the chain class."""
    return sys.modules[__package__]


def closest(name: str, valid: Sequence[str], what: str) -> str:
    """``"; the closest <what> names: a, b"`` for a misspelt name, or the list of names."""
    valid = list(dict.fromkeys(valid))  # each name once, in order
    near = difflib.get_close_matches(str(name), valid, n=5, cutoff=0.6)
    if near:
        return f"; the closest {what} names: {', '.join(bounded(n) for n in near)}"
    if not valid:
        return f"; the file has no {what} names"
    listed = valid[:20]
    more = f" and {len(valid) - 20} more" if len(valid) > 20 else ""
    return (f"; no {what} name is close; the {what} names are: "
            f"{', '.join(bounded(n) for n in listed)}{more}")


def read_text(path: str | Path, what: str, limit: int | None = None,
              limit_name: str = "MAX_FILE_BYTES") -> tuple[str, str]:
    """The text of a file and its name for errors, within ``limit`` bytes.

    Args:
        path: the file.
        what: what it should be, for errors (``"MJCF file"``).
        limit: the largest size accepted [bytes]; default ``noc.loaders.MAX_FILE_BYTES``.
        limit_name: the name of the limit in :mod:`noc.loaders`, for errors.

    Raises:
        InvalidFile: missing, unreadable, not UTF-8, or larger than the limit.
    """
    path = Path(path)
    name = str(path)
    if limit is None:
        limit = settings().MAX_FILE_BYTES
    try:
        size = path.stat().st_size
        if size > limit:
            raise InvalidFile(name, f"too large: {size} bytes; at most {limit} are accepted "
                              f"(noc.loaders.{limit_name})")
        if not path.is_file():
            raise InvalidFile(name, f"not a regular file; give the path of a {what}")
        return path.read_text(encoding="utf-8"), name
    except FileNotFoundError:
        raise InvalidFile(name, "no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidFile(name, f"cannot be read ({exc})") from None


def check_actuated(model: pin.Model, actuated: Sequence[str], name: str, key: str) -> None:
    """Each actuated name must be a one-dof joint of the model.

    Raises:
        InvalidFile: naming the file and ``key[k]``: a name that is not a string, not a joint
            (with the closest joint names), given twice, or a joint with nq or nv other than 1.
    """
    joints = list(model.names)[1:]
    if isinstance(actuated, str):
        raise InvalidFile(name, f"{key}: must be a list of joint names, not one string")
    seen: set[str] = set()
    for k, joint in enumerate(actuated):
        where = f"{key}[{k}]"
        if not isinstance(joint, str):
            raise InvalidFile(name, f"{where}: {shown(joint)} is not a joint name (a string)")
        if not model.existJointName(joint):
            raise InvalidFile(name, f'{where}: "{bounded(joint)}" is not a joint of the model'
                              + closest(joint, joints, "joint"))
        if joint in seen:
            raise InvalidFile(name, f'{where}: joint "{bounded(joint)}" is given twice')
        seen.add(joint)
        jm = model.joints[model.getJointId(joint)]
        if jm.nq != 1 or jm.nv != 1:
            raise InvalidFile(name, f'{where}: joint "{bounded(joint)}" has nq={jm.nq}, '
                              f"nv={jm.nv}; an actuated joint must be a one-dof joint "
                              "(prismatic or revolute)")


def check_closures(model: pin.Model, closures: Sequence[Closure], name: str,
                   keys: Sequence[str]) -> None:
    """Each closure's frames must exist and lie on two different bodies (joints).

    Raises:
        InvalidFile: naming the file and the closure's key: an unknown frame (with the closest
            frame names), or two frames moving with the same joint.
    """
    frames = [f.name for f in model.frames]
    for c, key in zip(closures, keys, strict=True):
        if not isinstance(c, Closure):  # a joint coupling: its joints are the chain's to check
            continue
        for side, frame in enumerate((c.frame1, c.frame2)):
            if not model.existFrame(frame):
                raise InvalidFile(name, f'{key}[{side}]: "{bounded(frame)}" is not a frame of '
                                  "the model" + closest(frame, frames, "frame"))
        j1 = model.frames[model.getFrameId(c.frame1)].parentJoint
        j2 = model.frames[model.getFrameId(c.frame2)].parentJoint
        if j1 == j2:
            raise InvalidFile(name, f'{key}: frames "{bounded(c.frame1)}" and '
                              f'"{bounded(c.frame2)}" are on the same body (joint '
                              f'"{bounded(model.names[j1])}"), so the closure cannot close a '
                              "loop; join frames of two different bodies")


def make_chain(model: pin.Model, closures: Sequence[Closure], actuated: Sequence[str],
               name: str, *, completion: Completion | None = None,
               q_reference: np.ndarray | None = None, q_file: np.ndarray | None = None,
               gravity: Sequence[float] = (0.0, 0.0, -9.81)) -> ClosedChain:
    """The chain of a model read from file ``name``, its reference pose closed.

    Without ``q_reference`` or ``completion``, the reference pose is the file's pose
    ``q_file`` (default ``pin.neutral``: the file's zero pose) if it closes the loops to the
    chain's tolerance, else the closed pose closest to it with every joint free, motors
    included (:func:`noc.model.reference.closest_closed_pose`: damped least squares from the
    file's pose and seeded perturbations of it). If no start closes the loops,
    :class:`~noc.errors.InvalidFile` names each closure left open and its residual (give
    ``q_reference`` to take a pose of your own). With ``q_reference`` the chain starts from it
    as given; with ``completion`` alone, from ``q_file`` as given.

    Raises:
        InvalidFile: more than ``MAX_CHAIN_NV`` velocity coordinates, a non-finite gravity,
            Pinocchio running out of memory on the chain's data, or closures that no start
            closes (its ``open_closures``: ``(label, residual [m, rad])`` of each closure
            left open, as :class:`~noc.model.reference.LoopsLeftOpen`).
        InvalidChain, UnknownName: as :class:`~noc.chain.ClosedChain`.
    """
    pkg = settings()
    if model.nv > pkg.MAX_CHAIN_NV:
        raise InvalidFile(name, f"too large for a chain: {model.nv} velocity coordinates; at "
                          f"most {pkg.MAX_CHAIN_NV} are accepted (noc.loaders.MAX_CHAIN_NV), as "
                          "Pinocchio's data for it takes about 64 nv^3 bytes")
    g = np.asarray(gravity, dtype=float)
    if g.shape != (3,) or not all(math.isfinite(x) for x in g.tolist()):
        raise InvalidFile(name, f"gravity must be three finite numbers [m/s^2]; got {gravity}")
    model.gravity = pin.Motion(g, np.zeros(3))
    try:
        if q_reference is None and completion is None and closures:
            q_reference = _closed_file_pose(model, closures, q_file, name)
        elif q_reference is None:
            q_reference = q_file
        return pkg.ClosedChain(model, closures, actuated, completion=completion,
                               q_reference=q_reference)
    except MemoryError:
        raise InvalidFile(name, f"Pinocchio ran out of memory making the data of the chain "
                          f"({model.nv} velocity coordinates); use a smaller model") from None


def _closed_file_pose(model: pin.Model, closures: Sequence[Closure], q_file: np.ndarray | None,
                      name: str) -> np.ndarray:
    """The file's pose if it closes the loops, else the closed pose closest to it.

    Raises:
        InvalidFile: no start closes the loops (naming the closures left open).
    """
    q = pin.neutral(model) if q_file is None else pin.normalize(model, np.asarray(q_file, float))
    if not pin.isNormalized(model, q, 1e-10):
        return np.asarray(q_file, dtype=float)  # a zero quaternion: the chain says so
    try:
        return closest_closed_pose(ClosureProbe(model, closures, q), q, TOL).q
    except LoopsLeftOpen as exc:
        listed = "; ".join(f"{label}: residual {value:.3g}" for label, value in exc.open_closures)
        err = InvalidFile(name, "the closures could not be assembled from the file's reference "
                          f"pose: from {exc.starts} starts (the file's pose and {exc.starts - 1} "
                          "perturbations of it, every joint free) the best leaves "
                          f"{len(exc.open_closures)} closure(s) open [m, rad]: {listed}; check "
                          "the closure frames, kinds and the joints, or give q_reference, a "
                          "configuration in the assembly you want")
        err.open_closures = exc.open_closures  # type: ignore[attr-defined]
        raise err from None
