"""The errors of psp3_pin.

:class:`Psp3Error` derives from :class:`noc.NocError`, so ``except noc.NocError`` catches every
error of both packages. The generic errors (shapes, singularities, convergence) are the noc ones
and are re-exported here.
"""

from __future__ import annotations

import numpy as np

from noc.errors import NocError, NotConverged, ShapeError, SingularConfiguration, UnknownName

__all__ = [
    "InvalidParameter",
    "NotConverged",
    "Psp3Error",
    "ShapeError",
    "SingularConfiguration",
    "UnknownName",
    "UsageError",
    "WorkspaceError",
]


def plain(value: object, limit: int = 120) -> str:
    """A value as a short readable text for a message.

    numpy scalars and arrays become plain numbers and lists (``0.4``, not
    ``np.float64(0.4)``); a text longer than ``limit`` is cut in the middle.
    """
    if isinstance(value, np.ndarray):
        value = value.tolist()
    elif isinstance(value, np.generic):
        value = value.item()
    elif isinstance(value, (tuple, list)):
        value = type(value)(v.item() if isinstance(v, np.generic) else
                            v.tolist() if isinstance(v, np.ndarray) else v for v in value)
    text = repr(value)
    if len(text) > limit:
        keep = (limit - 5) // 2
        text = f"{text[:keep]}[...]{text[-keep:]}"
    return text


class Psp3Error(NocError):
    """Base class of the errors that only the 3-PSP robot raises."""


class InvalidParameter(Psp3Error, ValueError):
    """A robot parameter is out of its valid range.

    Attributes:
        name: the parameter's name (a field of :class:`psp3_pin.Psp3Params`).
        value: the value given.
        valid: what is valid, in words.
    """

    def __init__(self, name: str, value: object, valid: str):
        self.name, self.value, self.valid = name, value, valid
        super().__init__(f"invalid parameter {name} = {plain(value)}: {valid}")


class WorkspaceError(Psp3Error, ValueError):
    """A pose or actuator position is outside the workspace, or a joint limit is exceeded.

    Attributes:
        sample: index of the first offending sample in a batch, or ``None`` for a single input.
        reason: what is violated, in words.
        value: the offending value(s).
    """

    def __init__(self, reason: str, sample: int | None = None, value: object = None):
        self.reason, self.sample, self.value = reason, sample, value
        where = f"sample {sample}: " if sample is not None else ""
        super().__init__(f"outside the workspace: {where}{reason}")


class UsageError(Psp3Error, ValueError):
    """Bad input on the ``psp3`` command line (its commands exit with status 2)."""
