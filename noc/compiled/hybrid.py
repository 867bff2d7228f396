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

Redundant actuation (``chain.internal_forces`` > 0, no idle coordinate): the completion runs
on a second kernel, that of the chain's driven view (:mod:`noc.model.driven`: the driving
actuated joints held, the others solved with the passive ones and checked against the given
qa), and the kernel of the chain checks that the given dqa, ddqa keep the closures and solves
(S B)^T tau_a = B^T w for the least (weighted) norm tau_a. Inputs that may be inconsistent
are handed back, so that :class:`~noc.errors.InconsistentActuation` comes from the Python path
with its message.

Not covered (the Python path runs): idle coordinates and redundant actuation together, the
closure kinds other than points and welds, friction, ``method="noc"``, independent guesses
(N, nq), and a chain with a closed form called without a guess.
"""

from __future__ import annotations

import numpy as np

from ..errors import NocError
from ..model.chain import ClosedChain
from ..model.driven import driven
from ..model.tracking import NEAR_SINGULAR, _reduced
from .chains import mode_rows, start_q
from .loader import loaded_kernel
from .rows import rows_spec

__all__ = ["hybrid_eligible", "hybrid_kernel_of", "hybrid_spec", "inverse_hybrid",
           "redundant_eligible", "redundant_kernels_of"]


def hybrid_eligible(chain: ClosedChain) -> bool:
    """A chain with idle coordinates that the kernel computes (points and welds, counted)."""
    analysis = chain._idle
    return (analysis is not None and bool(analysis.idle) and not analysis.internal
            and chain.nc > 0 and not chain._general and not chain._count_pending
            and len(analysis.idle) < len(chain.idx_u))


def redundant_eligible(chain: ClosedChain) -> bool:
    """A redundantly actuated chain without idle coordinates that the kernel computes."""
    analysis = chain._idle
    return (analysis is not None and analysis.internal > 0 and not analysis.idle
            and chain.nc > 0 and chain.nc % 3 == 0 and chain.nc > len(chain.idx_u)
            and not chain._general and not chain._count_pending)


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


def redundant_kernels_of(module: object, chain: ClosedChain) -> tuple[object, object]:
    """The kernels of a redundantly actuated chain and of its driven view, built and kept.

    The view's kernel completes the configuration (the drivers held); the chain's computes
    the forces. Both reference the model, as :func:`noc.compiled.chains.kernel_of` does.
    """
    model = chain.model
    kept = chain.__dict__.get("_compiled_kernel")
    kernel = None if kept is None or kept[0] is not model else kept[1]
    seen = chain.__dict__.get("_compiled_view_kernel")
    view_kernel = None if seen is None or seen[0] is not model else seen[1]
    if kernel is None or view_kernel is None:
        nu, drivers = len(chain.idx_u), chain._idle.drivers
        rows, common = rows_spec(chain), (chain.tol, chain.max_iter, 0.9 * NEAR_SINGULAR)
        kernel = module.ChainKernel(  # type: ignore[attr-defined]
            model, rows, np.asarray(chain.idx_a, dtype=float),
            np.asarray(chain.idx_u, dtype=float), np.asarray(chain.idx_qa, dtype=float),
            np.arange(nu, dtype=float), *common)
        kernel.set_redundant(np.asarray(drivers, dtype=float), len(drivers))
        view = driven(chain)
        view_kernel = module.ChainKernel(  # type: ignore[attr-defined]
            model, rows, np.asarray(view.idx_a, dtype=float),
            np.asarray(view.idx_u, dtype=float), np.asarray(view.idx_qa, dtype=float),
            mode_rows(view), *common)  # type: ignore[arg-type]
        chain.__dict__["_compiled_kernel"] = (model, kernel)
        chain.__dict__["_compiled_view_kernel"] = (model, view_kernel)
    return kernel, view_kernel


def inverse_hybrid(chain: ClosedChain, qa: list[np.ndarray] | np.ndarray,
                   dqa: list[np.ndarray] | np.ndarray, ddqa: list[np.ndarray] | np.ndarray,
                   guess: np.ndarray | None, single: bool, dq_idle: np.ndarray | None = None,
                   actuator_weights: np.ndarray | None = None) -> np.ndarray | None:
    """tau_a [N or N m] of validated samples (idle coordinates, redundant actuation), or None.

    qa, dqa, ddqa: (N, na) (or lists of N vectors), validated; ``guess`` None or (nq,) (a
    batch is a motion from the guess or the reference, as
    :func:`noc.dynamics.samples.for_each_sample` takes it); ``dq_idle`` (N, ni) [rad/s] or
    None (zero idle velocity); ``actuator_weights`` (na,) positive, validated, or None (the
    least 2-norm forces of a redundantly actuated chain; no effect otherwise). Returns (na,)
    if ``single``, else (N, na); None when the kernel does not run (NOC_KERNEL, not loaded,
    a chain or call it does not cover, or a sample it hands back): the caller then runs the
    Python path.

    Raises:
        InvalidChain, KernelUnavailable: as :func:`noc.compiled.loader.loaded_kernel`.
    """
    module = loaded_kernel()
    if (module is None or (guess is not None and guess.ndim != 1)
            or (guess is None and chain.completion is not None)):
        return None
    n = len(qa)
    try:
        if redundant_eligible(chain):  # dq_idle has no effect: no idle coordinate
            kernel, view_kernel = redundant_kernels_of(module, chain)
            D = (np.ones(chain.na) if actuator_weights is None
                 else 1.0 / np.sqrt(np.asarray(actuator_weights, dtype=float)))
            tau = kernel.redundant_motion(  # type: ignore[attr-defined]
                view_kernel, start_q(chain, kernel, guess),
                *(np.asarray(x, dtype=float).reshape(n, chain.na) for x in (qa, dqa, ddqa)),
                D, True)
        elif hybrid_eligible(chain):  # actuator_weights have no effect: the forces are unique
            kernel = hybrid_kernel_of(module, chain)
            given = dq_idle is not None
            idle = np.asarray(dq_idle, dtype=float) if given else np.zeros((n, len(chain.idle)))
            start = start_q(chain, kernel, guess)
            if single:
                tau = kernel.hybrid_from(  # type: ignore[attr-defined]
                    start, qa[0], dqa[0], ddqa[0], idle[0], given, True)
            else:
                tau = kernel.hybrid_motion(  # type: ignore[attr-defined]
                    start, *(np.asarray(x, dtype=float) for x in (qa, dqa, ddqa)),
                    np.ascontiguousarray(idle), given, True)
        else:
            return None
    except (NocError, module.KernelFallback):  # type: ignore[attr-defined]
        return None
    # eigenpy gives a (1, na) result as (na,)
    return np.reshape(tau, (n, chain.na))[0] if single else np.reshape(tau, (n, chain.na))
