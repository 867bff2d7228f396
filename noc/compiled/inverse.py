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
from ..model.tracking import start_of
from .chains import eligible, kernel_of
from .loader import loaded_kernel

__all__ = ["inverse_fast"]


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
