"""The validators of psp3_pin's parameters and options: one owner for each rule.

Arrays of samples (positions, forces, times) are validated by :mod:`noc.validation`, which
raises :class:`~noc.errors.ShapeError` naming the sample. The scalars and small vectors that
configure something (a mass, a gain, a speed, a limit pair, a callback) are validated here and
raise :class:`~psp3_pin.errors.InvalidParameter` with the name, the value and what is valid.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import InvalidParameter

__all__ = ["callable_or_none", "finite_number", "integer", "pair", "real_array", "triple"]


def finite_number(name: str, value: object, low: float = -math.inf, high: float = math.inf,
                  *, low_open: bool = False, high_open: bool = False, unit: str = "") -> float:
    """``value`` as a float within [low, high] (``(`` / ``)`` with ``low_open`` / ``high_open``).

    Booleans, strings, complex numbers, NaN, inf and integers beyond the float range (such as
    ``10**400``) are refused.

    Raises:
        InvalidParameter: naming ``name``, the value and the valid range (with ``unit``).
    """
    number = None
    if not isinstance(value, bool) and isinstance(value, (int, float, np.integer, np.floating)):
        try:
            number = float(value)
        except OverflowError:
            number = None
    if number is None or not math.isfinite(number):
        raise InvalidParameter(name, value, "expected a finite number")
    inside = (number > low if low_open else number >= low) and \
             (number < high if high_open else number <= high)
    if not inside:
        lb, hb = ("(" if low_open else "["), (")" if high_open else "]")
        raise InvalidParameter(name, value, f"expected a number in {lb}{low:g}, {high:g}{hb}"
                               + (f" {unit}" if unit else ""))
    return number


def integer(name: str, value: object, low: int, high: int | None = None) -> int:
    """``value`` as an int within [low, high] (no upper bound if ``high`` is None).

    Raises:
        InvalidParameter: not an integer (booleans and floats included) or out of range.
    """
    ok = (not isinstance(value, bool) and isinstance(value, (int, np.integer))
          and value >= low and (high is None or value <= high))
    if not ok:
        upper = "" if high is None else f" and <= {high}"
        raise InvalidParameter(name, value, f"expected an integer >= {low}{upper}")
    return int(value)


def real_array(name: str, value: object, shape: tuple[int, ...], what: str) -> np.ndarray:
    """``value`` as a finite real float array of ``shape``.

    Raises:
        InvalidParameter: another shape, a non-real dtype or a NaN/inf; ``what`` says what is
            valid.
    """
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError, OverflowError):
        arr = None
    if arr is None or arr.dtype.kind not in "iuf" or arr.shape != shape \
            or not np.all(np.isfinite(arr)):
        raise InvalidParameter(name, value, f"expected {what}")
    return arr.astype(float)


def triple(name: str, value: object) -> tuple[float, float, float]:
    """Three finite real numbers as a tuple of floats (see :func:`real_array`)."""
    arr = real_array(name, value, (3,), "three finite real numbers")
    return tuple(float(v) for v in arr)


def pair(name: str, value: object) -> tuple[float, float]:
    """A (lower, upper) pair of finite real numbers with lower < upper."""
    arr = real_array(name, value, (2,), "(lower, upper), finite real numbers with lower < upper")
    if not arr[0] < arr[1]:
        raise InvalidParameter(name, value, "expected (lower, upper) with lower < upper")
    return float(arr[0]), float(arr[1])


def callable_or_none(name: str, value: object, signature: str) -> None:
    """Refuse a ``value`` that is neither None nor callable; ``signature`` says what to give."""
    if value is not None and not callable(value):
        raise InvalidParameter(name, value, f"expected None or a callable {signature}")
