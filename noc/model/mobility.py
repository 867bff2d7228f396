"""The degrees of freedom of a closed chain: nv minus the rank of the closure Jacobian Phi.

A chain's closures may have redundant rows (a planar loop closed by a 3-D point or a 6-D weld,
a parallelogram): the rank of Phi, not its number of rows, fixes the degrees of freedom. The
count is made by an SVD of Phi at a configuration that closes the loops. When the degrees of
freedom equal the number of actuated joints and the actuated velocities determine the motion
(S B of full rank, B a basis of null(Phi)), the chain is the common one and nothing more is
done. Otherwise :func:`noc.model.idle.analyse` tells idle spins and redundant actuation (both
accepted) from a real passive degree of freedom, which is refused with
:class:`~noc.errors.MobilityError` (the count, the body the free motion moves, what to do).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from .idle import IdleAnalysis, analyse

__all__ = ["RANK_RTOL", "Mobility", "check_mobility", "count_mobility"]

#: Singular values of Phi below RANK_RTOL times the largest count as zero: a pose closed to
#: 1e-12 perturbs a redundant row by about that; Phi_u is refused beyond cond 1e8 by default.
RANK_RTOL = 1e-9


class Counted(Protocol):
    """What the count reads of a chain (:class:`noc.ClosedChain` is one)."""

    nc: int
    actuated: Sequence[str]
    idx_a: np.ndarray
    idx_u: np.ndarray

    @property
    def nv(self) -> int:
        """Size of the velocity vector dq."""

    @property
    def na(self) -> int:
        """Number of actuated coordinates."""

    def _normalized(self, q: object, name: str) -> np.ndarray:
        """The configuration (nq,), checked and on the manifold."""

    def _evaluate(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The closure residual (nc,) and Phi (nc, nv) in the closure frames."""


@dataclass(frozen=True)
class Mobility:
    """The degrees of freedom of a chain, counted at one configuration that closes the loops.

    Attributes:
        rank: the rank of Phi (nc, nv) there.
        dof: the degrees of freedom, nv - rank.
        redundant: the number of redundant closure rows, nc - rank (the dimension of the
            null space of Phi^T: statically indeterminate combinations of closure forces).
        q: the configuration (nq,).
        where: ``"reference"`` (counted at construction, at ``q_reference``) or
            ``"first state"``.
        idle: the number of idle coordinates (:mod:`noc.model.idle`).
        internal: the number of internal-force directions of redundant actuation.
    """

    rank: int
    dof: int
    redundant: int
    q: np.ndarray
    where: str
    idle: int = 0
    internal: int = 0


def count_mobility(chain: Counted, q: np.ndarray, where: str = "reference") -> Mobility:
    """The degrees of freedom at q (nq,): nv - rank(Phi(q)), by an SVD of Phi.

    q should close the loops and be a regular pose (at a singularity the rank drops).
    Singular values below :data:`RANK_RTOL` times the largest count as zero.

    Raises:
        ShapeError: q is not a finite configuration of shape (nq,).
    """
    q = chain._normalized(q, "q")
    if not chain.nc:
        return Mobility(0, chain.nv, 0, q, where)
    P = chain._evaluate(q)[1]
    s = np.linalg.svd(P, compute_uv=False)
    rank = int(np.count_nonzero(s > RANK_RTOL * s[0])) if s.size and s[0] > 0 else 0
    return Mobility(rank, chain.nv - rank, chain.nc - rank, q, where)


def check_mobility(chain: Counted, mobility: Mobility) -> tuple[Mobility, IdleAnalysis | None]:
    """The count completed with the idle coordinates and redundancy, or MobilityError.

    The common chain (dof = na and S B of full rank) returns ``(mobility, None)`` after one
    small SVD. Otherwise the analysis of :func:`noc.model.idle.analyse` at ``mobility.q``
    (which must close the loops) is returned with the count.

    Raises:
        MobilityError: a motion left free with the actuators locked is not idle.
    """
    q = mobility.q
    P = chain._evaluate(q)[1] if chain.nc else np.zeros((0, chain.nv))
    if mobility.dof == chain.na:
        if not chain.nc:
            return mobility, None
        B = np.linalg.svd(P)[2][mobility.rank:]
        sa = np.linalg.svd(B[:, chain.idx_a], compute_uv=False)
        if sa.size and sa[-1] > RANK_RTOL * max(sa[0], 1.0):
            return mobility, None
    analysis = analyse(chain, q, P, mobility.where)
    return (Mobility(mobility.rank, mobility.dof, mobility.redundant, q, mobility.where,
                     len(analysis.idle), analysis.internal), analysis)
