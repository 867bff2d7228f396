"""The degrees of freedom of a closed chain: nv minus the rank of the closure Jacobian Phi.

A chain's closures may have redundant rows (a planar loop closed by a 3-D point or a 6-D weld,
a parallelogram): the rank of Phi, not its number of rows, fixes the degrees of freedom. The
count is made by an SVD of Phi at a configuration that closes the loops; a chain whose degrees
of freedom differ from its number of actuated joints (under- or redundantly actuated) is refused
with :class:`~noc.errors.MobilityError`, which gives the count and what to do.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ..errors import MobilityError

__all__ = ["RANK_RTOL", "Mobility", "check_mobility", "count_mobility"]

#: Singular values of Phi below RANK_RTOL times the largest count as zero: a pose closed to
#: 1e-12 perturbs a redundant row by about that; Phi_u is refused beyond cond 1e8 by default.
RANK_RTOL = 1e-9


class Counted(Protocol):
    """What the count reads of a chain (:class:`noc.ClosedChain` is one)."""

    nc: int
    actuated: Sequence[str]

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
    """

    rank: int
    dof: int
    redundant: int
    q: np.ndarray
    where: str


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


def check_mobility(chain: Counted, mobility: Mobility) -> None:
    """Raise :class:`~noc.errors.MobilityError` if the count differs from the actuated joints."""
    if mobility.dof != chain.na:
        where = ("at q_reference" if mobility.where == "reference"
                 else "at the first state that closes the loops")
        raise MobilityError(mobility.dof, mobility.rank, chain.nv, chain.actuated,
                            mobility.q if chain.nc else None, where=where)
