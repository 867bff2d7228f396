"""The closure kinds of a closure file: ``type`` and the ``axis``, ``axis2``, ``length`` lists.

Private to :mod:`noc.loaders.closure_file`. ``type[k]`` is ``3d`` (a point), ``6d`` (a weld)
or the name of a kind of :data:`noc.CLOSURE_KINDS`, case-insensitive. ``axis``, ``axis2`` and
``length`` are optional lists with one entry per closure, ``null`` where a closure takes none:

- ``axis[k]``: ``[x, y, z]`` in the coordinates of the pair's first frame, for ``revolute``,
  ``prismatic``, ``cylindrical``, ``universal`` (body 1's cross axis) and ``planar`` (the
  plane's normal);
- ``axis2[k]``: ``[x, y, z]`` in the coordinates of the pair's second frame, ``universal``
  only (body 2's cross axis);
- ``length[k]``: the distance [m] of a ``distance`` closure, or ``null`` to take the distance
  at the reference pose.

Every error is an :class:`~noc.errors.InvalidFile` naming the key (``axis[2]``), the closure
(its pair and kind) and the line.
"""

from __future__ import annotations

import math

from ..errors import InvalidFile, bounded, shown
from ..model.closures import CLOSURE_KINDS

__all__ = ["OPTION_KEYS", "closure_kind", "closure_options"]

#: The optional per-closure lists of a closure file.
OPTION_KEYS = ("axis", "axis2", "length")

_ALIASES = {"3d": "point", "6d": "frame"}
# the kinds that take each option
_TAKES = {"axis": frozenset({"revolute", "prismatic", "cylindrical", "universal", "planar"}),
          "axis2": frozenset({"universal"}),
          "length": frozenset({"distance"})}
_EXAMPLE = {"axis": "[0, 0, 1] (in the pair's first frame)",
            "axis2": "[0, 1, 0] (in the pair's second frame)",
            "length": "0.25 [m], or null for the distance at the reference pose"}


def closure_kind(entry: str, k: int, name: str, line: int | None) -> str:
    """The kind of ``type[k]``: ``3d`` -> point, ``6d`` -> frame, or a kind's own name.

    Raises:
        InvalidFile: not one of them (naming ``type[k]`` and its line).
    """
    kind = _ALIASES.get(entry.lower(), entry.lower())
    if kind not in CLOSURE_KINDS:
        raise InvalidFile(name, f"type[{k}]: unknown closure type {shown(entry)}; give 3d (a "
                          "point closure), 6d (a 6-D weld) or one of "
                          f"{', '.join(CLOSURE_KINDS)}", line)
    return kind


def _number(value: object) -> float | None:
    """A finite number from a YAML value (an int, a float, or a string such as ``1e-3``)."""
    if isinstance(value, bool):
        return None
    if isinstance(value, (int, float)):
        number = float(value)
    elif isinstance(value, str):
        try:
            number = float(value)
        except ValueError:
            return None
    else:
        return None
    return number if math.isfinite(number) else None


def _vector(value: object) -> tuple[float, float, float] | None:
    """A non-zero finite 3-vector from a YAML list, else None."""
    if not isinstance(value, list) or len(value) != 3:
        return None
    numbers = [_number(v) for v in value]
    if any(n is None for n in numbers):
        return None
    if not math.sqrt(sum(n * n for n in numbers)) > 1e-12:  # type: ignore[operator]
        return None
    return (numbers[0], numbers[1], numbers[2])  # type: ignore[return-value]


def closure_options(data: dict, lines: dict[str, tuple[int, list[int]]], pairs: list,
                    kinds: list[str], name: str) -> list[dict[str, object]]:
    """The ``axis``, ``axis2`` and ``length`` of every closure, checked against its kind.

    Args:
        data: the file's mapping.
        lines: each key's line and the lines of its entries (1-based).
        pairs: the ``closed_loop`` pairs (checked).
        kinds: the kind of each pair (:func:`closure_kind`).
        name: the file, for errors.

    Returns:
        for each closure, the keyword arguments of :class:`noc.Closure` among ``axis``,
        ``axis2``, ``length`` that it takes (absent where the file gives none).

    Raises:
        InvalidFile: a list that is not a list, or of another length than ``closed_loop``; an
            entry missing for a kind that needs it (``axis``, ``axis2``), given for a kind
            that takes none, or malformed (not three finite numbers of non-zero norm; a
            length not a finite number >= 0), naming the key, the closure and the line.
    """
    options: list[dict[str, object]] = [{} for _ in pairs]
    for key in OPTION_KEYS:
        key_line, entry_lines = lines.get(key, (None, []))
        values = data.get(key)
        if key not in data:
            values = [None] * len(pairs)
        elif not isinstance(values, list):
            raise InvalidFile(name, f"{key}: must be a list with one entry per closure (null "
                              f"where none is needed); got {type(values).__name__}", key_line)
        elif len(values) != len(pairs):
            raise InvalidFile(name, f"closed_loop has {len(pairs)} pairs but {key} has "
                              f"{len(values)} entries; give one per pair, null where a closure "
                              "takes none", key_line)
        for k, (pair, kind, value) in enumerate(zip(pairs, kinds, values, strict=True)):
            line = entry_lines[k] if k < len(entry_lines) else key_line
            where = (f'{key}[{k}] (the {kind} closure "{bounded(pair[0])}" -- '
                     f'"{bounded(pair[1])}")')
            takes = kind in _TAKES[key]
            if value is None:
                if takes and key != "length":
                    type_line = lines.get("type", (None, []))[1]
                    raise InvalidFile(name, f"{where}: a {kind} closure needs {key}; give "
                                      f"{key}[{k}] as {_EXAMPLE[key]}", line if key in data
                                      else (type_line[k] if k < len(type_line) else None))
                continue
            if not takes:
                users = ", ".join(sorted(_TAKES[key]))
                raise InvalidFile(name, f"{where}: a {kind} closure takes no {key}; got "
                                  f"{shown(value)}: give null (only {users} take one)", line)
            if key == "length":
                number = _number(value)
                if number is None or number < 0.0:
                    raise InvalidFile(name, f"{where}: {shown(value)} is not a length; give "
                                      f"{_EXAMPLE[key]}", line)
                options[k][key] = number
            else:
                vector = _vector(value)
                if vector is None:
                    raise InvalidFile(name, f"{where}: {shown(value)} is not an axis; give "
                                      f"three finite numbers, not all zero, e.g. "
                                      f"{_EXAMPLE[key]}", line)
                options[k][key] = vector
    return options
