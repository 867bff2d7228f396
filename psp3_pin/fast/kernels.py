"""Loading the compiled kernels, with numba's on-disk cache kept true to their sources.

numba caches each compiled function beside its module and invalidates the cache when that
module's file changes, but not when a function it calls from *another* file changes (a
documented limitation). The kernels are split by concern (:mod:`._linalg`, :mod:`._pose`,
:mod:`._dynamics`, :mod:`._task`) and call each other across files, so an edit of one could
leave stale machine code in the cache of another. :func:`load` therefore keeps a digest of all
the kernel sources beside the cache and drops every kernel's cache entries when it changes,
before the kernels are imported. Where the cache directory cannot be written (a read-only
install), nothing is removed and numba compiles in memory as usual.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib
from pathlib import Path
from types import ModuleType

__all__ = ["KERNEL_MODULES", "load", "refresh_cache"]

#: The modules of compiled kernels, by name in this package.
KERNEL_MODULES = ("_linalg", "_pose", "_dynamics", "_task", "_derivatives")

_HERE = Path(__file__).resolve().parent
_STAMP = "psp3_kernels.sha256"
_fresh = False


def _digest(directory: Path) -> str:
    h = hashlib.sha256()
    for name in KERNEL_MODULES + ("layout",):
        h.update((directory / f"{name}.py").read_bytes())
    return h.hexdigest()


def refresh_cache(directory: Path = _HERE) -> bool:
    """Drop the kernels' numba cache if any kernel source changed since it was written.

    Returns:
        whether cache entries were dropped.
    """
    cache = directory / "__pycache__"
    stamp = cache / _STAMP
    digest = _digest(directory)
    with contextlib.suppress(OSError):
        if stamp.read_text() == digest:
            return False
    dropped = False
    try:
        cache.mkdir(exist_ok=True)
        for entry in cache.iterdir():
            if entry.suffix in (".nbi", ".nbc") and entry.name.split(".")[0] in KERNEL_MODULES:
                entry.unlink()
                dropped = True
        stamp.write_text(digest)
    except OSError:  # read-only: numba will not write there either
        pass
    return dropped


def load(name: str) -> ModuleType:
    """The kernel module ``name`` (one of :data:`KERNEL_MODULES`), its cache checked first."""
    global _fresh
    if name not in KERNEL_MODULES:
        raise ValueError(f"unknown kernel module {name!r}; one of {', '.join(KERNEL_MODULES)}")
    if not _fresh:
        refresh_cache()
        _fresh = True
    return importlib.import_module(f"{__package__}.{name}")
