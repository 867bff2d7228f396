"""The compiled kernel ``noc._kernel``: which path runs, and the calls routed to it.

The kernel (C++ on Pinocchio's API, bound by Boost.Python and eigenpy to the ``pin`` wheel's
own libraries; ``cpp/``) computes the per-sample inverse dynamics ``method="fast"``
(eq. 27, 29: tau_a = L^T rnea(q, dq, ddq)) of a chain whose closures are all points and welds
(dof = na, no idle coordinate; Phi_u square, or with redundant rows of full column rank
factorised as :mod:`noc._linalg` does: normal equations or QR), and the
completion from qa (the predictor-corrector of :mod:`noc.model.tracking`) inside one batch
loop in C++ with the chain's preallocated work arrays. The Python layer keeps the API, the
validation and the errors: whatever the kernel would not accept at once (a step of the
tracking to subdivide, a near-singular Phi_u, an overflow, a closure that does not close),
it hands back, and the call runs on the Python path, which reports or handles it.

The environment variable ``NOC_KERNEL`` chooses the path: ``auto`` (the default: the
compiled kernel where it applies and loads, else Python), ``compiled`` (the kernel must load:
else :class:`~noc.errors.KernelUnavailable`), ``python`` (never the kernel), ``compare``
(the kernel must load; every call it covers runs on both paths, returns the Python result
and raises :class:`~noc.errors.KernelMismatch` if the two differ by more than
:data:`COMPARE_RTOL` relative: the test suite runs this way). When it cannot
load (not built, or built against another ``pin``), ``auto`` gives one
:class:`~noc.errors.KernelWarning` that names the cause and runs the Python path.
"""

from __future__ import annotations

import importlib
import os
import warnings

import numpy as np
import pinocchio as pin

from ..errors import (
    InvalidChain,
    KernelMismatch,
    KernelUnavailable,
    KernelWarning,
    NocError,
    shown,
)
from ..model.chain import ClosedChain
from ..model.tracking import NEAR_SINGULAR, _block, start_of

__all__ = ["COMPARE_RTOL", "agree", "comparing", "inverse_fast", "kernel_path", "loaded_kernel"]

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


def kernel_path() -> str:
    """The path NOC_KERNEL asks for: ``"auto"``, ``"compiled"`` or ``"python"``.

    Raises:
        InvalidChain: NOC_KERNEL holds another value.
    """
    value = os.environ.get("NOC_KERNEL", "auto").strip().lower() or "auto"
    if value not in PATHS:
        raise InvalidChain(f"NOC_KERNEL must be auto, compiled, python or compare; got "
                           f"{shown(os.environ.get('NOC_KERNEL'))}: set one of these or unset it")
    return value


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
    return kernel_path() == "compare"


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


def _eligible(chain: ClosedChain) -> bool:
    """A chain the kernel computes: points and welds, dof = na counted, no idle coordinate."""
    return (chain.nc > 0 and not chain._general and chain._idle is None
            and not chain._count_pending and chain.nc >= len(chain.idx_u))


def mode_rows(chain: ClosedChain) -> np.ndarray:
    """The rows of Phi (nu,) whose block of Phi_u decides the assembly mode, as floats."""
    nu = len(chain.idx_u)
    flat = _block(chain).reshape(nu, nu)[:, 0] if nu else np.zeros(0, dtype=int)
    return (flat // chain.nv).astype(float)


def rows_spec(chain: ClosedChain) -> tuple[np.ndarray, ...]:
    """The closure rows as the kernel's ClosureRows reads them (``cpp/rows.cpp``).

    (closures (K, 3): weld flag, joint1, joint2; placements (8 K, 4): the homogeneous
    placements of c1 in joint1 and c2 in joint2.)
    """
    model = chain.model
    closures, placements = [], []
    for c, (f1, f2) in zip(chain.closures, chain.closure_frames, strict=True):
        F1, F2 = model.frames[f1], model.frames[f2]
        closures.append((1.0 if c.kind == "frame" else 0.0, F1.parentJoint, F2.parentJoint))
        placements += [F1.placement.homogeneous, F2.placement.homogeneous]
    return np.array(closures, dtype=float).reshape(-1, 3), np.vstack(placements)


def _kernel_of(module: object, chain: ClosedChain) -> object:
    """The chain's kernel with its work arrays, built once per ``chain.model`` and kept.

    The kernel holds a reference to the model, not a copy: edits of its inertias, gravity or
    joint placements reach it as they reach the Python path (the closures' frames are read
    once, as the chain's own anchor constraints are).
    """
    model = chain.model
    kept = chain.__dict__.get("_compiled_kernel")
    kernel = None if kept is None or kept[0] is not model else kept[1]
    if kernel is None:
        kernel = module.ChainKernel(  # type: ignore[attr-defined]
            model, rows_spec(chain), np.asarray(chain.idx_a, dtype=float),
            np.asarray(chain.idx_u, dtype=float), np.asarray(chain.idx_qa, dtype=float),
            mode_rows(chain), chain.tol, chain.max_iter, 0.9 * NEAR_SINGULAR)
        # the kernel reads this very model (a new chain.model builds a new kernel)
        chain.__dict__["_compiled_kernel"] = (model, kernel)
    return kernel


def inverse_fast(chain: ClosedChain, qa: list[np.ndarray] | np.ndarray,
                 dqa: list[np.ndarray] | np.ndarray, ddqa: list[np.ndarray] | np.ndarray,
                 guess: np.ndarray | None, single: bool) -> np.ndarray | None:
    """tau_a [N or N m] of validated samples by the kernel, or None for the Python path.

    qa, dqa, ddqa: (N, na) (or lists of N vectors), validated; ``guess`` None or (nq,), as
    :func:`noc.dynamics.samples.for_each_sample` takes them (a batch is a motion, reached
    from the guess or the reference by continuation; a chain with a closed form and no guess
    uses it at every sample). Returns (na,) if ``single``, else (N, na). None when the kernel
    does not run (NOC_KERNEL, not loaded, a chain or call it does not cover, or a sample it
    hands back): the caller then runs the Python path.

    Raises:
        InvalidChain, KernelUnavailable: as :func:`loaded_kernel`.
    """
    module = loaded_kernel()
    if module is None or not _eligible(chain) or (guess is not None and guess.ndim != 1):
        return None
    kernel = _kernel_of(module, chain)
    try:
        if guess is None and chain.completion is not None:
            # a closed form that does not close is handed back (Python reports it)
            if single:
                q = chain._closed_form(qa[0])
                if not chain._flat:
                    q = pin.normalize(chain.model, q)
                return kernel.inverse_closed_checked(  # type: ignore[attr-defined]
                    q, dqa[0], ddqa[0], chain._accepted)
            Q = np.empty((len(qa), chain.nq))
            for k, row in enumerate(qa):
                q = chain._closed_form(row)
                Q[k] = q if chain._flat else pin.normalize(chain.model, q)
            tau = kernel.inverse_closed_batch(  # type: ignore[attr-defined]
                Q, np.asarray(dqa, dtype=float), np.asarray(ddqa, dtype=float),
                chain._accepted)
        else:
            if guess is None:
                start = chain.reference_start.q
            else:  # a start that closes is taken as it is, else projected (tracking)
                start = chain._normalized(guess, "q_guess")
                if not kernel.closes(start):  # type: ignore[attr-defined]
                    start = start_of(chain, start).q
            if single:
                return kernel.inverse_from(  # type: ignore[attr-defined]
                    start, qa[0], dqa[0], ddqa[0], True)
            tau = kernel.inverse_motion(  # type: ignore[attr-defined]
                start, *(np.asarray(x, dtype=float) for x in (qa, dqa, ddqa)), True)
    except (NocError, module.KernelFallback):  # type: ignore[attr-defined]
        return None
    # eigenpy gives a (1, na) result as (na,)
    return np.reshape(tau, (len(qa), chain.na))
