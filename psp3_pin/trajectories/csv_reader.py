"""Trajectories read from CSV files: measured or planned samples of the actuated joints.

:func:`from_csv` reads the columns ``t, a1, a2, a3`` (and optionally ``da1..3, dda1..3``) of a
file into a :class:`~psp3_pin.trajectories.base.Trajectory`; missing derivatives come from a
spline through the positions (interpolating quintic, or a cubic smoothing spline).
The file rules (header, comments, plain numbers, errors naming the line) are those of
:mod:`psp3_pin._csv`. Units: SI (s, m, m/s, m/s^2).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from noc.errors import ShapeError

from .._csv import read_table
from ..errors import InvalidParameter
from .base import Trajectory, _first_not_increasing

__all__ = ["MIN_CSV_SAMPLES", "from_csv"]

#: Fewest samples :func:`from_csv` accepts (a quintic spline needs six).
MIN_CSV_SAMPLES = 6

_DERIVATIVE_COLUMNS = ("da1", "da2", "da3", "dda1", "dda2", "dda3")


def from_csv(path: str | Path, *, smoothing: float | str | None = None) -> Trajectory:
    """Read a trajectory of the actuated joints from a CSV file (the file is only read).

    The first line that is not blank and does not start with ``#`` is the header; the same
    lines are skipped below it. Required columns: ``t`` [s], ``a1, a2, a3`` [m], in any order;
    extra columns are ignored.

    Derivatives:

    - If all of ``da1, da2, da3, dda1, dda2, dda3`` are present, positions and derivatives are
      used exactly as given (``smoothing`` is then ignored).
    - If none of them is present, the derivatives are those of a spline per column (a partial
      set is refused). They are **not exact**: they approximate the derivatives of the law
      that was sampled, with an error that grows with the sample spacing and the noise.

      - ``smoothing=None``: the given positions are kept and the derivatives are those of the
        interpolating quintic spline through them, ``scipy.interpolate.make_interp_spline(t,
        a_i, k=5)`` (not-a-knot end conditions; least accurate at the first and last few
        samples).
      - ``smoothing=lam`` (a number >= 0) or ``"gcv"``: a cubic smoothing spline,
        ``scipy.interpolate.make_smoothing_spline(t, a_i, lam=lam)`` (``lam=None``, the
        generalized cross-validation choice, for ``"gcv"``); the positions are **replaced** by
        the spline's values. It is a natural cubic spline: the accelerations are piecewise linear
        and forced to zero at the first and last sample, so they are wrong near the ends unless
        the motion starts and ends at zero acceleration.

    Args:
        path: the CSV file.
        smoothing: ``None``, a smoothing parameter >= 0 (in the units of scipy's ``lam``), or
            ``"gcv"``.

    Returns:
        the trajectory, named after the file's stem, with ``task = None``.

    Raises:
        InvalidParameter: the file is missing or unreadable, has no header, lacks a required
            column, has some but not all six derivative columns, has a line with a wrong number
            of fields or an unparsable number (``1_0`` included; the line is named), has fewer
            than :data:`MIN_CSV_SAMPLES` samples, or ``smoothing`` is invalid.
        ShapeError: a value is NaN/inf or the time is not strictly increasing; ``row`` is the
            offending sample (0-based, counting data rows), and the message names the line.
    """
    path = Path(path)
    where = str(path)
    if not (smoothing is None or (isinstance(smoothing, str) and smoothing == "gcv")):
        valid = (not isinstance(smoothing, (bool, str))
                 and isinstance(smoothing, (int, float, np.integer, np.floating))
                 and math.isfinite(smoothing) and smoothing >= 0.0)
        if not valid:
            raise InvalidParameter("smoothing", smoothing,
                                   'expected None, a finite number >= 0, or "gcv"')
    table = read_table(path, "trajectory", where, ("t", "a1", "a2", "a3"),
                       _DERIVATIVE_COLUMNS, "give all six of da1..3, dda1..3 (used as given) "
                       "or none (derivatives from a spline through the positions)")
    cols = {c: k for k, c in enumerate(table.columns)}
    data, lines = table.values, table.lines
    if len(data) < MIN_CSV_SAMPLES:
        raise InvalidParameter("trajectory", where, f"{len(data)} samples; at least "
                               f"{MIN_CSV_SAMPLES} are needed")
    bad = ~np.all(np.isfinite(data), axis=1)
    if np.any(bad):
        k = int(np.argmax(bad))
        raise ShapeError("trajectory", "finite numbers", "NaN or inf", row=k,
                         detail=f"{where} line {lines[k]}")
    t = data[:, cols["t"]]
    k = _first_not_increasing(t)
    if k is not None:
        raise ShapeError("t", "strictly increasing", f"t = {t[k]!r} after {t[k - 1]!r}", row=k,
                         detail=f"{where} line {lines[k]}")
    a = data[:, [cols["a1"], cols["a2"], cols["a3"]]]
    if "da1" in cols:
        da = data[:, [cols[f"da{i}"] for i in (1, 2, 3)]]
        dda = data[:, [cols[f"dda{i}"] for i in (1, 2, 3)]]
        return Trajectory(t, a, da, dda, path.stem)
    # scipy is imported on first use only: the rest of the package does not need it
    from scipy.interpolate import make_interp_spline, make_smoothing_spline

    try:
        with np.errstate(all="ignore"):
            if smoothing is None:
                spline = make_interp_spline(t, a, k=5, axis=0)
                da, dda = spline.derivative(1)(t), spline.derivative(2)(t)
            else:
                lam = None if smoothing == "gcv" else float(smoothing)
                splines = [make_smoothing_spline(t, a[:, i], lam=lam) for i in range(3)]
                a = np.stack([s(t) for s in splines], axis=1)
                da = np.stack([s.derivative(1)(t) for s in splines], axis=1)
                dda = np.stack([s.derivative(2)(t) for s in splines], axis=1)
    except (ValueError, np.linalg.LinAlgError) as exc:
        raise InvalidParameter("smoothing" if smoothing is not None else "trajectory",
                               smoothing if smoothing is not None else where,
                               f"the spline fit of {where} failed ({exc}); give the derivative "
                               "columns da1..3, dda1..3, or another smoothing") from None
    if not (np.all(np.isfinite(da)) and np.all(np.isfinite(dda)) and np.all(np.isfinite(a))):
        raise InvalidParameter("smoothing" if smoothing is not None else "trajectory",
                               smoothing if smoothing is not None else where,
                               f"the spline fit of {where} is not finite (samples too close "
                               "together, or an extreme smoothing); give the derivative columns")
    return Trajectory(t, a, da, dda, path.stem)
