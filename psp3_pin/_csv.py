"""The numeric CSV tables the package reads (trajectories, measured data): one parser.

- The first line that is not blank and does not start with ``#`` is the header; such lines are
  skipped below it too. Column names are stripped; duplicates are refused; extra columns are
  ignored; the columns may come in any order.
- Some columns are required; an optional group (e.g. the six derivative columns) is taken
  whole or not at all.
- Every field of the columns read is a plain decimal number (``float`` syntax without ``_``,
  which ``float`` would read as a digit separator: ``1_0`` is refused); every error names the
  line of the file.

Errors are :class:`~psp3_pin.errors.InvalidParameter` of the caller's ``what`` (the option or
argument that named the file) and ``where`` (how the file is shown).
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from noc.errors import shown

from .errors import InvalidParameter

__all__ = ["Table", "read_table"]


@dataclass(frozen=True, eq=False)
class Table:
    """The columns read from a CSV file.

    Attributes:
        columns: the names of the columns read, in the order of ``values``' columns.
        values: (N, len(columns)) floats (NaN and inf kept: the caller decides).
        lines: (N,) the file's line number (1-based) of each row.
        has_group: whether the optional group was present.
    """

    columns: tuple[str, ...]
    values: np.ndarray
    lines: np.ndarray
    has_group: bool

    def column(self, name: str) -> np.ndarray:
        """One column, (N,)."""
        return self.values[:, self.columns.index(name)]

    def stack(self, *names: str) -> np.ndarray:
        """Several columns side by side, (N, len(names))."""
        return self.values[:, [self.columns.index(n) for n in names]]


def read_table(path: Path, what: str, where: str, required: Sequence[str],
               group: Sequence[str] = (), group_rule: str = "give all of them or none"
               ) -> Table:
    """Read the ``required`` columns (and the ``group`` if present) of a CSV file.

    Args:
        path: the file (only read).
        what: the name in the errors (e.g. ``"trajectory"``, ``"data"``).
        where: the file as the errors show it.
        required: the columns that must be there.
        group: columns taken all together or not at all.
        group_rule: what the error of a partial group tells the user to do.

    Raises:
        InvalidParameter: the file is missing, a directory or unreadable; no header;
            duplicate columns; a missing required column; a partial group; a line with a
            wrong number of fields; a field that is not a plain number (the line named).
    """
    def bad(reason: str) -> InvalidParameter:
        return InvalidParameter(what, where, reason)

    if path.is_dir():
        raise bad("is a directory; give a CSV file")
    if not path.is_file():
        raise bad("no such file")
    header: list[str] | None = None
    rows: list[list[str]] = []
    lines: list[int] = []
    try:
        with path.open("r", newline="", encoding="utf-8-sig") as handle:
            reader = csv.reader(handle)
            for raw in reader:
                if not raw or all(not cell.strip() for cell in raw) or raw[0].lstrip()[:1] == "#":
                    continue
                if header is None:
                    header = [cell.strip() for cell in raw]
                    continue
                rows.append(raw)
                lines.append(reader.line_num)
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise bad(f"cannot read the CSV file ({exc})") from None
    if header is None:
        raise bad("the file has no header line")
    duplicates = sorted({h for h in header if header.count(h) > 1})
    if duplicates:
        raise bad(f"duplicate columns {duplicates}")
    index = {h: k for k, h in enumerate(header)}
    missing = [c for c in required if c not in index]
    if missing:
        raise bad(f"missing column(s) {', '.join(missing)}; the header must name "
                  f"{', '.join(required)} (got {', '.join(header)})")
    present = [c for c in group if c in index]
    if present and len(present) != len(group):
        absent = [c for c in group if c not in index]
        raise bad(f"has the column(s) {', '.join(present)} but not {', '.join(absent)}: "
                  f"{group_rule}")
    wanted = [*required, *present]
    values = np.empty((len(rows), len(wanted)))
    for r, (raw, line) in enumerate(zip(rows, lines, strict=True)):
        if len(raw) != len(header):
            raise bad(f"line {line}: {len(raw)} fields, the header has {len(header)}")
        for c, col in enumerate(wanted):
            text = raw[index[col]].strip()
            try:
                if "_" in text:  # float() would read 1_0 as 10
                    raise ValueError(text)
                values[r, c] = float(text)
            except ValueError:
                raise bad(f"line {line}: column {col}: cannot parse {shown(text)} as a "
                          "number") from None
    return Table(tuple(wanted), values, np.array(lines, dtype=int), bool(present))
