"""Writing a viewer's page (private): checked output paths and atomic writes.

The page is written to a temporary file beside the target and then moved onto it, so that a
failure never leaves half a page nor a temporary file; without ``overwrite`` the move is an
exclusive link, so that a file made meanwhile by another process is never replaced.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

from .server import ViewerError


def check_output(path: str | os.PathLike, overwrite: bool) -> Path:
    """``path`` as a Path if a page can be written there, else :class:`ViewerError`."""
    target = Path(path)
    if target.is_dir():
        raise ViewerError(f"{target} is a folder; give the path of an .html file")
    if not target.parent.is_dir():
        raise ViewerError(f"the folder of {target} does not exist; create it first")
    if not overwrite and target.exists():
        raise ViewerError(f"{target} exists; pass overwrite=True to replace it")
    return target


def write_atomic(target: Path, text: str, overwrite: bool) -> Path:
    """Write ``text`` (UTF-8) to ``target`` atomically; return ``target``.

    Raises:
        ViewerError: the file exists and ``overwrite`` is false, or it cannot be written.
    """
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name[:40]}.", suffix=".tmp",
                                   dir=target.parent)
    except OSError as exc:
        raise ViewerError(f"cannot write {target} ({exc.strerror})") from None
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as out:
            out.write(text)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600: give the usual file mode
        if overwrite:
            os.replace(tmp, target)
        else:
            try:
                os.link(tmp, target)  # fails if it exists, whoever made it
            except FileExistsError:
                raise ViewerError(f"{target} exists; pass overwrite=True to replace it"
                                  ) from None
    except OSError as exc:
        raise ViewerError(f"cannot write {target} ({exc.strerror})") from None
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
    return target
