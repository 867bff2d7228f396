"""The lean one-sample entries: one plain sample to the kernel with the least Python.

:func:`noc.inverse_dynamics` (both methods), :func:`noc.forward_dynamics` (both methods) and
:func:`noc.joint_space_model` first try these entries with their raw arguments. One sample of
plain inputs (qa and the other vectors native float64 arrays of shape (na,), ``q_guess`` None
or a float64 array (nq,); no friction, idle velocities or weights) goes straight to the
kernel: this module checks what the kernel cannot (the types and shapes, and qa's finiteness,
which the closed form reads), and the kernel checks the sizes and hands back anything the
Python path would refuse or warn about (a vector that is not finite gives a result that is
not: handed back; a guess that is not finite, cannot be normalised or does not close is
handed back before the tracking). Every other input, chain or outcome gives None, and the
caller then validates in full and runs the batch entries of :mod:`noc.compiled.inverse` and
:mod:`noc.compiled.forward` or the Python path, which give the same errors and warnings.
Each call is independent: nothing of the previous sample is reused, only the chain's kernel
and its sizes, kept on the chain per ``chain.model`` (:func:`_plan`).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import NocError
from ..model.chain import ClosedChain
from .chains import eligible, kernel_of, start_q
from .forward import FORWARD_FAST, FORWARD_NOC, JOINT_SPACE
from .inverse import FLOAT64
from .loader import loaded_kernel

__all__ = ["forward_lean", "inverse_lean", "inverse_noc_lean", "joint_space_lean"]

#: the ``op`` of :func:`_lean` for the inverse dynamics (the others are the kernel's
#: dynamics operations FORWARD_FAST, FORWARD_NOC, JOINT_SPACE)
INVERSE = -1


def _plan(chain: ClosedChain) -> tuple | None:
    """(model, kernel, (na,), (nq,), KernelFallback, native) of a covered chain, or None.

    ``native``: the kernel has the completion's compiled closed form. Kept on the chain per
    ``chain.model`` once :func:`eligible` holds (it then holds for good: the mobility has
    been counted), so that the next lean calls look it up.
    """
    module = loaded_kernel()
    if module is None or not eligible(chain):
        return None
    kernel = kernel_of(module, chain)
    plan = (chain.model, kernel, (len(chain.idx_a),), (chain.model.nq,),
            module.KernelFallback, kernel.native)  # type: ignore[attr-defined]
    chain.__dict__["_lean_plan"] = plan
    return plan


def _lean(chain: object, qa: object, v1: object, v2: object, q_guess: object, op: int,
          literal: bool = False) -> object:
    """One plain sample by the kernel, or None.

    ``op``: :data:`INVERSE` (v1, v2 = dqa, ddqa; the result tau_a) or one of the kernel's
    dynamics operations (v1, v2 = dqa, tau_a; the result the kernel's row). The sample is
    completed by the chain's closed form (the compiled one in the kernel if the completion
    has ``native``, else the Python one, whose q the kernel checks and normalises), from
    ``q_guess`` (normalised and checked to close by the kernel's ``guess_start``: one that
    does not close is handed back, and the full way projects it), or from the reference pose.
    For plain inputs (qa and the vectors v1 and v2 native float64 arrays of shape (na,), qa
    finite; a call of two vectors passes its second one twice) on a chain the kernel covers
    (:func:`eligible`); None otherwise, or if the kernel hands the sample back. ``literal``:
    the tree's forces by eq. 30 (``method="noc"``).
    """
    plan = getattr(chain, "__dict__", {}).get("_lean_plan")
    if plan is not None and plan[0] is not chain.model:  # type: ignore[attr-defined]
        plan = None  # a new model: a new kernel
    if plan is None and not isinstance(chain, ClosedChain):
        return None
    na = plan[2] if plan is not None else (len(chain.idx_a),)  # type: ignore[attr-defined]
    if not (type(qa) is np.ndarray and qa.dtype is FLOAT64 and qa.shape == na
            and type(v1) is np.ndarray and v1.dtype is FLOAT64 and v1.shape == na
            and type(v2) is np.ndarray and v2.dtype is FLOAT64 and v2.shape == na
            and math.isfinite(sum(qa.tolist()))):  # NaN or inf in qa (or a sum that
        return None                                   # overflows: then the full way)
    if loaded_kernel() is None:  # NOC_KERNEL=python, or no kernel
        return None
    if plan is None:
        plan = _plan(chain)  # type: ignore[arg-type]
        if plan is None:
            return None
    _, kernel, _, nq, fallback, native = plan
    if q_guess is not None and not (type(q_guess) is np.ndarray and q_guess.dtype is FLOAT64
                                    and q_guess.shape == nq):
        return None
    if literal:
        kernel.literal = True  # type: ignore[attr-defined]
    try:
        return _run(chain, kernel, native, qa, v1, v2, q_guess, op)
    except (NocError, fallback):
        return None
    finally:
        if literal:
            kernel.literal = False  # type: ignore[attr-defined]


def _run(chain, kernel, native: bool, qa, v1, v2, q_guess, op: int) -> object:
    """The kernel's call of :func:`_lean` (its arguments checked there)."""
    completion = chain.completion
    inverse = op == INVERSE
    if q_guess is None and completion is not None:
        if native:  # the compiled closed form, in the kernel
            return kernel.inverse_native(qa, v1, v2, chain._accepted) if inverse else \
                kernel.dynamics_native(op, qa, v1, v2, chain._accepted)
        q = completion(qa)
        if type(q) is not np.ndarray or q.dtype is not FLOAT64:
            q = chain._closed_form(qa)  # its checks, its errors
        return kernel.inverse_lean(q, v1, v2, chain._accepted) if inverse else \
            kernel.dynamics_lean(op, q, v1, v2, chain._accepted)
    if q_guess is None:
        start = start_q(chain, kernel, None)
        return kernel.inverse_from(start, qa, v1, v2, True) if inverse else \
            kernel.dynamics_from(op, start, qa, v1, v2, True)
    return kernel.inverse_guess(q_guess, qa, v1, v2) if inverse else \
        kernel.dynamics_guess(op, q_guess, qa, v1, v2)


def inverse_lean(chain: object, qa: object, dqa: object, ddqa: object,
                 q_guess: object) -> np.ndarray | None:
    """tau_a (na,) [N or N m] of one plain sample (``method="fast"``), or None.

    Raises:
        InvalidChain, KernelUnavailable: as :func:`noc.compiled.loader.loaded_kernel`.
    """
    return _lean(chain, qa, dqa, ddqa, q_guess, INVERSE)  # type: ignore[return-value]


def inverse_noc_lean(chain: object, qa: object, dqa: object, ddqa: object,
                     q_guess: object) -> np.ndarray | None:
    """tau_a (na,) of one plain sample by eq. 30 (``method="noc"``), or None.

    Raises:
        InvalidChain, KernelUnavailable: as :func:`noc.compiled.loader.loaded_kernel`.
    """
    return _lean(chain, qa, dqa, ddqa, q_guess, INVERSE, literal=True)  # type: ignore


def forward_lean(chain: object, qa: object, dqa: object, tau_a: object, q_guess: object,
                 method: str) -> np.ndarray | None:
    """The actuated accelerations ddqa (na,) of one plain sample, or None.

    ``method``: "fast" or "noc", as :func:`noc.forward_dynamics`.

    Raises:
        InvalidChain, KernelUnavailable: as :func:`noc.compiled.loader.loaded_kernel`.
    """
    op = FORWARD_FAST if method == "fast" else FORWARD_NOC
    return _lean(chain, qa, dqa, tau_a, q_guess, op)  # type: ignore[return-value]


def joint_space_lean(chain: object, qa: object, dqa: object, q_guess: object
                     ) -> tuple[np.ndarray, ...] | None:
    """The joint-space model of one plain sample, or None.

    I (na, na), C (na, na), tau_g (na,), q (nq,), dq (nv,): views of the kernel's row.

    Raises:
        InvalidChain, KernelUnavailable: as :func:`noc.compiled.loader.loaded_kernel`.
    """
    out = _lean(chain, qa, dqa, dqa, q_guess, JOINT_SPACE)
    if out is None:
        return None
    na, nq = len(dqa), chain.model.nq  # type: ignore[arg-type, attr-defined]
    n2 = na * na
    return (out[:n2].reshape(na, na), out[n2:2 * n2].reshape(na, na),  # type: ignore[index]
            out[2 * n2:2 * n2 + na], out[2 * n2 + na:2 * n2 + na + nq],  # type: ignore[index]
            out[2 * n2 + na + nq:])  # type: ignore[index]
