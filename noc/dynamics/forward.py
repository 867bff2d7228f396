"""Forward dynamics of a closed chain: eq. 33 solved for the actuated accelerations.

I ddqa = tau_a - b, with I = L^T crba L and the bias b (the actuator forces at ddqa = 0) from
rnea (``method="fast"``), or I, C, tau_g of the joint-space model (``method="noc"``); both by
Cholesky (:func:`noc._linalg.spd_solve`).

Chains with idle coordinates or redundant actuation (:mod:`noc.model.idle`): the constrained
dynamics on null(Phi), ddq = ddq_p + B y with (B^T M B) y = B^T (S^T tau_a - tau_f - M ddq_p - h)
(:mod:`noc.sample.hybrid`): the idle coordinates move freely with no force on them, and any
tau_a of a redundantly actuated chain is accepted (its internal forces move nothing).
"""

from __future__ import annotations

import numpy as np

from .._linalg import spd_solve
from ..compiled import agree, comparing
from ..compiled.forward import forward_fast
from ..compiled.lean import forward_lean
from ..model.chain import ClosedChain
from ..sample.state import State
from ..validation import check_result
from .friction import Friction
from .samples import Method, checked, for_each_sample, general_inputs

__all__ = ["forward_dynamics"]


def forward_dynamics(chain: ClosedChain, qa: np.ndarray, dqa: np.ndarray, tau_a: np.ndarray,
                     *, method: Method = "fast", friction: Friction | None = None,
                     q_guess: np.ndarray | None = None,
                     dq_idle: np.ndarray | None = None) -> np.ndarray:
    """Actuated accelerations under given actuator forces (eq. 33 solved for ddqa).

    ``method="fast"``: I = L^T crba L and the bias b = tau_a(ddqa = 0) from rnea;
    ``method="noc"``: I, C, tau_g of :func:`joint_space_model`. Both solve
    I ddqa = tau_a - b by Cholesky. Without friction, on a chain the compiled kernel covers,
    the samples run in C++ (:mod:`noc.compiled.forward`; ``NOC_KERNEL`` chooses the path).

    Args:
        chain: the closed chain.
        qa, dqa: actuated positions and velocities, (na,) or (N, na).
        tau_a: actuator forces, same shape [N or N m].
        method, friction, q_guess, dq_idle: as in :func:`inverse_dynamics`. Chains with idle
            coordinates or redundant actuation use the constrained dynamics (module notes)
            whatever the method.

    Returns:
        ddqa, (na,) or (N, na).

    Raises:
        InvalidChain, ShapeError, NotConverged, SingularConfiguration: as
            :func:`inverse_dynamics`; also SingularConfiguration if the generalized inertia I
            is not positive definite.
    """
    # one plain sample: the lean compiled entry (None for anything else)
    fast = forward_lean(chain, qa, dqa, tau_a, q_guess, method) if (
        friction is None and dq_idle is None and method in ("fast", "noc")) else None
    if fast is not None and not comparing():
        return fast
    (qa_b, dqa_b, tau_b), single, guess, fric = checked(
        chain, {"qa": qa, "dqa": dqa, "tau_a": tau_a}, q_guess, method, friction)
    out = np.empty((len(qa_b), chain.na))
    idle_b = general_inputs(chain, len(qa_b), dq_idle, None)[0]
    if chain._count_pending and guess is None and chain.completion is None:
        chain._counted()  # the reference is closed for the first sample anyway
    general = chain._idle is not None
    if fast is None and fric is None and dq_idle is None and not general:  # the kernel
        fast = forward_fast(chain, qa_b, dqa_b, tau_b, guess, single, method)
        if fast is not None and not comparing():
            return fast

    def step(k: int, s: State) -> tuple[np.ndarray, ...]:
        tau_f = None if fric is None else fric(s.dq)
        if chain._idle is not None:
            out[k] = s.forward_dynamics(tau_b[k], tau_f)
            return (out[k],)
        if method == "fast":
            bias = s.bias(tau_f)  # tau_a at ddqa = 0 (the state has ddqa = 0)
            inertia = s.generalized_inertia()  # symmetric
        else:
            inertia, coriolis, tau_g = s.joint_space_model()
            bias = coriolis @ dqa_b[k] - tau_g
            if tau_f is not None:
                bias = bias + s.L.T @ tau_f
        rhs = tau_b[k] - bias
        check_result((rhs,), "qa, dqa, tau_a", None)
        out[k] = spd_solve(inertia, rhs, s.q, symmetric=True)
        return (out[k],)

    # the fast bias needs ddq at ddqa = 0; the joint-space route needs no ddq
    zero = np.zeros((len(qa_b), chain.na)) if method == "fast" and not general else None
    for_each_sample(chain, qa_b, dqa_b, zero, guess, single, "qa, dqa, tau_a", step,
                    dq_idle=idle_b, general=True)
    result = out[0] if single else out
    if fast is not None:  # NOC_KERNEL=compare
        agree("noc.forward_dynamics", {"ddqa": fast}, {"ddqa": result})
    return result
