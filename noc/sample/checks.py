"""The per-state checks of the complement: the range of Phi_u and the count at the first state.

:class:`ComplementChecks` is the part of :class:`noc.State` that refuses a state whose NOC does
not solve: with redundant closure rows, Phi_a must lie in the range of Phi_u (else the closures
lock the actuated joints there); and the chain's first closed state, if the chain was not
counted at construction, counts its degrees of freedom (:mod:`noc.model.mobility`) when the
factorisation fails, to tell a wrong actuated set from a singular configuration, or to find
idle coordinates and redundant actuation (:mod:`noc.model.idle`).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import lapack

from ..errors import MobilityError, SingularConfiguration
from .protocol import Sample
from .rates import CONSISTENCY as _CONSISTENCY

__all__ = ["ComplementChecks"]


class ComplementChecks:
    """The checks of a :class:`noc.State`'s complement (a mixin)."""

    def _check_range(self: Sample, M: np.ndarray) -> None:
        """Refuse a state whose Phi_a is not in the range of Phi_u (redundant rows).

        M = Phi_u^+ Phi, (nu, nv); the gap max |Phi - Phi_u M| (its passive columns vanish
        with Phi_u of full column rank) must be at most 1e-8 max(|Phi|, 1): else the closures
        lock the actuated joints here, rank Phi > nv - na.
        """
        P = self._P
        if self.chain._idle is not None and self.chain._idle.internal:
            return  # redundant actuation: the given rates are checked instead
        # the largest |entry| (of the transpose: Fortran order, no copy for LAPACK)
        gap = lapack.dlange("M", (P - self._factor.Phi_u @ M).T)
        if gap > _CONSISTENCY and gap > _CONSISTENCY * max(1.0, lapack.dlange("M", P.T)):
            self._count_failure(SingularConfiguration(
                self.q, float("inf"), self.chain.singular_threshold,
                what=f"Phi (the closures lock the actuated joints: |Phi L| = {gap:.2g})"))

    def _count_failure(self: Sample, exc: SingularConfiguration) -> None:
        """Re-raise ``exc``, as a MobilityError if this first closed state counts wrongly.

        Returns instead if the count finds idle coordinates or redundant actuation (the
        caller then factorises for them).
        """
        chain = self.chain
        if chain._count_pending and self._closed:
            try:
                chain._set_mobility(chain.count_mobility(self.q, "first state"))
            except MobilityError as wrong:
                raise wrong from exc
            if chain._idle is not None:
                return
            chain.mobility = None  # the count was na: a singular pose, count again later
            chain._count_pending = True
        raise exc
