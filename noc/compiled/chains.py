"""The kernel of a chain: which chains it covers, and the ChainKernel built and kept per chain.

A ``ChainKernel`` (``cpp/kernel.hpp``) is built once per chain and per ``chain.model`` object
and kept on the chain. It holds a reference to the model, not a copy: edits of its inertias,
gravity or joint placements reach it as they reach the Python path (the closures' frames are
read once, as the chain's own constraint models are).
"""

from __future__ import annotations

import numpy as np

from ..errors import InvalidChain
from ..model.chain import ClosedChain
from ..model.tracking import NEAR_SINGULAR, _block, start_of
from .rows import rows_spec
from .threads import kernel_threads

__all__ = ["eligible", "kernel_of", "mode_rows", "start_q", "threaded"]


def eligible(chain: ClosedChain) -> bool:
    """A chain the kernel computes: any closure kinds and couplings, dof = na counted, no idle.

    (The closure rows of every kind of :data:`noc.CLOSURE_KINDS` and of the joint couplings
    are in the kernel: ``cpp/rows.cpp``, ``cpp/rows_kinds.cpp``.)
    """
    return (chain.nc > 0 and chain._idle is None
            and not chain._count_pending and chain.nc >= len(chain.idx_u))


def mode_rows(chain: ClosedChain) -> np.ndarray:
    """The rows of Phi (nu,) whose block of Phi_u decides the assembly mode, as floats."""
    nu = len(chain.idx_u)
    flat = _block(chain).reshape(nu, nu)[:, 0] if nu else np.zeros(0, dtype=int)
    return (flat // chain.nv).astype(float)


def kernel_of(module: object, chain: ClosedChain) -> object:
    """The chain's kernel with its work arrays, built once per ``chain.model`` and kept.

    The kernel holds a reference to the model, not a copy: edits of its inertias, gravity or
    joint placements reach it as they reach the Python path (the closures' frames are read
    once, as the chain's own anchor constraints are). Its batches of independent samples get
    the threads of NOC_KERNEL_THREADS when they are called (:func:`threaded`).
    """
    model = chain.model
    kept = chain.__dict__.get("_compiled_kernel")
    kernel = None if kept is None or kept[0] is not model else kept[1]
    if kernel is None:
        kernel = module.ChainKernel(  # type: ignore[attr-defined]
            model, rows_spec(chain), np.asarray(chain.idx_a, dtype=float),
            np.asarray(chain.idx_u, dtype=float), np.asarray(chain.idx_qa, dtype=float),
            mode_rows(chain), chain.tol, chain.max_iter, 0.9 * NEAR_SINGULAR)
        native = getattr(chain.completion, "native", None)
        if native is not None:  # a compiled closed form (noc.Completion)
            address, context, owner = _native_form(native)
            kernel.set_native(address, context, owner)  # type: ignore[attr-defined]
        # the kernel reads this very model (a new chain.model builds a new kernel)
        chain.__dict__["_compiled_kernel"] = (model, kernel)
    return kernel


def _native_form(native: object) -> tuple[int, np.ndarray, object]:
    """A completion's ``native`` checked: (address, context, owner), as noc.Completion says.

    Raises:
        InvalidChain: not a tuple of a positive function address (an int), a finite 1-D
            float context and the object that owns the code.
    """
    want = ("a tuple (address of `long long f(const double *qa, double *q, const double "
            "*context)`, a 1-D float64 context, the object that owns the code), or no "
            "`native` attribute")
    if not (isinstance(native, tuple) and len(native) == 3):
        raise InvalidChain(f"the completion's native form is {type(native).__name__}; "
                           f"expected {want}")
    address, context, owner = native
    if isinstance(address, bool) or not isinstance(address, int | np.integer) or address <= 0:
        raise InvalidChain(f"the completion's native address is {address!r}; expected {want}")
    try:
        context = np.ascontiguousarray(context, dtype=float)
    except (TypeError, ValueError):
        context = None
    if context is None or context.ndim != 1 or not np.all(np.isfinite(context)):
        raise InvalidChain(f"the completion's native context is not a finite 1-D float "
                           f"vector; expected {want}")
    return int(address), context, owner


def start_q(chain: ClosedChain, kernel: object, guess: np.ndarray | None) -> np.ndarray:
    """The closed start (nq,) of a completion by the kernel.

    The chain's reference pose without a guess; a guess (nq,) as it is if it closes (checked
    by the kernel), else projected onto the closures (:func:`noc.model.tracking.start_of`).
    """
    if guess is None:
        return chain.reference_start.q
    start = chain._normalized(guess, "q_guess")
    if not kernel.closes(start):  # type: ignore[attr-defined]
        start = start_of(chain, start).q
    return start


def threaded(kernel: object) -> object:
    """The kernel, its batches of independent samples given NOC_KERNEL_THREADS's threads.

    Read at each such batch (not at one sample, which has no threads to use).

    Raises:
        InvalidChain: NOC_KERNEL_THREADS holds a value that is not a thread count.
    """
    kernel.threads = kernel_threads()  # type: ignore[attr-defined]
    return kernel
