"""The inverse dynamics (method ``fast``) of chains with idle coordinates on the compiled kernel.

A chain with idle spins (``chain.idle``, :mod:`noc.model.idle`) has a passive block Phi_u of
rank nu - ni. The kernel (``cpp/hybrid.cpp``) mirrors the Python path step by step: the
completion's minimum-norm Newton steps and predictor (the spins are not determined by the
closures, so the configuration reached depends on the steps taken), the signature of the
reduced block, the idle basis N from the SVD of Phi_u turned to the previous sample's (or the
reference's), dq = L dqa + N dq_idle, the hybrid acceleration (N^T M N) y = -N^T w and
tau_a = L^T (w + M N y) (:mod:`noc.sample.hybrid`). Whatever the Python path would refuse or
warn about (a near-singular Phi_u, a rank above nu - ni, a step of the completion to
subdivide, an inertia at the cut of the hybrid solve), the kernel hands back and the call
runs on the Python path, which reports it.

Not covered (the Python path runs): redundant actuation (``chain.internal_forces`` > 0), the
closure kinds other than points and welds, friction, ``method="noc"``, independent guesses
(N, nq), and a chain with a closed form called without a guess.
"""

from __future__ import annotations

import numpy as np

from ..errors import NocError
from ..model.chain import ClosedChain
from ..model.tracking import NEAR_SINGULAR, _reduced, start_of
from .loader import loaded_kernel
from .rows import rows_spec

__all__ = ["hybrid_eligible", "hybrid_kernel_of", "hybrid_spec", "inverse_hybrid"]


def hybrid_eligible(chain: ClosedChain) -> bool:
    """A chain with idle coordinates that the kernel computes (points and welds, counted)."""
    analysis = chain._idle
    return (analysis is not None and bool(analysis.idle) and not analysis.internal
            and chain.nc > 0 and not chain._general and not chain._count_pending
            and len(analysis.idle) < len(chain.idx_u))


def hybrid_spec(chain: ClosedChain) -> tuple[np.ndarray, tuple]:
    """The mode rows (nu - ni,) as floats and the kernel's idle tuple (ni, Q_ref, N_ref).

    Q_ref (nu, nu - ni): the complement of the idle directions at the reference, and the
    rows of the reduced block that decides the mode (:func:`noc.model.tracking.signature`);
    N_ref (nv, ni): the idle directions at the reference, the first sample's alignment.
    """
    analysis = chain._idle
    rows, Q = _reduced(chain, analysis)
    return (np.asarray(rows, dtype=float),
            (len(analysis.idle), np.array(Q, dtype=float), np.array(analysis.N, dtype=float)))


def hybrid_kernel_of(module: object, chain: ClosedChain) -> object:
    """The chain's kernel with its idle coordinates, built once per ``chain.model`` and kept.

    Kept where :func:`noc.compiled.chains.kernel_of` keeps a chain's kernel (a chain has one
    kernel); it references the model, as that one does.
    """
    model = chain.model
    kept = chain.__dict__.get("_compiled_kernel")
    kernel = None if kept is None or kept[0] is not model else kept[1]
    if kernel is None:
        rows, idle = hybrid_spec(chain)
        kernel = module.ChainKernel(  # type: ignore[attr-defined]
            model, rows_spec(chain), np.asarray(chain.idx_a, dtype=float),
            np.asarray(chain.idx_u, dtype=float), np.asarray(chain.idx_qa, dtype=float),
            rows, chain.tol, chain.max_iter, 0.9 * NEAR_SINGULAR, idle)
        chain.__dict__["_compiled_kernel"] = (model, kernel)
    return kernel


def inverse_hybrid(chain: ClosedChain, qa: list[np.ndarray] | np.ndarray,
                   dqa: list[np.ndarray] | np.ndarray, ddqa: list[np.ndarray] | np.ndarray,
                   guess: np.ndarray | None, single: bool, dq_idle: np.ndarray | None = None,
                   actuator_weights: np.ndarray | None = None) -> np.ndarray | None:
    """tau_a [N or N m] of validated samples of a chain with idle coordinates, or None.

    qa, dqa, ddqa: (N, na) (or lists of N vectors), validated; ``guess`` None or (nq,) (a
    batch is a motion from the guess or the reference, as
    :func:`noc.dynamics.samples.for_each_sample` takes it); ``dq_idle`` (N, ni) [rad/s] or
    None (zero idle velocity); ``actuator_weights`` have no effect without redundant
    actuation. Returns (na,) if ``single``, else (N, na); None when the kernel does not run
    (NOC_KERNEL, not loaded, a chain or call it does not cover, or a sample it hands back):
    the caller then runs the Python path.

    Raises:
        InvalidChain, KernelUnavailable: as :func:`noc.compiled.loader.loaded_kernel`.
    """
    del actuator_weights  # no redundant actuation here: the forces are unique
    module = loaded_kernel()
    if (module is None or not hybrid_eligible(chain)
            or (guess is not None and guess.ndim != 1)
            or (guess is None and chain.completion is not None)):
        return None
    kernel = hybrid_kernel_of(module, chain)
    n, ni = len(qa), len(chain.idle)
    given = dq_idle is not None
    idle = np.asarray(dq_idle, dtype=float) if given else np.zeros((n, ni))
    try:
        if guess is None:
            start = chain.reference_start.q
        else:  # a start that closes is taken as it is, else projected (tracking)
            start = chain._normalized(guess, "q_guess")
            if not kernel.closes(start):  # type: ignore[attr-defined]
                start = start_of(chain, start).q
        if single:
            tau = kernel.hybrid_from(  # type: ignore[attr-defined]
                start, qa[0], dqa[0], ddqa[0], idle[0], given, True)
        else:
            tau = kernel.hybrid_motion(  # type: ignore[attr-defined]
                start, *(np.asarray(x, dtype=float) for x in (qa, dqa, ddqa)),
                np.ascontiguousarray(idle), given, True)
    except (NocError, module.KernelFallback):  # type: ignore[attr-defined]
        return None
    # eigenpy gives a (1, na) result as (na,)
    return np.reshape(tau, (n, chain.na))[0] if single else np.reshape(tau, (n, chain.na))
