"""Which path runs: the compiled kernel ``noc._kernel`` or the Python path, and the comparison.

The environment variable ``NOC_KERNEL`` chooses the path: ``auto`` (the default: the
compiled kernel where it applies and loads, else Python), ``compiled`` (the kernel must load:
else :class:`~noc.errors.KernelUnavailable`), ``python`` (never the kernel), ``compare``
(the kernel must load; every call it covers runs on both paths, returns the Python result
and raises :class:`~noc.errors.KernelMismatch` if the two differ by more than
:data:`COMPARE_RTOL` relative: the test suite runs this way). When it cannot load (not built,
or built against another ``pin``), ``auto`` gives one :class:`~noc.errors.KernelWarning`
that names the cause and runs the Python path.
"""

from __future__ import annotations

import importlib
import os
import warnings

import numpy as np
import pinocchio as pin

from ..errors import InvalidChain, KernelMismatch, KernelUnavailable, KernelWarning, shown

__all__ = ["COMPARE_FLOOR", "COMPARE_RTOL", "PATHS", "agree", "comparing", "kernel_path",
           "loaded_kernel", "reset_path"]

#: the values of NOC_KERNEL
PATHS = ("auto", "compiled", "python", "compare")

#: NOC_KERNEL=compare: the largest difference allowed between the paths, relative to the
#: largest absolute entry of the two results (plus :data:`COMPARE_FLOOR`)
COMPARE_RTOL = 1e-10
#: the absolute floor of the comparison, for results that are zero to rounding
COMPARE_FLOOR = 1e-13


_module: object = None
_cause: str | None = None
_warned = False
_path: str | None = None  # NOC_KERNEL as last read (reset_path() reads it again)


def kernel_path() -> str:
    """The path NOC_KERNEL asks for: ``"auto"``, ``"compiled"``, ``"python"`` or ``"compare"``.

    The variable is read at the first call and the value kept (reading the environment costs
    about a tenth of a compiled sample): after changing NOC_KERNEL in a running process, call
    :func:`reset_path`.

    Raises:
        InvalidChain: NOC_KERNEL holds another value.
    """
    global _path
    if _path is None:
        value = os.environ.get("NOC_KERNEL", "auto").strip().lower() or "auto"
        if value not in PATHS:
            raise InvalidChain(f"NOC_KERNEL must be auto, compiled, python or compare; got "
                               f"{shown(os.environ.get('NOC_KERNEL'))}: set one of these or "
                               "unset it")
        _path = value
    return _path


def reset_path() -> None:
    """Forget the NOC_KERNEL read by :func:`kernel_path`: the next call reads it again."""
    global _path
    _path = None


def _kernel_module() -> object:
    """The extension noc._kernel itself (ImportError if it is not built)."""
    return importlib.import_module("noc._kernel")


def _load() -> tuple[object, str | None]:
    """The module noc._kernel, or None and the cause (imported once)."""
    global _module, _cause
    if _module is None and _cause is None:
        try:
            _kernel = _kernel_module()
        except ImportError as exc:
            _cause = (f"noc._kernel is not built or does not load ({exc}); reinstall with "
                      "a C++17 compiler: pip install .")
        else:
            built = getattr(_kernel, "PINOCCHIO_VERSION", "unknown")
            if built != pin.__version__:
                _cause = (f"noc._kernel was built against pin {built} but pin "
                          f"{pin.__version__} is installed; reinstall (pip install .) or "
                          f"install pin=={built}")
            else:
                _module = _kernel
    return _module, _cause


def loaded_kernel() -> object:
    """The kernel module if NOC_KERNEL lets it run and it loads, else None.

    Raises:
        InvalidChain: NOC_KERNEL holds an unknown value.
        KernelUnavailable: NOC_KERNEL=compiled and the kernel does not load (why).
    """
    global _warned
    if _module is not None and _path is not None and _path != "python":
        return _module  # the common case, in two tests
    path = kernel_path()
    if path == "python":
        return None
    module, cause = _load()
    if module is not None:
        return module
    if path in ("compiled", "compare"):
        raise KernelUnavailable(cause or "unknown cause", path)
    if not _warned:
        _warned = True
        warnings.warn(KernelWarning(f"the Python path runs: {cause}"), stacklevel=4)
    return None


def comparing() -> bool:
    """Whether NOC_KERNEL=compare: the covered calls run on both paths and are compared."""
    return (_path or kernel_path()) == "compare"


def agree(call: str, compiled: dict[str, np.ndarray], python: dict[str, np.ndarray]) -> None:
    """Raise :class:`~noc.errors.KernelMismatch` unless both paths gave the same numbers.

    ``compiled``, ``python``: the results by name (arrays of equal shapes). Each pair must
    agree to :data:`COMPARE_RTOL` times the largest absolute entry of the two, plus
    :data:`COMPARE_FLOOR`.
    """
    for name, p in python.items():
        p = np.asarray(p, dtype=float)
        c = np.asarray(compiled[name], dtype=float)
        if c.shape != p.shape:
            raise KernelMismatch(f"{call}: {name} has shape {c.shape} on the compiled path and "
                                 f"{p.shape} on the Python path")
        if p.size == 0:
            continue
        scale = max(float(np.max(np.abs(p))), float(np.max(np.abs(c))))
        gap = float(np.max(np.abs(c - p))) if np.all(np.isfinite(c)) else float("inf")
        allowed = COMPARE_RTOL * scale + COMPARE_FLOOR
        if not gap <= allowed:
            raise KernelMismatch(
                f"{call}: {name} differs between the compiled and the Python path by "
                f"{gap:.3g} (allowed {allowed:.3g}: {COMPARE_RTOL:g} of {scale:.3g}); a bug "
                "of noc: report it with the chain, and set NOC_KERNEL=python meanwhile")
