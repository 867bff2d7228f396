"""The compiled kernel ``noc._kernel`` and the calls routed to it.

The kernel (C++ on Pinocchio's API, bound by Boost.Python and eigenpy to the ``pin`` wheel's
own libraries; the sources in ``cpp/``) computes per sample what the Python path computes, for
the chains and calls it covers (:func:`noc.compiled.chains.eligible`). The Python layer keeps
the API, the validation and the errors: whatever the kernel would not accept at once, it hands
back, and the call runs on the Python path. ``NOC_KERNEL`` chooses the path
(:mod:`noc.compiled.loader`; read once: :func:`reset_path` after changing it).

Modules: :mod:`~noc.compiled.loader` (the path, the import, the comparison),
:mod:`~noc.compiled.rows` (the closure rows passed to the kernel), :mod:`~noc.compiled.chains`
(the kernel of a chain), and the calls: :mod:`~noc.compiled.inverse` (inverse dynamics),
:mod:`~noc.compiled.hybrid` (inverse dynamics with idle coordinates or redundant actuation),
:mod:`~noc.compiled.noc_method` (inverse dynamics by eq. 30), :mod:`~noc.compiled.forward`
(forward dynamics and the joint-space model), :mod:`~noc.compiled.lean` (one plain sample of
each, with the least Python), :mod:`~noc.compiled.regressor` (the identification regressor),
:mod:`~noc.compiled.threads` (``NOC_KERNEL_THREADS``).
"""

from .loader import COMPARE_RTOL, agree, comparing, kernel_path, loaded_kernel, reset_path

__all__ = ["COMPARE_RTOL", "agree", "comparing", "kernel_path", "loaded_kernel", "reset_path"]
