"""Safe output files (private): atomic writes that never clobber a user's file by accident.

The rules every ``psp3`` command follows for its outputs:

- an output is a regular file (or a link to one): a device such as ``/dev/null``, a FIFO, a
  socket or a directory is refused, so that the rename into place can never replace a device
  node;
- an existing file is replaced only with ``--force``; without it the final step is an
  exclusive create, so that two runs racing for one path cannot overwrite each other;
- a symbolic link is kept: the file it points to is replaced, not the link;
- an output is never one of the command's inputs, nor another output of the same command;
- the data go to a hidden temporary file beside the target, renamed into place only on
  success; an exception, Ctrl-C or SIGTERM removes the temporary file.
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path

import numpy as np

from .errors import Psp3Error, UsageError

__all__ = ["OutputExists", "atomic_path", "check_distinct", "check_writable", "short",
           "write_atomic", "write_csv"]

#: The longest path echoed whole in a message; longer ones are shortened in the middle.
MAX_ECHO = 120
#: Rows per chunk when a CSV is written (bounds the memory of the text being built).
CSV_CHUNK = 20_000


def short(path: str | os.PathLike, limit: int = MAX_ECHO) -> str:
    """``path`` as text for a message, shortened in the middle when longer than ``limit``."""
    text = os.fspath(path)
    if len(text) <= limit:
        return text
    keep = (limit - 5) // 2
    return f"{text[:keep]}[...]{text[-keep:]}"


class OutputExists(Psp3Error, FileExistsError):
    """An output file exists and overwriting was not allowed.

    Attributes:
        path: the existing file.
    """

    def __init__(self, path: Path):
        self.path = Path(path)
        super().__init__(f"{short(self.path)} exists; use --force to overwrite it, or choose "
                         "another output")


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


def check_writable(path: str | os.PathLike, force: bool) -> Path:
    """Refuse an output that is not a regular file, or that exists without ``force``.

    Args:
        path: the output as the user gave it.
        force: whether an existing regular file may be replaced.

    Returns:
        ``path`` as a :class:`~pathlib.Path` (a link is kept; :func:`atomic_path` writes the
        file it points to).

    Raises:
        UsageError: ``-`` (standard output is not supported), or an empty path.
        OutputExists: the file exists and ``force`` is false.
        Psp3Error: the path is a directory, a device, a FIFO or a socket, its directory does
            not exist, or nothing can be written there.
    """
    text = os.fspath(path)
    if text == "-":
        raise UsageError("writing to standard output ('-') is not supported; give a file name")
    if not text.strip():
        raise UsageError("an output path is empty; give a file name")
    p = Path(text)
    target = _target(p)
    try:
        mode = os.stat(target).st_mode
    except FileNotFoundError:
        mode = None
    except OSError as exc:
        raise Psp3Error(f"cannot use {short(p)} as an output ({exc.strerror})") from None
    if mode is not None:
        kind = _kind(mode)
        if kind is not None:
            what = f"{short(p)} is {kind}" if target == p else \
                f"{short(p)} links to {short(target)}, which is {kind}"
            raise Psp3Error(f"{what}; an output must be a regular file: give a file name")
        if not force:
            raise OutputExists(p)
    if not target.parent.exists():
        raise Psp3Error(f"the directory {short(target.parent)} does not exist; create it first")
    try:  # probe now, so that a read-only place fails before any computation
        fd, probe = tempfile.mkstemp(prefix=f".{target.name[:40]}.", suffix=".probe",
                                     dir=target.parent)
    except OSError as exc:
        raise Psp3Error(f"cannot write in {short(target.parent)} ({exc.strerror}); choose "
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
        outputs: option name -> output path, or ``None``.

    Raises:
        UsageError: naming the two options, links and relative paths resolved.
    """
    ins = [(k, Path(v)) for k, v in inputs.items() if v is not None and Path(v).is_file()]
    outs = [(k, Path(v)) for k, v in outputs.items() if v is not None]
    for name, out in outs:
        for src_name, src in ins:
            if _same_file(out, src):
                raise UsageError(f"{name} {short(out)} is the input file of {src_name}; choose "
                                 "another output (input files are never modified)")
    for i, (name, out) in enumerate(outs):
        for other, out2 in outs[:i]:
            if _same_file(out, out2):
                raise UsageError(f"{other} and {name} name the same file {short(out)}; give "
                                 "each output its own file")


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, *, overwrite: bool = True) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; move it onto ``path`` only on success.

    Args:
        path: the file to write. A symbolic link is kept and the file it points to written.
        overwrite: replace an existing file (``os.replace``); if false, the final step is an
            exclusive create, so an existing file, also one made meanwhile by another process,
            is never replaced.

    An exception, Ctrl-C or SIGTERM (turned into an exception by the ``psp3`` command) leaves
    any existing file untouched and removes the temporary file.

    Raises:
        OutputExists: ``overwrite`` is false and the file exists at the end.
        Psp3Error: the target is not a regular file, or nothing can be written beside it.
    """
    target = _target(Path(path))
    with contextlib.suppress(FileNotFoundError):
        kind = _kind(os.stat(target).st_mode)
        if kind is not None:
            raise Psp3Error(f"{short(target)} is {kind}; an output must be a regular file")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name[:40]}.",
                                   suffix=target.suffix[:10] or ".tmp", dir=target.parent)
    except OSError as exc:
        raise Psp3Error(f"cannot write {short(target)} ({exc.strerror}); choose another output"
                        ) from None
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp_path, 0o666 & ~umask)  # mkstemp makes 0600; give the usual file mode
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


def write_csv(path: str | os.PathLike, columns: Mapping[str, np.ndarray], *,
              overwrite: bool = True, progress: Callable[[int], None] | None = None) -> Path:
    """Write equal-length columns to a CSV with a header, atomically, at full precision.

    Args:
        path: the file.
        columns: header name -> column (N,).
        overwrite: as :func:`atomic_path`.
        progress: optional callback with the number of rows written after each chunk.
    """
    names = list(columns)
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])

    def write(tmp: Path) -> None:
        with open(tmp, "w", newline="") as fh:
            fh.write(",".join(names) + "\n")
            for start in range(0, data.shape[0], CSV_CHUNK):
                rows = data[start:start + CSV_CHUNK].tolist()
                fh.write("".join(",".join(map(repr, row)) + "\n" for row in rows))
                if progress is not None:
                    progress(len(rows))

    return write_atomic(path, write, overwrite=overwrite)
