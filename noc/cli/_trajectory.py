"""Trajectory CSV files of the ``noc`` command (private): read in chunks, every error located.

A trajectory CSV has a header and the columns ``t`` [s] and one per actuated joint, named
after the joint [m or rad], and optionally all of ``d<joint>`` and ``dd<joint>`` (the first and
second derivatives); without them the derivatives come from a quintic interpolating spline
(``scipy.interpolate.make_interp_spline``, k = 5, at least 6 samples). Rows are parsed
:data:`CHUNK` at a time into arrays (never a list of Python rows), and each sample keeps its
1-based line number in the file, so that an error at a sample can name the line and the time.
"""

from __future__ import annotations

import csv
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import make_interp_spline

from ._common import UsageError, number
from .output import short

__all__ = ["CHUNK", "MAX_CSV_BYTES", "MAX_SAMPLES", "Trajectory", "estimated_rows",
           "read_trajectory"]

#: The most rows of a trajectory CSV, and its largest size [bytes].
MAX_SAMPLES = 10_000_000
MAX_CSV_BYTES = 2_000_000_000
#: Rows parsed into one array at a time.
CHUNK = 20_000


@dataclass(frozen=True)
class Trajectory:
    """The samples of a trajectory CSV.

    Attributes:
        path: the file, as given.
        t: times, (N,) [s].
        qa, dqa, ddqa: actuated positions, velocities, accelerations, (N, na) [m or rad, /s,
            /s^2].
        lines: the 1-based line of each sample in the file, (N,).
        extra: the further columns asked for (``read_trajectory(..., extra=)``), by name, (N,).
        given: whether the file gave the derivative columns (else they are the spline's).
    """

    path: str
    t: np.ndarray
    qa: np.ndarray
    dqa: np.ndarray
    ddqa: np.ndarray
    lines: np.ndarray
    extra: dict[str, np.ndarray] = field(default_factory=dict)
    given: bool = False

    def where(self, k: int) -> str:
        """Sample ``k`` (0-based) in words: the file, its line and its time."""
        return f"{short(self.path)}, line {int(self.lines[k])} (t = {self.t[k]:.6g} s)"


def _header(path: str, first: list[str], joints: Sequence[str],
            extra: Sequence[str] = ()) -> tuple[list[str], bool]:
    """The header's columns, and whether the derivative columns are given."""
    header = [h.strip() for h in first]
    deriv = [f"d{j}" for j in joints] + [f"dd{j}" for j in joints]
    known = ["t", *joints, *extra, *deriv]
    for h in header:
        if h not in known:
            raise UsageError(f"{path}: unknown column {short(h, 40)!r}; the columns are t, one "
                             f"per actuated joint ({', '.join(joints)}), "
                             + (f"{', '.join(extra)}, " if extra else "")
                             + f"and optionally all of {', '.join(deriv)}")
    if len(set(header)) != len(header):
        raise UsageError(f"{path}: a column is named twice in the header")
    for h in ("t", *joints, *extra):
        if h not in header:
            raise UsageError(f"{path}: missing column {h!r}; the columns are t and one per "
                             f"actuated joint: {', '.join(joints)}")
    present = [d for d in deriv if d in header]
    if present and len(present) != len(deriv):
        missing = [d for d in deriv if d not in header]
        raise UsageError(f"{path}: derivative columns {', '.join(missing)} are missing; give "
                         "all of d<joint>, dd<joint> or none (then they come from a spline)")
    return header, bool(present)


def estimated_rows(path: str) -> int:
    """The data rows of a CSV, estimated from its size and its first 64 kB (0 if unreadable)."""
    try:
        size = os.stat(path).st_size
        with open(path, "rb") as fh:
            head = fh.read(65_536)
    except OSError:
        return 0
    lines = head.count(b"\n")
    if size > len(head) and lines >= 2:
        lines = int(size / (len(head) / lines))
    return max(lines - 1, 0)  # without the header


def read_trajectory(path: str, joints: Sequence[str],
                    before: Callable[[int], None] | None = None,
                    extra: Sequence[str] = ()) -> Trajectory:
    """The samples of a trajectory CSV, read in chunks of :data:`CHUNK` rows.

    Args:
        path: the CSV file.
        joints: the actuated joints, the names of the position columns.
        before: called with the estimated number of rows (:func:`estimated_rows`) before the
            rows are read, e.g. to refuse a run larger than the memory before it starts.
        extra: further columns the file must have (e.g. the measured forces ``tau_<joint>``
            of ``noc identify``), returned in :attr:`Trajectory.extra`.

    Raises:
        UsageError: naming the file (and the line): unreadable, too large, no header, a
            missing or unknown column, a partial set of derivative columns, a row of the
            wrong length, a cell that is not a finite decimal, t not strictly increasing,
            fewer than 6 rows without derivative columns (or fewer than 1 with them), too
            many rows.
    """
    name = short(path)
    try:
        size = os.stat(path).st_size
        if size > MAX_CSV_BYTES:
            raise UsageError(f"{name}: {size} bytes; at most {MAX_CSV_BYTES} are accepted")
        if before is not None:
            before(estimated_rows(path))
        with open(path, newline="", encoding="utf-8") as f:
            reader = csv.reader(f)
            first = next(reader, None)
            if first is None:
                raise UsageError(f"{name}: empty; the first line must name the columns t, "
                                 f"{', '.join(joints)}")
            header, present = _header(name, first, joints, extra)
            width = len(header)
            chunks, line_chunks = [], []
            block, lines, n = np.empty((CHUNK, width)), np.empty(CHUNK, dtype=np.int64), 0
            total = 0
            for row in reader:
                if not any(cell.strip() for cell in row):
                    continue
                line = reader.line_num
                if len(row) != width:
                    raise UsageError(f"{name}: line {line} has {len(row)} cells, the header "
                                     f"{width}")
                for k, cell in enumerate(row):
                    block[n, k] = number(cell, f"{name}: line {line}, column {header[k]}")
                lines[n] = line
                n += 1
                total += 1
                if total > MAX_SAMPLES:
                    raise UsageError(f"{name}: more than {MAX_SAMPLES} rows; at most "
                                     f"{MAX_SAMPLES} are accepted")
                if n == CHUNK:
                    chunks.append(block)
                    line_chunks.append(lines)
                    block, lines, n = np.empty((CHUNK, width)), np.empty(CHUNK, np.int64), 0
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise UsageError(f"{name}: cannot be read ({exc})") from None
    chunks.append(block[:n])
    line_chunks.append(lines[:n])
    data = np.concatenate(chunks) if len(chunks) > 1 else chunks[0]
    line_of = np.concatenate(line_chunks) if len(line_chunks) > 1 else line_chunks[0]
    del chunks, block
    col = {h: k for k, h in enumerate(header)}
    t = np.ascontiguousarray(data[:, col["t"]])
    need = 1 if present else 6
    if len(t) < need:
        raise UsageError(f"{name}: {len(t)} rows; at least {need} are needed"
                         + ("" if present else " for the quintic spline of the derivatives"))
    steps = np.diff(t) <= 0.0
    if np.any(steps):
        i = int(np.argmax(steps))
        raise UsageError(f"{name}: t must increase strictly; line {line_of[i + 1]} has t = "
                         f"{t[i + 1]:g} after {t[i]:g}")
    qa = data[:, [col[j] for j in joints]]
    if present:
        dqa = data[:, [col[f"d{j}"] for j in joints]]
        ddqa = data[:, [col[f"dd{j}"] for j in joints]]
    else:
        spline = make_interp_spline(t, qa, k=5)
        dqa, ddqa = spline.derivative(1)(t), spline.derivative(2)(t)
        del spline
    columns = {h: np.ascontiguousarray(data[:, col[h]]) for h in extra}
    del data
    if not (np.all(np.isfinite(dqa)) and np.all(np.isfinite(ddqa))):
        raise UsageError(f"{name}: the spline's derivatives are not finite; check t")
    return Trajectory(os.fspath(path), t, qa, dqa, ddqa, line_of, columns, bool(present))
