"""The identification regressor Y_a = L^T Y_tree on the compiled kernel.

Per sample the kernel completes the state as ``method="fast"`` does (:mod:`noc.compiled.inverse`:
the closed form checked, or the tracking from a start), then calls Pinocchio's
``computeJointTorqueRegressor`` at (q, dq, ddq) and projects its rows with L^T
(``cpp/regressor.cpp``). The friction columns are not the kernel's: the caller appends them
(:func:`noc.identification.regressor.regressor_batch`).
"""

from __future__ import annotations

import numpy as np

from ..errors import NocError
from ..model.chain import ClosedChain
from .chains import eligible, kernel_of, start_q, threaded
from .inverse import closed_configurations
from .loader import loaded_kernel

__all__ = ["regressor_fast"]


def regressor_fast(chain: ClosedChain, qa: list[np.ndarray] | np.ndarray,
                   dqa: list[np.ndarray] | np.ndarray, ddqa: list[np.ndarray] | np.ndarray,
                   guess: np.ndarray | None) -> np.ndarray | None:
    """Y_a of validated samples without friction columns, (N, na, 10 n_bodies), or None.

    qa, dqa, ddqa: (N, na) (or lists of N vectors), validated; ``guess`` None or (nq,), as
    :func:`noc.identification.regressor.regressor_batch` takes them (a batch from a guess is a
    motion, as in :func:`noc.inverse_dynamics`; a chain with a closed form and no guess uses it
    at every sample). None when the kernel does not run (NOC_KERNEL, not loaded, a chain or
    call it does not cover, or a sample it hands back): the caller then runs the Python path.

    Raises:
        InvalidChain, KernelUnavailable: as :func:`noc.compiled.loader.loaded_kernel`.
    """
    module = loaded_kernel()
    if module is None or not eligible(chain) or (guess is not None and guess.ndim != 1):
        return None
    kernel = threaded(kernel_of(module, chain))  # a bad NOC_KERNEL_THREADS: the caller's error
    arrays = [np.asarray(x, dtype=float).reshape(len(qa), chain.na) for x in (qa, dqa, ddqa)]
    try:
        if guess is None and chain.completion is not None:
            Y = kernel.regressor_closed_batch(  # type: ignore[attr-defined]
                closed_configurations(chain, arrays[0]), arrays[1], arrays[2], chain._accepted)
        else:
            start = start_q(chain, kernel, guess)
            Y = kernel.regressor_motion(start, *arrays, True)  # type: ignore[attr-defined]
    except (NocError, module.KernelFallback):  # type: ignore[attr-defined]
        return None
    # the kernel gives (p, N na), Y_a^T side by side (each sample's columns contiguous)
    return np.reshape(np.reshape(Y, (-1, len(qa) * chain.na)).T, (len(qa), chain.na, -1))
