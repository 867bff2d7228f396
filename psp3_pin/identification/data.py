"""Measured data for identification: a CSV of times, actuator positions and forces.

Columns (header names, any order, extra columns ignored): ``t`` [s], ``a1, a2, a3`` [m],
``tau1, tau2, tau3`` [N] (the force of each slider along +z), and optionally all six of
``da1..3`` [m/s], ``dda1..3`` [m/s^2] (used as given; without them :func:`noc.identify`
differentiates the positions with a smoothing spline). The file rules are those of
:func:`psp3_pin.trajectories.from_csv`: ``#`` lines and blank lines are skipped, numbers are
plain (``1_0`` is refused), every error names the line.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._csv import read_table
from .._io import short
from ..errors import InvalidParameter

__all__ = ["MIN_SAMPLES", "Measurements", "read_measurements"]

#: Fewest rows a data file may have (the spline differentiation needs a few; the least
#: squares needs at least three times as many equations as base parameters, checked later).
MIN_SAMPLES = 10
REQUIRED = ("t", "a1", "a2", "a3", "tau1", "tau2", "tau3")
DERIVATIVES = ("da1", "da2", "da3", "dda1", "dda2", "dda3")


@dataclass(frozen=True, eq=False)
class Measurements:
    """Measured samples of the actuators.

    Attributes:
        t: times, strictly increasing, (N,) [s].
        a: positions, (N, 3) [m].
        tau: forces, (N, 3) [N].
        da, dda: velocities (N, 3) [m/s] and accelerations (N, 3) [m/s^2], or ``None``.
        lines: the file's line number of each sample, (N,).
    """

    t: np.ndarray
    a: np.ndarray
    tau: np.ndarray
    da: np.ndarray | None
    dda: np.ndarray | None
    lines: np.ndarray


def _bad(path: Path, what: str) -> InvalidParameter:
    return InvalidParameter("data", short(path), what)


def read_measurements(path: str | Path) -> Measurements:
    """Read a data file (see the module docstring); the file is only read.

    Raises:
        InvalidParameter: the file is missing or unreadable, has no header, lacks a column
            (named), has some but not all derivative columns, a line with a wrong number of
            fields or a value that is not a number, a NaN/inf (the line is named), a time that
            does not increase (the line is named), or fewer than :data:`MIN_SAMPLES` rows.
    """
    path = Path(path)
    table = read_table(path, "data", short(path), REQUIRED, DERIVATIVES,
                       "give all six of da1..3, dda1..3 or none")
    values, lines, wanted = table.values, table.lines, list(table.columns)
    present = table.has_group
    if len(values) < MIN_SAMPLES:
        raise _bad(path, f"{len(values)} samples; at least {MIN_SAMPLES} are needed (and three "
                   "times as many equations as base parameters)")
    bad = ~np.all(np.isfinite(values), axis=1)
    if np.any(bad):
        r = int(np.argmax(bad))
        c = int(np.argmax(~np.isfinite(values[r])))
        raise _bad(path, f"line {lines[r]}: column {wanted[c]} is {float(values[r, c])!r}; "
                   "every value must be a finite number (drop or repair the row)")
    t = values[:, 0]
    step = np.flatnonzero(~(np.diff(t) > 0.0))
    if step.size:
        r = int(step[0]) + 1
        raise _bad(path, f"line {lines[r]}: t = {float(t[r])!r} does not increase (previous "
                   f"{float(t[r - 1])!r}); the times must be strictly increasing")
    col = {c: k for k, c in enumerate(wanted)}

    def three(prefix: str) -> np.ndarray:
        return values[:, [col[f"{prefix}{i}"] for i in (1, 2, 3)]]
    return Measurements(t, three("a"), three("tau"), three("da") if present else None,
                        three("dda") if present else None, lines)
