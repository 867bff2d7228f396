"""SIGTERM and SIGHUP end a command as Ctrl-C does, so that its temporary files are removed.

Both command lines, ``noc`` and ``psp3``, run their commands inside
:func:`terminate_as_interrupt` and report :class:`Terminated` as one line with exit status
143 (128 + SIGTERM), Ctrl-C with 130.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

__all__ = ["INTERRUPTED", "TERMINATED", "Terminated", "terminate_as_interrupt"]

#: Exit statuses after Ctrl-C and after SIGTERM or SIGHUP.
INTERRUPTED = 130
TERMINATED = 143


class Terminated(BaseException):
    """SIGTERM or SIGHUP arrived: the command stops as after Ctrl-C (exit status 143)."""


@contextlib.contextmanager
def terminate_as_interrupt(raise_: type[BaseException] = Terminated) -> Iterator[None]:
    """Turn SIGTERM and SIGHUP into an exception while a command runs.

    The exception (:class:`Terminated` by default; a live viewer asks for
    ``KeyboardInterrupt``, so that it stops as after Ctrl-C) unwinds the command, so the
    ``finally`` blocks run: temporary output files are removed, servers stopped. In a thread
    other than the main one (where signals cannot be handled) nothing changes.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, frame: object) -> None:
        raise raise_()

    names = [n for n in ("SIGTERM", "SIGHUP") if hasattr(signal, n)]
    previous = {n: signal.signal(getattr(signal, n), handler) for n in names}
    try:
        yield
    finally:
        for n, old in previous.items():
            signal.signal(getattr(signal, n), old)
