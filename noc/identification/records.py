"""Base parameters as JSON-able dicts (for model files), and the check that a set fits a chain."""

from __future__ import annotations

import numpy as np

from ..errors import InvalidChain, ShapeError
from ..model.chain import ClosedChain
from ..validation import as_float_array
from .base import BaseParameters, combination_name
from .parameters import parameter_names

__all__ = ["FORMAT", "base_from_dict", "base_to_dict", "check_base"]

#: The format tag of the dicts of :meth:`noc.Identification.to_dict`.
FORMAT = "noc.identification/1"


def check_base(base: object, names: list[str], friction: bool) -> BaseParameters:
    """``base`` if it is a :class:`BaseParameters` of these standard names, else an error.

    Raises:
        InvalidChain: not a BaseParameters, or of other standard names or friction flag.
    """
    if not isinstance(base, BaseParameters):
        raise InvalidChain(f"base must be a noc.BaseParameters (from noc.base_parameters); got "
                           f"{type(base).__name__}")
    if base.friction != bool(friction):
        raise InvalidChain(f"base was found with friction={base.friction}, but friction="
                           f"{bool(friction)} was asked; pass the same flag to both")
    if base.standard_names != names:
        extra = sorted(set(base.standard_names) ^ set(names))[:6]
        raise InvalidChain("base is not a set of this chain's parameters (its standard names "
                           f"differ{': ' + ', '.join(extra) if extra else ' in order'}); find "
                           "it with noc.base_parameters(chain)")
    return base


def base_to_dict(base: BaseParameters) -> dict:
    """The JSON-able fields of a :class:`BaseParameters`."""
    return {"format": FORMAT, "standard_names": list(base.standard_names),
            "friction": bool(base.friction), "rank": int(base.rank),
            "independent": [int(i) for i in base.independent],
            "names": list(base.names), "regrouping": base.regrouping.tolist(),
            "unidentifiable": list(base.unidentifiable)}


def _get(d: object, key: str) -> object:
    if not isinstance(d, dict):
        raise ShapeError("model", "a dict (of Identification.to_dict)", type(d).__name__)
    if key not in d:
        raise ShapeError("model", f'a dict with the key "{key}"', f"keys {sorted(d)}")
    return d[key]


def base_from_dict(d: dict, chain: ClosedChain) -> BaseParameters:
    """The :class:`BaseParameters` of :func:`base_to_dict`, checked against the chain.

    Raises:
        ShapeError: a missing key, a value of the wrong type or shape, an unknown format, or
            names and regrouping that disagree.
        InvalidChain: the chain's standard names are not those of the dict.
    """
    if _get(d, "format") != FORMAT:
        raise ShapeError("model format", f'"{FORMAT}"', repr(d["format"]))
    friction = _get(d, "friction")
    if not isinstance(friction, bool):
        raise ShapeError("model friction", "true or false", repr(friction))
    names = _get(d, "standard_names")
    expected = parameter_names(chain, friction=friction)
    if names != expected:
        raise InvalidChain("the model was identified on another chain: its standard "
                           f"parameters ({len(names) if isinstance(names, list) else '?'}) are "
                           f"not this chain's ({len(expected)}: {', '.join(expected[:3])}, ...)")
    rank = _get(d, "rank")
    if not isinstance(rank, int) or isinstance(rank, bool) or not 0 < rank <= len(names):
        raise ShapeError("model rank", f"an integer in [1, {len(names)}]", repr(rank))
    regrouping = as_float_array(_get(d, "regrouping"), "model regrouping")
    if regrouping.shape != (rank, len(names)) or not np.all(np.isfinite(regrouping)):
        raise ShapeError("model regrouping", f"finite, of shape ({rank}, {len(names)})",
                         regrouping.shape)
    independent = as_float_array(_get(d, "independent"), "model independent")
    if independent.shape != (rank,) or not np.all(np.isin(independent, np.arange(len(names)))):
        raise ShapeError("model independent", f"{rank} indices into the standard names",
                         independent.tolist() if independent.size < 10 else independent.shape)
    independent = independent.astype(int)
    labels = _get(d, "names")
    unidentifiable = _get(d, "unidentifiable")
    if not (isinstance(labels, list) and len(labels) == rank
            and all(isinstance(x, str) for x in labels)):
        raise ShapeError("model names", f"a list of {rank} strings", repr(labels)[:80])
    if not (isinstance(unidentifiable, list) and set(unidentifiable) <= set(names)):
        raise ShapeError("model unidentifiable", "a list of standard names",
                         repr(unidentifiable)[:80])
    if not np.array_equal(regrouping[np.arange(rank), independent], np.ones(rank)) or any(
            labels[i] != combination_name(regrouping[i], names, int(independent[i]))
            for i in range(rank)):
        raise ShapeError("model regrouping", "consistent with its names and independent columns",
                         "a mismatch")
    return BaseParameters(rank, list(names), independent, regrouping, list(labels),
                          list(unidentifiable), friction)
