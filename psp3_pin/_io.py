"""Safe output files of psp3 (private): the rules of :mod:`noc.cli.output`.

One mechanism for both command lines, ``psp3`` and ``noc``: outputs are regular files (or
links to one), never an input nor another output, replaced only with ``--force`` (else an
exclusive create), written to a hidden temporary file beside the target and renamed into
place on success (removed on an exception, Ctrl-C, SIGTERM or SIGHUP), with the mode the
umask gives a new file. The functions here are those of :mod:`noc.cli.output`, with its
errors raised as psp3's own (:class:`OutputError`, :class:`OutputExists`, both also the noc
classes), so that ``except Psp3Error`` keeps catching them.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path

import numpy as np

import noc.cli.output as _out
from noc.cli.output import CSV_CHUNK, short

from .errors import Psp3Error

__all__ = ["CSV_CHUNK", "OutputError", "OutputExists", "atomic_path", "check_distinct",
           "check_writable", "short", "write_atomic", "write_csv"]


class OutputError(Psp3Error, _out.OutputError):
    """An output cannot be written where asked (see :class:`noc.cli.output.OutputError`)."""


class OutputExists(OutputError, _out.OutputExists):
    """An output file exists and overwriting was not allowed.

    Attributes:
        path: the existing file.
    """


@contextlib.contextmanager
def _as_psp3() -> Iterator[None]:
    """Raise the output errors of :mod:`noc.cli.output` as psp3's own."""
    try:
        yield
    except OutputError:
        raise
    except _out.OutputExists as exc:
        raise OutputExists(exc.path) from None
    except _out.OutputError as exc:
        raise OutputError(str(exc)) from None


def check_writable(path: str | os.PathLike, force: bool) -> Path:
    """:func:`noc.cli.output.check_writable` (standard output not accepted)."""
    with _as_psp3():
        return _out.check_writable(path, force)


def check_distinct(inputs: Mapping[str, str | os.PathLike | None],
                   outputs: Mapping[str, str | os.PathLike | None]) -> None:
    """:func:`noc.cli.output.check_distinct`."""
    with _as_psp3():
        _out.check_distinct(inputs, outputs)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, *, overwrite: bool = True) -> Iterator[Path]:
    """:func:`noc.cli.output.atomic_path`."""
    with _as_psp3(), _out.atomic_path(path, overwrite=overwrite) as tmp:
        yield tmp


def write_atomic(path: str | os.PathLike, writer: Callable[[Path], None], *,
                 overwrite: bool = True) -> Path:
    """:func:`noc.cli.output.write_atomic`."""
    with _as_psp3():
        return _out.write_atomic(path, writer, overwrite=overwrite)


def write_csv(path: str | os.PathLike, columns: Mapping[str, np.ndarray], *,
              overwrite: bool = True, progress: Callable[[int], None] | None = None) -> Path:
    """:func:`noc.cli.output.write_csv` (a file; not the standard output)."""
    if os.fspath(path) == _out.STDOUT:
        raise OutputError("writing to standard output ('-') is not supported; give a file "
                          "name")
    with _as_psp3():
        return _out.write_csv(path, columns, overwrite=overwrite, progress=progress)
