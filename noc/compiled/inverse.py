"""The inverse dynamics (method ``fast``) on the compiled kernel.

The kernel computes the per-sample inverse dynamics ``method="fast"`` (eq. 27, 29:
tau_a = L^T rnea(q, dq, ddq)) and the completion from qa (the predictor-corrector of
:mod:`noc.model.tracking`) inside one batch loop in C++ with the chain's preallocated work
arrays. Whatever the kernel would not accept at once (a step of the tracking to subdivide, a
near-singular Phi_u, an overflow, a closure that does not close), it hands back, and the call
runs on the Python path, which reports or handles it.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..errors import NocError
from ..model.chain import ClosedChain
from .chains import eligible, kernel_of, start_q, threaded
from .loader import loaded_kernel

__all__ = ["closed_configuration", "closed_configurations", "inverse_fast"]


#: the native float64 dtype (a singleton: ``is`` costs a tenth of ``==``)
FLOAT64 = np.dtype(np.float64)


def _closed_batch(chain: ClosedChain, qa: np.ndarray) -> np.ndarray | None:
    """Q (N, nq) by the completion's compiled or vectorised form, or None.

    The compiled one (``completion.native``) runs in the kernel, row by row; a row it
    declines, or one that is not on the manifold, gives None (the rows are then completed one
    by one in Python, with their own errors). Else ``completion.batch``, for a float64 result
    of the right shape; on a manifold (nq > nv) every row must be normalised to 1e-10, as
    ``ClosedChain._closed_form`` requires of one q, and is then normalised, in one kernel call
    (None, and the rows one by one with their own error, if not). The kernel then checks
    every row's closure residual (and hands back one that does not close, or is not finite).
    """
    module = loaded_kernel()
    kernel = kernel_of(module, chain)
    if kernel.native:  # type: ignore[attr-defined]
        try:
            Q = kernel.native_rows(np.asarray(qa, dtype=float))  # type: ignore[attr-defined]
        except module.KernelFallback:  # type: ignore[attr-defined]
            return None
        return np.reshape(Q, (len(qa), chain.nq))  # eigenpy gives one row as (nq,)
    batch = getattr(chain.completion, "batch", None)
    if batch is None:
        return None
    Q = batch(np.asarray(qa, dtype=float))
    if type(Q) is not np.ndarray or Q.dtype is not FLOAT64 or Q.shape != (len(qa), chain.nq):
        return None
    if not chain._flat:
        try:
            Q = kernel.normalized_rows(Q)  # type: ignore[attr-defined]
        except module.KernelFallback:  # type: ignore[attr-defined]
            return None
        Q = np.reshape(Q, (len(qa), chain.nq))  # eigenpy gives one row as (nq,)
    return Q


def closed_configuration(chain: ClosedChain, qa: np.ndarray) -> np.ndarray:
    """Q (nq,): the chain's closed form at validated qa (na,), normalised on a manifold.

    Raises:
        NocError: as ``ClosedChain._closed_form`` (a closed form that fails or is malformed).
    """
    q = chain._closed_form(qa)
    return q if chain._flat else pin.normalize(chain.model, q)


def closed_configurations(chain: ClosedChain, qa: list[np.ndarray] | np.ndarray) -> np.ndarray:
    """Q (N, nq): the chain's closed form at each row of validated qa (N, na).

    By the completion's vectorised form where it has one (:func:`_closed_batch`), else row by
    row (normalised on a manifold). The kernel checks each row's closure residual.

    Raises:
        NocError: as ``ClosedChain._closed_form`` (a closed form that fails or is malformed).
    """
    Q = _closed_batch(chain, qa)
    if Q is None:
        Q = np.empty((len(qa), chain.nq))
        for k, row in enumerate(qa):
            Q[k] = closed_configuration(chain, row)
    return Q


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
    if module is None or not eligible(chain) or (guess is not None and guess.ndim != 1):
        return None
    kernel = kernel_of(module, chain)
    if not single:
        threaded(kernel)  # outside the try: a bad NOC_KERNEL_THREADS is the caller's error
    try:
        if guess is None and chain.completion is not None:
            # a closed form that does not close is handed back (Python reports it)
            if single:
                return kernel.inverse_closed_checked(  # type: ignore[attr-defined]
                    closed_configuration(chain, qa[0]), dqa[0], ddqa[0], chain._accepted)
            Q = closed_configurations(chain, qa)
            tau = kernel.inverse_closed_batch(  # type: ignore[attr-defined]
                Q, np.asarray(dqa, dtype=float), np.asarray(ddqa, dtype=float),
                chain._accepted)
        else:
            start = start_q(chain, kernel, guess)
            if single:
                return kernel.inverse_from(  # type: ignore[attr-defined]
                    start, qa[0], dqa[0], ddqa[0], True)
            tau = kernel.inverse_motion(  # type: ignore[attr-defined]
                start, *(np.asarray(x, dtype=float) for x in (qa, dqa, ddqa)), True)
    except (NocError, module.KernelFallback):  # type: ignore[attr-defined]
        return None
    # eigenpy gives a (1, na) result as (na,)
    return np.reshape(tau, (len(qa), chain.na))
