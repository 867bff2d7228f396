"""The threads of the kernel's batches of independent samples: ``NOC_KERNEL_THREADS``.

A batch whose samples do not depend on one another (a chain with a closed form and no
``q_guess``: :func:`noc.inverse_dynamics` and :func:`noc.forward_dynamics` with either method,
:func:`noc.joint_space_model` and :func:`noc.regressor`) may run on several threads inside the
kernel. ``NOC_KERNEL_THREADS`` says how many: ``1`` (the
default: the calling thread only), a whole number up to :data:`MAX_THREADS`, or ``0`` or
``auto`` for the number of cores this process may use. Each thread gets a contiguous block of
at least 32 samples (a smaller batch runs on fewer threads) and its own copy of the kernel's
work arrays; the GIL is released meanwhile. The numbers are identical to one thread's. A
motion (a batch tracked from a guess) runs on one thread: each sample starts from the last.
Sweeps of many batches parallelise across processes (Dask) instead. The variable is read at
every such batch that reaches the kernel (a bad value is then refused with
:class:`~noc.errors.InvalidChain`); one sample, a motion and the Python path do not read it.
"""

from __future__ import annotations

import os

from ..errors import InvalidChain, shown

__all__ = ["ENV", "MAX_THREADS", "kernel_threads"]

#: the environment variable
ENV = "NOC_KERNEL_THREADS"
#: the most threads a batch may be given
MAX_THREADS = 256

_parsed: tuple[str | None, int] = (None, 1)


def _cores() -> int:
    """The cores this process may run on (its CPU affinity where the system has one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def kernel_threads() -> int:
    """The threads a batch of independent samples may use, from NOC_KERNEL_THREADS (>= 1).

    Raises:
        InvalidChain: NOC_KERNEL_THREADS is not a whole number from 0 to :data:`MAX_THREADS`
            nor ``auto``.
    """
    global _parsed
    raw = os.environ.get(ENV)
    if raw == _parsed[0]:
        return _parsed[1]
    value = (raw or "1").strip().lower() or "1"
    if value in ("0", "auto"):
        n = _cores()
    elif value.isdecimal() and 1 <= int(value) <= MAX_THREADS:
        n = int(value)
    else:
        raise InvalidChain(f"{ENV} must be a whole number from 1 to {MAX_THREADS}, or 0 or "
                           f"auto (the number of cores); got {shown(raw)}: set one of these "
                           "or unset it (one thread)")
    _parsed = (raw, n)
    return n
