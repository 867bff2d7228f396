"""Output files of the command lines: atomic writes that never clobber a user's file.

The one mechanism behind the outputs of both commands, ``noc`` and ``psp3``:

- an output is a regular file (or a link to one): a device such as ``/dev/null``, a FIFO, a
  socket or a directory is refused, so that the rename into place can never replace a device
  node;
- an existing file is replaced only with ``--force``; without it the final step is an
  exclusive create, so that two runs racing for one path cannot overwrite each other;
- a symbolic link is kept: the file it points to is replaced, not the link;
- an output is never one of the command's inputs, nor another output of the same command;
- the data go to a hidden temporary file beside the target (its name at most 60 characters,
  so that any name the file system accepts works as a target), renamed into place only on
  success; an exception, Ctrl-C, SIGTERM or SIGHUP (:mod:`noc.cli.signals`) removes it;
- the file gets the mode the umask gives a new file (``0666 & ~umask``, as ``cp`` and editors
  do), not the ``0600`` of a temporary file;
- where a command allows it, ``-`` is the standard output (:func:`csv_rows`).
"""

from __future__ import annotations

import contextlib
import os
import stat
import sys
import tempfile
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import IO

import numpy as np

from ..errors import NocError

__all__ = ["CSV_CHUNK", "STDOUT", "CsvRows", "OutputError", "OutputExists", "atomic_path",
           "check_distinct", "check_writable", "csv_rows", "short", "write_atomic", "write_csv"]

#: The longest path echoed whole in a message; longer ones are shortened in the middle.
MAX_ECHO = 120
#: Rows per chunk when a CSV is written (bounds the memory of the text being built).
CSV_CHUNK = 20_000
#: The output name that means the standard output (where a command accepts it).
STDOUT = "-"


def short(path: str | os.PathLike, limit: int = MAX_ECHO) -> str:
    """``path`` as text for a message, shortened in the middle when longer than ``limit``."""
    text = os.fspath(path)
    if len(text) <= limit:
        return text
    keep = (limit - 5) // 2
    return f"{text[:keep]}[...]{text[-keep:]}"


class OutputError(NocError, ValueError):
    """An output cannot be written where asked (not a regular file, no folder, read-only)."""


class OutputExists(OutputError, FileExistsError):
    """An output file exists and overwriting was not allowed.

    Attributes:
        path: the existing file.
    """

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)
        super().__init__(f"{short(self.path)} exists; use --force to overwrite it, or choose "
                         "another output")

    def __str__(self) -> str:  # OSError's str() would not be the message
        return str(self.args[0])


_KINDS = ((stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
          (stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISSOCK, "a socket"),
          (stat.S_ISDIR, "a directory"))


def _kind(mode: int) -> str | None:
    """What a non-regular file is, in words; ``None`` for a regular file."""
    for test, name in _KINDS:
        if test(mode):
            return name
    return None if stat.S_ISREG(mode) else "not a regular file"


def _target(path: Path) -> Path:
    """The file that writing ``path`` replaces: the end of its chain of links, if any."""
    return Path(os.path.realpath(path)) if path.is_symlink() else path


def _temporary_name(target: Path) -> tuple[str, str]:
    """Prefix and suffix of a temporary file beside ``target``.

    With mkstemp's 8 random characters the name has at most 60 characters: within any file
    system's NAME_MAX, whatever the length of the target's name.
    """
    return f".{target.name[:40]}.", (target.suffix[:10] or ".tmp")


def check_writable(path: str | os.PathLike, force: bool, *, stdout: bool = False) -> Path:
    """Refuse an output that is not a regular file, or that exists without ``force``.

    Args:
        path: the output as the user gave it.
        force: whether an existing regular file may be replaced.
        stdout: whether ``-`` (the standard output) is accepted; it is returned as is.

    Returns:
        ``path`` as a :class:`~pathlib.Path` (a link is kept; :func:`atomic_path` writes the
        file it points to).

    Raises:
        OutputError: ``-`` where it is not accepted, an empty path, a directory, a device, a
            FIFO or a socket, a missing folder, or a folder where nothing can be written.
        OutputExists: the file exists and ``force`` is false.
    """
    text = os.fspath(path)
    if text == STDOUT:
        if stdout:
            return Path(STDOUT)
        raise OutputError("writing to standard output ('-') is not supported; give a file "
                          "name")
    if not text.strip():
        raise OutputError("an output path is empty; give a file name")
    p = Path(text)
    target = _target(p)
    try:
        mode = os.stat(target).st_mode
    except FileNotFoundError:
        mode = None
    except OSError as exc:
        raise OutputError(f"cannot use {short(p)} as an output ({exc.strerror})") from None
    if mode is not None:
        kind = _kind(mode)
        if kind is not None:
            what = f"{short(p)} is {kind}" if target == p else \
                f"{short(p)} links to {short(target)}, which is {kind}"
            raise OutputError(f"{what}; an output must be a regular file: give a file name")
        if not force:
            raise OutputExists(p)
    if not target.parent.exists():
        raise OutputError(f"the directory {short(target.parent)} does not exist; create it "
                          "first")
    prefix, _ = _temporary_name(target)
    try:  # probe now, so that a read-only place fails before any computation
        fd, probe = tempfile.mkstemp(prefix=prefix, suffix=".probe", dir=target.parent)
    except OSError as exc:
        raise OutputError(f"cannot write in {short(target.parent)} ({exc.strerror}); choose "
                          "another output") from None
    os.close(fd)
    os.unlink(probe)
    return p


def _same_file(a: Path, b: Path) -> bool:
    """Whether two paths name the same file (links resolved; also for files not yet made)."""
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.realpath(a) == os.path.realpath(b)


def check_distinct(inputs: Mapping[str, str | os.PathLike | None],
                   outputs: Mapping[str, str | os.PathLike | None]) -> None:
    """Refuse an output that is an input file, or the same file as another output.

    Args:
        inputs: option name -> input path (only existing files are compared; names such as
            ``seed`` that are not files are skipped), or ``None``.
        outputs: option name -> output path, or ``None`` (``-``, the standard output, is
            skipped).

    Raises:
        OutputError: naming the two options, links and relative paths resolved.
    """
    ins = [(k, Path(v)) for k, v in inputs.items() if v is not None and Path(v).is_file()]
    outs = [(k, Path(v)) for k, v in outputs.items()
            if v is not None and os.fspath(v) != STDOUT]
    for name, out in outs:
        for src_name, src in ins:
            if _same_file(out, src):
                raise OutputError(f"{name} {short(out)} is the input file of {src_name}; "
                                  "choose another output (input files are never modified)")
    for i, (name, out) in enumerate(outs):
        for other, out2 in outs[:i]:
            if _same_file(out, out2):
                raise OutputError(f"{other} and {name} name the same file {short(out)}; give "
                                  "each output its own file")


def file_mode() -> int:
    """The mode of a new file under the current umask, ``0o666 & ~umask``."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, *, overwrite: bool = True) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; move it onto ``path`` only on success.

    Args:
        path: the file to write. A symbolic link is kept and the file it points to written.
        overwrite: replace an existing file (``os.replace``); if false, the final step is an
            exclusive create, so an existing file, also one made meanwhile by another process,
            is never replaced.

    An exception, Ctrl-C, SIGTERM or SIGHUP (turned into an exception by
    :func:`noc.cli.signals.terminate_as_interrupt`) leaves any existing file untouched and
    removes the temporary file. The file gets the mode of :func:`file_mode`.

    Raises:
        OutputExists: ``overwrite`` is false and the file exists at the end.
        OutputError: the target is not a regular file, or nothing can be written beside it.
    """
    target = _target(Path(path))
    with contextlib.suppress(FileNotFoundError):
        kind = _kind(os.stat(target).st_mode)
        if kind is not None:
            raise OutputError(f"{short(target)} is {kind}; an output must be a regular file")
    prefix, suffix = _temporary_name(target)
    try:
        fd, tmp = tempfile.mkstemp(prefix=prefix, suffix=suffix, dir=target.parent)
    except OSError as exc:
        raise OutputError(f"cannot write {short(target)} ({exc.strerror}); choose another "
                          "output") from None
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        os.chmod(tmp_path, file_mode())  # mkstemp makes 0600; give the usual file mode
        yield tmp_path
        if overwrite:
            os.replace(tmp_path, target)
        else:
            _exclusive_move(tmp_path, target)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp_path.unlink()


def _exclusive_move(tmp: Path, target: Path) -> None:
    """Give ``tmp`` the name ``target`` unless ``target`` exists (atomic where links exist)."""
    try:
        os.link(tmp, target)  # fails if target exists, whoever made it
    except FileExistsError:
        raise OutputExists(target) from None
    except OSError:  # a file system without hard links: create exclusively, then replace
        try:
            os.close(os.open(target, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666))
        except FileExistsError:
            raise OutputExists(target) from None
        os.replace(tmp, target)
        return
    tmp.unlink()


def write_atomic(path: str | os.PathLike, writer: Callable[[Path], None], *,
                 overwrite: bool = True) -> Path:
    """Run ``writer(tmp)`` then move the result onto ``path`` (see :func:`atomic_path`)."""
    with atomic_path(path, overwrite=overwrite) as tmp:
        writer(tmp)
    return Path(path)


class CsvRows:
    """An open CSV output that takes its rows in chunks (see :func:`csv_rows`).

    Attributes:
        rows: the number of rows written so far.
    """

    def __init__(self, stream: IO[str], width: int):
        self._stream, self._width, self.rows = stream, width, 0

    def write(self, data: np.ndarray) -> None:
        """Append rows, (n, width) floats, at full precision (``repr``, read back exactly)."""
        data = np.asarray(data, dtype=float)
        if data.ndim != 2 or data.shape[1] != self._width:
            raise ValueError(f"rows of {self._width} values expected, got {data.shape}")
        for start in range(0, data.shape[0], CSV_CHUNK):
            rows = data[start:start + CSV_CHUNK].tolist()
            self._stream.write("".join(",".join(map(repr, row)) + "\n" for row in rows))
            self.rows += len(rows)


@contextlib.contextmanager
def csv_rows(path: str | os.PathLike, header: Sequence[str], *, overwrite: bool = True
             ) -> Iterator[CsvRows]:
    """Open a CSV output with its header and take the rows in chunks, so memory stays flat.

    Args:
        path: the file (written through :func:`atomic_path`: renamed into place when the
            block ends without an exception), or ``-`` for the standard output.
        header: the column names.
        overwrite: as :func:`atomic_path`.

    Yields:
        a :class:`CsvRows`; call ``write`` with each chunk of rows.
    """
    if os.fspath(path) == STDOUT:
        sys.stdout.write(",".join(header) + "\n")
        yield CsvRows(sys.stdout, len(header))
        sys.stdout.flush()
        return
    with atomic_path(path, overwrite=overwrite) as tmp, open(tmp, "w", newline="") as fh:
        fh.write(",".join(header) + "\n")
        yield CsvRows(fh, len(header))


def write_csv(path: str | os.PathLike, columns: Mapping[str, np.ndarray], *,
              overwrite: bool = True, progress: Callable[[int], None] | None = None) -> Path:
    """Write equal-length columns to a CSV with a header, atomically, at full precision.

    Args:
        path: the file, or ``-`` for the standard output.
        columns: header name -> column (N,).
        overwrite: as :func:`atomic_path`.
        progress: optional callback with the number of rows written after each chunk.
    """
    names = list(columns)
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    with csv_rows(path, names, overwrite=overwrite) as out:
        for start in range(0, data.shape[0], CSV_CHUNK):
            out.write(data[start:start + CSV_CHUNK])
            if progress is not None:
                progress(min(CSV_CHUNK, data.shape[0] - start))
    return Path(path)
