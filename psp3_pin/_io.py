"""Safe output files (private): atomic writes that never clobber a user's file by accident."""

from __future__ import annotations

import contextlib
import csv
import os
import tempfile
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path

import numpy as np

from .errors import Psp3Error

__all__ = ["OutputExists", "atomic_path", "check_writable", "write_csv"]


class OutputExists(Psp3Error, FileExistsError):
    """An output file exists and overwriting was not allowed.

    Attributes:
        path: the existing file.
    """

    def __init__(self, path: Path):
        self.path = Path(path)
        super().__init__(f"{self.path} exists; use --force to overwrite it, or choose another "
                         "output")


def check_writable(path: str | os.PathLike, force: bool) -> Path:
    """Refuse an existing output unless ``force``; refuse a directory in any case.

    Raises:
        OutputExists: the file exists and ``force`` is false.
        Psp3Error: the path is a directory, or its parent does not exist.
    """
    p = Path(path)
    if p.is_dir():
        raise Psp3Error(f"{p} is a directory; give a file name")
    if p.exists() and not force:
        raise OutputExists(p)
    if not p.parent.exists():
        raise Psp3Error(f"the directory {p.parent} does not exist; create it first")
    try:  # probe now, so that a read-only place fails before any computation
        fd, probe = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".probe", dir=p.parent)
    except OSError as exc:
        raise Psp3Error(f"cannot write in {p.parent} ({exc.strerror}); choose another output"
                        ) from None
    os.close(fd)
    os.unlink(probe)
    return p


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` only on success.

    A crash or an exception leaves any existing file at ``path`` untouched and removes the
    temporary file.
    """
    target = Path(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=target.suffix or ".tmp",
                                   dir=target.parent)
    except OSError as exc:
        raise Psp3Error(f"cannot write {target} ({exc.strerror}); choose another output"
                        ) from None
    os.close(fd)
    tmp_path = Path(tmp)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp_path, 0o666 & ~umask)  # mkstemp makes 0600; give the usual file mode
    try:
        yield tmp_path
        os.replace(tmp_path, target)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


def write_atomic(path: str | os.PathLike, writer: Callable[[Path], None]) -> Path:
    """Run ``writer(tmp)`` then move the result onto ``path`` atomically."""
    with atomic_path(path) as tmp:
        writer(tmp)
    return Path(path)


def write_csv(path: str | os.PathLike, columns: Mapping[str, np.ndarray]) -> Path:
    """Write equal-length columns to a CSV with a header, atomically, full precision."""
    names = list(columns)
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])

    def write(tmp: Path) -> None:
        with open(tmp, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(names)
            for row in data:
                w.writerow([repr(float(x)) for x in row])

    return write_atomic(path, write)
