"""Robot parameters from the command line's text (private): ``--param NAME=VALUE``.

The text parsing of the parameters belongs to the command line; the parameters themselves,
their units and valid ranges are :class:`psp3_pin.model.params.Psp3Params` and
:data:`~psp3_pin.model.params.PARAMETER_INFO`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import numpy as np

from ..errors import InvalidParameter
from ..model import ANGLE_FIELDS, Psp3Params

__all__ = ["params_from_overrides", "parse_number"]


def params_from_overrides(overrides: Mapping[str, str], base: Psp3Params | None = None, *,
                          degrees: bool = False) -> Psp3Params:
    """Parameters from text overrides ``{"slider_mass": "0.7", "rail_radii": "0.2,0.2,0.2"}``.

    Scalars are numbers; vectors and matrices are comma-separated numbers (a 3x3 inertia
    takes 9, or 3 for a diagonal). ``rail_radius`` sets all three radii. Numbers are plain
    decimals (``0.5``, ``-1e-3``): digit separators (``1_0``), ``nan`` and ``inf`` are
    refused. Angles (:data:`ANGLE_FIELDS`) are in radians, or in degrees with
    ``degrees=True`` (as on the command line).

    Raises:
        InvalidParameter: an unknown name, or a value that does not parse or validate.
    """
    base = base or Psp3Params()
    changes: dict[str, object] = {}
    names = Psp3Params.field_names()
    for key, text in overrides.items():
        numbers = [parse_number(t, key) for t in str(text).replace(";", ",").split(",")
                   if t.strip()]
        if degrees and key in ANGLE_FIELDS:
            numbers = [math.radians(v) for v in numbers]
        if key == "rail_radius":
            if len(numbers) != 1:
                raise InvalidParameter(key, text, "expected one number [m]")
            changes["rail_radii"] = (numbers[0],) * 3
            continue
        if key not in names:
            raise InvalidParameter(key, text, "unknown parameter; valid names: "
                                   + ", ".join(["rail_radius", *names]))
        current = getattr(base, key)
        if isinstance(current, float):
            if len(numbers) != 1:
                raise InvalidParameter(key, text, "expected one number")
            changes[key] = numbers[0]
        elif key == "platform_inertia":
            if len(numbers) == 3:
                changes[key] = tuple(np.diag(numbers).tolist())
            elif len(numbers) == 9:
                changes[key] = tuple(np.reshape(numbers, (3, 3)).tolist())
            else:
                raise InvalidParameter(key, text, "expected 3 (diagonal) or 9 numbers")
        else:
            if len(numbers) != len(current):
                raise InvalidParameter(key, text, f"expected {len(current)} numbers")
            changes[key] = tuple(numbers)
    return dataclasses.replace(base, **changes)


def parse_number(text: str, name: str = "value") -> float:
    """A plain decimal number from text, or :class:`InvalidParameter`.

    Python's ``float`` also reads ``1_0`` (as 10), ``nan``, ``inf`` and surrounding blanks;
    only the first of these is a typo that would pass silently, so it and the non-finite ones
    are refused.
    """
    word = str(text).strip()
    if "_" in word:
        raise InvalidParameter(name, text, "digit separators ('_') are not accepted: write "
                               "the number plainly, e.g. 10 or 0.25")
    try:
        value = float(word)
    except ValueError:
        raise InvalidParameter(name, text, "expected numbers separated by commas") from None
    if not math.isfinite(value):
        raise InvalidParameter(name, text, "expected a finite number")
    return value
