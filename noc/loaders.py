"""Closed chains from URDF files whose loop-closure frames follow the naming convention.

URDF has no loops, so a closed chain is written as a tree plus pairs of frames named
``loop_<id>_<kind>_1`` and ``loop_<id>_<kind>_2`` (:mod:`noc.closures`). :func:`chain_from_urdf`
reads such a file safely and returns the :class:`~noc.chain.ClosedChain`.

Safety: the XML is screened with ``defusedxml`` before Pinocchio parses it: no document type
declarations with entities (so no entity expansion bombs), no external entities, and nothing is
fetched from the network. A malformed file raises :class:`~noc.errors.InvalidFile` naming the
file, the line and the column.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

from .chain import ClosedChain, Completion
from .closures import find_closures
from .errors import InvalidFile

__all__ = ["chain_from_urdf", "read_urdf"]


def _screen(text: str, name: str) -> None:
    from xml.etree.ElementTree import ParseError

    import defusedxml.ElementTree as safe_et
    from defusedxml import DefusedXmlException

    try:
        root = safe_et.fromstring(text, forbid_dtd=False, forbid_entities=True,
                                  forbid_external=True)
    except ParseError as exc:
        line, column = exc.position
        raise InvalidFile(name, f"malformed XML: {exc.msg if hasattr(exc, 'msg') else exc}",
                          line, column + 1) from None
    except DefusedXmlException as exc:
        raise InvalidFile(name, f"forbidden XML construct ({type(exc).__name__}): entity "
                          "declarations and external references are not accepted") from None
    if root.tag != "robot":
        raise InvalidFile(name, f"not a URDF: the root element is <{root.tag}>, not <robot>")


def read_urdf(source: str | os.PathLike) -> tuple[pin.Model, str]:
    """Read a URDF file (or URDF text) safely into a Pinocchio model.

    Args:
        source: a path to a ``.urdf`` file, or the URDF text itself (starting with ``<``).

    Returns:
        the model (open tree) and the URDF text.

    Raises:
        InvalidFile: missing or unreadable file, malformed XML (with line and column),
            forbidden XML constructs, or a file Pinocchio cannot build a model from.
    """
    if isinstance(source, str) and source.lstrip().startswith("<"):
        text, name = source, "<string>"
    else:
        path = Path(source)
        name = str(path)
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise InvalidFile(name, "no such file") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise InvalidFile(name, f"cannot be read ({exc})") from None
    _screen(text, name)
    try:
        model = pin.buildModelFromXML(text)
    except (RuntimeError, ValueError) as exc:
        raise InvalidFile(name, f"Pinocchio cannot build a model from it: {exc}") from None
    return model, text


def chain_from_urdf(source: str | os.PathLike, actuated: Sequence[str], *,
                    completion: Completion | None = None,
                    q_reference: np.ndarray | None = None,
                    gravity: Sequence[float] = (0.0, 0.0, -9.81)) -> ClosedChain:
    """The closed chain of a URDF whose loop frames follow ``loop_<id>_<kind>_{1,2}``.

    Args:
        source: a URDF file or URDF text (see :func:`read_urdf`).
        actuated: names of the actuated joints.
        completion, q_reference: as :class:`~noc.chain.ClosedChain`.
        gravity: gravity in the base frame [m/s^2].

    Raises:
        InvalidFile: as :func:`read_urdf`.
        InvalidChain, UnknownName: as :class:`~noc.chain.ClosedChain` and
            :func:`~noc.closures.find_closures`.
    """
    model, _ = read_urdf(source)
    model.gravity = pin.Motion(np.asarray(gravity, dtype=float), np.zeros(3))
    return ClosedChain(model, find_closures(model), actuated, completion=completion,
                       q_reference=q_reference)
