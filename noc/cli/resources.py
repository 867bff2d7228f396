"""Progress bars and memory estimates of long command-line runs (both ``noc`` and ``psp3``).

A run that would not fit in the memory is refused before it starts (:func:`check_memory`,
with an estimate in bytes per sample that each command measures on its real run); a long run
shows a tqdm bar on stderr (:class:`Progress`).
"""

from __future__ import annotations

import contextlib
import os
import sys

from ..errors import NocError

__all__ = ["MemoryLimit", "Progress", "available_memory", "check_memory"]


class MemoryLimit(NocError, ValueError):
    """A run would need more memory than is available (exit status 2)."""


def available_memory() -> int:
    """Bytes of memory available to a new computation (Linux ``MemAvailable``)."""
    with contextlib.suppress(OSError, ValueError, IndexError):
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not Linux
        return 1 << 62


def check_memory(count: int, bytes_each: int, what: str) -> None:
    """Refuse a run whose estimated memory exceeds 80 % of what is available.

    Args:
        count: the number of items (samples, rows) of the run.
        bytes_each: the memory each needs [bytes], measured on the real run.
        what: the items in words, for the message (e.g. ``"samples"``).

    Raises:
        MemoryLimit: with the estimate, what is available and what to do.
    """
    need, have = count * bytes_each, available_memory()
    if need > 0.8 * have:
        raise MemoryLimit(f"{count:,} {what} need about {need / 2**30:.3g} GiB of memory and "
                          f"{have / 2**30:.3g} GiB are available; use fewer samples")


class Progress:
    """A tqdm bar on stderr over a known amount of work (``enabled=False``: nothing).

    Args:
        total: the amount of work, in ``unit``.
        label: what is being done, shown before the bar.
        enabled: whether a bar may be shown (False for ``--quiet``).
        unit: the unit of ``total``.
        always: show the bar even when stderr is not a terminal (a long run in a log), then
            updated at most every 30 s; by default tqdm shows it only on a terminal.
    """

    def __init__(self, total: float, label: str, enabled: bool, unit: str = "sample",
                 always: bool = False):
        self.bar = None
        if enabled:
            from tqdm import tqdm

            tty = sys.stderr.isatty()
            self.bar = tqdm(total=total, desc=label, unit=unit, file=sys.stderr,
                            disable=False if always else None, leave=False,
                            mininterval=0.1 if tty else 30.0)

    def __call__(self, done: float) -> None:
        """Add ``done`` units."""
        if self.bar is not None:
            self.bar.update(done)

    def close(self) -> None:
        """Remove the bar."""
        if self.bar is not None:
            self.bar.close()
