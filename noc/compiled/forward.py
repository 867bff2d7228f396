"""Forward dynamics and the joint-space model on the compiled kernel.

The kernel (``cpp/forward.cpp``) computes per sample, at the configuration completed as the
inverse dynamics completes it (the chain's closed form checked, or the predictor-corrector of
:mod:`noc.model.tracking` from a start), what :meth:`noc.State.forward_dynamics` and
:meth:`noc.State.joint_space_model` compute: ddqa from I ddqa = tau_a - b with
I = L^T crba L and the bias b = L^T rnea(q, dq, [0; ddq_u]) (``method="fast"``) or
b = C dqa - tau_g (``method="noc"``), and I, C, tau_g of eq. 32-33 with the same definitions
(C dqa the velocity-product term, I_dot - 2 C skew-symmetric). A batch runs in one loop in
C++. Whatever the Python path would refuse or warn about (a near-singular Phi_u, an I that is
not positive definite, an overflow, a step of the tracking to subdivide), the kernel hands
back, and the call runs on the Python path, which reports or handles it.
"""

from __future__ import annotations

import numpy as np

from ..errors import NocError
from ..model.chain import ClosedChain
from .chains import eligible, kernel_of, start_q, threaded
from .inverse import closed_configuration, closed_configurations
from .loader import loaded_kernel

__all__ = ["FORWARD_FAST", "FORWARD_NOC", "JOINT_SPACE", "forward_fast", "joint_space_arrays",
           "joint_space_fast"]

#: the kernel's operations (ChainKernel::kForwardFast, kForwardNoc, kJointSpace)
FORWARD_FAST, FORWARD_NOC, JOINT_SPACE = 0, 1, 2


def _run(chain: ClosedChain, op: int, qa: list[np.ndarray] | np.ndarray,
         dqa: list[np.ndarray] | np.ndarray, tau: list[np.ndarray] | np.ndarray,
         guess: np.ndarray | None, single: bool) -> np.ndarray | None:
    """The kernel's rows (N, width) for operation ``op``, or None for the Python path."""
    module = loaded_kernel()
    if module is None or not eligible(chain) or (
            guess is not None and guess.ndim != 1):
        return None
    kernel = kernel_of(module, chain)
    if not single and guess is None and chain.completion is not None:
        threaded(kernel)  # outside the try: a bad NOC_KERNEL_THREADS is the caller's error
    try:
        if guess is None and chain.completion is not None:
            # a closed form that does not close is handed back (Python reports it)
            if single:
                return kernel.dynamics_closed(  # type: ignore[attr-defined]
                    op, closed_configuration(chain, qa[0]), dqa[0], tau[0],
                    chain._accepted)[None]
            out = kernel.dynamics_closed_batch(  # type: ignore[attr-defined]
                op, closed_configurations(chain, qa), np.asarray(dqa, dtype=float),
                np.asarray(tau, dtype=float), chain._accepted)
        else:
            start = start_q(chain, kernel, guess)
            if single:
                return kernel.dynamics_from(  # type: ignore[attr-defined]
                    op, start, qa[0], dqa[0], tau[0], True)[None]
            out = kernel.dynamics_motion(  # type: ignore[attr-defined]
                op, start, *(np.asarray(x, dtype=float) for x in (qa, dqa, tau)), True)
    except (NocError, module.KernelFallback):  # type: ignore[attr-defined]
        return None
    # eigenpy gives a (1, width) result as (width,)
    return np.reshape(out, (len(qa), -1))


def forward_fast(chain: ClosedChain, qa: list[np.ndarray] | np.ndarray,
                 dqa: list[np.ndarray] | np.ndarray, tau_a: list[np.ndarray] | np.ndarray,
                 guess: np.ndarray | None, single: bool, method: str = "fast"
                 ) -> np.ndarray | None:
    """The actuated accelerations ddqa of validated samples by the kernel, or None.

    qa, dqa, tau_a: (N, na) (or lists of N vectors), validated; ``guess`` None or (nq,), as
    :func:`noc.dynamics.samples.for_each_sample` takes them. ``method``: ``"fast"`` (the
    rnea bias) or ``"noc"`` (the joint-space model's C dqa - tau_g), as
    :func:`noc.forward_dynamics`; no friction. Returns (na,) if ``single``, else (N, na).
    None when the kernel does not run (NOC_KERNEL, not loaded, a chain or call it does not
    cover, or a sample it hands back): the caller then runs the Python path.

    Raises:
        InvalidChain, KernelUnavailable: as :func:`noc.compiled.loader.loaded_kernel`.
    """
    op = FORWARD_FAST if method == "fast" else FORWARD_NOC
    out = _run(chain, op, qa, dqa, tau_a, guess, single)
    if out is None:
        return None
    return out[0] if single else out


def joint_space_fast(chain: ClosedChain, qa: list[np.ndarray] | np.ndarray,
                     dqa: list[np.ndarray] | np.ndarray, guess: np.ndarray | None,
                     single: bool = False) -> tuple[np.ndarray, ...] | None:
    """I (N, na, na), C (N, na, na), tau_g (N, na), q (N, nq), dq (N, nv) by the kernel.

    The joint-space model of eq. 32-33 (:func:`noc.joint_space_model`) of validated samples
    (qa, dqa (N, na) or lists of N vectors; ``guess`` None or (nq,); ``single``: one sample,
    by the kernel's one-sample entries, still with the leading axis N = 1); None when the
    kernel does not run (as :func:`forward_fast`).

    Raises:
        InvalidChain, KernelUnavailable: as :func:`noc.compiled.loader.loaded_kernel`.
    """
    out = _run(chain, JOINT_SPACE, qa, dqa, dqa, guess, single)
    return None if out is None else joint_space_arrays(chain, out)


def joint_space_arrays(chain: ClosedChain, out: np.ndarray) -> tuple[np.ndarray, ...]:
    """I (N, na, na), C (N, na, na), tau_g (N, na), q (N, nq), dq (N, nv) from kernel rows.

    The kernel's joint-space rows are (N, 2 na^2 + na + nq + nv): [I; C] row-major, tau_g, q,
    dq.
    """
    n, na, nq = len(out), chain.na, chain.nq
    n2 = na * na
    return (out[:, :n2].reshape(n, na, na), out[:, n2:2 * n2].reshape(n, na, na),
            out[:, 2 * n2:2 * n2 + na], out[:, 2 * n2 + na:2 * n2 + na + nq],
            out[:, 2 * n2 + na + nq:])
