"""The joint-space model of a closed chain (eq. 32-33).

I ddqa + C dqa - tau_g = tau_a,  I = T^T M T,  C = T^T M T_dot + T^T Omega M T,
tau_g = T^T w_g.

A chain with idle coordinates (:mod:`noc.model.idle`) has the hybrid model of
:meth:`noc.State.joint_space_model` (no force along the idle directions, zero idle velocity):
I is the Schur complement that the actuators see; a redundantly actuated chain is refused.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..compiled import agree, comparing
from ..compiled.forward import joint_space_fast
from ..compiled.lean import joint_space_lean
from ..model.chain import ClosedChain
from ..sample.state import State
from .samples import for_each_sample, validated

__all__ = ["JointSpaceModel", "joint_space_model"]


@dataclass(frozen=True)
class JointSpaceModel:
    """The joint-space model I ddqa + C dqa - tau_g = tau_a (eq. 32-33).

    Shapes have a leading batch axis if the inputs had one.

    Attributes:
        I: generalized inertia T^T M T, (na, na), symmetric positive definite.
        C: Coriolis and centrifugal matrix T^T M T_dot + T^T Omega M T, (na, na); with this
            choice I_dot - 2 C is skew-symmetric.
        tau_g: gravity term T^T w_g, (na,) (the force gravity exerts on the actuated joints).
        q: full configuration, (nq,).
        dq: full velocity, (nv,).
    """

    I: np.ndarray  # noqa: E741 (the paper's name, eq. 33)
    C: np.ndarray
    tau_g: np.ndarray
    q: np.ndarray
    dq: np.ndarray

    @classmethod
    def _of(cls, I: np.ndarray, C: np.ndarray, tau_g: np.ndarray, q: np.ndarray,  # noqa: E741
            dq: np.ndarray) -> JointSpaceModel:
        """The same object as ``JointSpaceModel(I, C, tau_g, q, dq)``, made faster.

        The frozen ``__init__`` sets each field by ``object.__setattr__`` (a third of a
        microsecond of a one-sample call); here the fields go into the instance at once.
        """
        self = object.__new__(cls)
        self.__dict__.update(I=I, C=C, tau_g=tau_g, q=q, dq=dq)
        return self

    def tau_a(self, dqa: np.ndarray, ddqa: np.ndarray) -> np.ndarray:
        """I ddqa + C dqa - tau_g (no friction), (na,) or (N, na)."""
        return (np.einsum("...ij,...j->...i", self.I, ddqa)
                + np.einsum("...ij,...j->...i", self.C, dqa) - self.tau_g)


def joint_space_model(chain: ClosedChain, qa: np.ndarray, dqa: np.ndarray, *,
                      q_guess: np.ndarray | None = None) -> JointSpaceModel:
    """I, C and tau_g of eq. 32-33 at a state of the independent coordinates.

    Computed by :meth:`noc.State.joint_space_model` (from Pinocchio's tree terms projected by
    L, equal to the body sums of eq. 32). On a chain the compiled kernel covers, the samples
    run in C++ with the same definitions (:mod:`noc.compiled.forward`).

    Args:
        chain: the closed chain.
        qa, dqa: actuated positions and velocities, (na,) or (N, na).
        q_guess: as in :func:`inverse_dynamics`.

    Raises:
        InvalidChain, ShapeError, NotConverged, SingularConfiguration: as
            :func:`inverse_dynamics`.
    """
    lean = joint_space_lean(chain, qa, dqa, q_guess)  # one plain sample (else None)
    if lean is not None and not comparing():
        return JointSpaceModel._of(*lean)
    fast = None if lean is None else tuple(x[None] for x in lean)  # compared as a batch of 1
    (qa_b, dqa_b), single, guess = validated(chain, {"qa": qa, "dqa": dqa}, q_guess)
    n = len(qa_b)
    if fast is None:
        fast = joint_space_fast(chain, qa_b, dqa_b, guess, single)  # the kernel, if any
    if fast is not None and not comparing():
        return JointSpaceModel(*(x[0] for x in fast)) if single else JointSpaceModel(*fast)
    Im, Cm, G = (np.empty((n, chain.na, chain.na)), np.empty((n, chain.na, chain.na)),
                 np.empty((n, chain.na)))
    Q, V = np.empty((n, chain.nq)), np.empty((n, chain.nv))

    def step(k: int, s: State) -> tuple[np.ndarray, ...]:
        Im[k], Cm[k], G[k] = s.joint_space_model()
        Q[k], V[k] = s.q, s.dq
        return Cm[k], Im[k], V[k]

    for_each_sample(chain, qa_b, dqa_b, None, guess, single, "qa, dqa", step, general=True)
    if fast is not None:  # NOC_KERNEL=compare
        agree("noc.joint_space_model", dict(zip("ICgqv", fast, strict=True)),
              dict(zip("ICgqv", (Im, Cm, G, Q, V), strict=True)))
    if single:
        return JointSpaceModel(Im[0], Cm[0], G[0], Q[0], V[0])
    return JointSpaceModel(Im, Cm, G, Q, V)
