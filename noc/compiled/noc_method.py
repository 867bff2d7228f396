"""Inverse dynamics by the paper's literal eq. 30 (``method="noc"``) on the compiled kernel.

tau_a = T^T (M t_dot + Omega M t - w_g), T = K L: the kernel computes each body's wrench at its
centre of mass in {B}, f = m (c_ddot - g) and n = I_w omega_dot + omega x (I_w omega), maps it on
the joints by the transpose of the body's twist map K_i (its centre of mass's Jacobian), and
projects the sum with L^T, body by body as the paper does (``cpp/noc_method.cpp``; no rnea). The
completion from qa, the rates and L are those of ``method="fast"`` (:mod:`noc.compiled.inverse`),
so that both methods run at the same completed configuration.
"""

from __future__ import annotations

import numpy as np

from ..model.chain import ClosedChain
from .chains import eligible, kernel_of
from .inverse import inverse_fast
from .loader import loaded_kernel

__all__ = ["inverse_noc"]


def inverse_noc(chain: ClosedChain, qa: list[np.ndarray] | np.ndarray,
                dqa: list[np.ndarray] | np.ndarray, ddqa: list[np.ndarray] | np.ndarray,
                guess: np.ndarray | None, single: bool) -> np.ndarray | None:
    """tau_a [N or N m] of validated samples by eq. 30 in the kernel, or None for Python.

    Arguments, result and None as :func:`noc.compiled.inverse.inverse_fast` ((na,) if
    ``single``, else (N, na)); only the tree's joint forces differ: K^T (M t_dot + Omega M t -
    w_g) body by body instead of rnea(q, dq, ddq).

    Raises:
        InvalidChain, KernelUnavailable: as :func:`noc.compiled.loader.loaded_kernel`.
    """
    kept = chain.__dict__.get("_compiled_kernel")
    if kept is not None and kept[0] is chain.model:
        kernel = kept[1]  # inverse_fast checks NOC_KERNEL and the chain again: once per call
    else:
        module = loaded_kernel()
        if module is None or not eligible(chain):
            return None
        kernel = kernel_of(module, chain)
    kernel.literal = True  # type: ignore[attr-defined]
    try:
        return inverse_fast(chain, qa, dqa, ddqa, guess, single)
    finally:
        kernel.literal = False  # type: ignore[attr-defined]
