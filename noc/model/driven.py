"""The completion of a redundantly actuated chain: driven by some actuators, checked on the rest.

With more actuated joints than the motions they drive (``na > dof - ni``, :mod:`noc.model.idle`)
the actuated coordinates qa are not independent: they must satisfy the closures themselves. The
completion (:func:`noc.model.tracking.follow`) then runs on a view of the chain,
:class:`DrivenView`, in which only ``analysis.drivers`` (dof - ni actuated joints chosen at the
reference by a pivoted QR of (S B)^T) are held and the other actuated joints are solved with
the passive ones; their values are then compared with the given ones, and a disagreement above
:data:`CONSISTENT` raises :class:`~noc.errors.InconsistentActuation` with the joint and by how
much. A straight line between two consistent qa leaves the closures, so the continuation in
the drivers never visits an inconsistent qa.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from ..errors import InconsistentActuation
from .idle import null_basis
from .newton import NewtonSteps

__all__ = ["CONSISTENT", "DrivenView", "driven", "follow_driven"]

#: Largest disagreement of a redundantly actuated qa with the closures [m or rad].
CONSISTENT = 1e-8


class DrivenView:
    """The chain seen with only its driving actuated joints held (the others passive).

    Reads everything else from the chain. ``_idle`` is the chain's analysis without the
    redundancy (and with the idle complement in the view's passive coordinates).
    """

    _newton = NewtonSteps._newton
    _step = NewtonSteps._step

    def __init__(self, chain) -> None:
        analysis = chain._idle
        d = analysis.drivers
        self._chain = chain
        self.idx_a = chain.idx_a[d]
        self.idx_qa = chain.idx_qa[d]
        self.idx_u = np.array(sorted(set(range(chain.nv)) - set(self.idx_a.tolist())),
                              dtype=int)
        self.actuated = tuple(chain.actuated[k] for k in d)
        #: positions into chain.actuated of the joints checked, and their q indices
        self.others = np.array([k for k in range(chain.na) if k not in set(d.tolist())],
                               dtype=int)
        Q = null_basis(analysis.N[self.idx_u].T)[0] if analysis.idle else np.eye(len(self.idx_u))
        self._idle = dataclasses.replace(analysis, Q_u=Q, internal=0,
                                         drivers=np.arange(len(d)))
        self._noc_mode_block = self._noc_reduced_block = None  # the view's own caches

    @property
    def na(self) -> int:
        """Number of driving actuated joints."""
        return len(self.idx_a)

    def __getattr__(self, name: str):
        return getattr(self._chain, name)


def driven(chain) -> DrivenView:
    """The chain's :class:`DrivenView`, made once."""
    view = getattr(chain, "_noc_driven", None)
    if view is None:
        view = chain._noc_driven = DrivenView(chain)
    return view


def follow_driven(chain, q: np.ndarray, qa: np.ndarray, data: pin.Data | None,
                  first: bool, follow: Callable[..., tuple]
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """:func:`noc.model.tracking.follow` (given as ``follow``) for a redundantly actuated chain.

    Raises:
        InconsistentActuation: the actuated joints that do not drive end more than
            :data:`CONSISTENT` from the given qa.
        ModeChange, NotConverged: as ``follow``.
    """
    view = driven(chain)
    d = chain._idle.drivers
    q, r, P, sig = follow(view, q, qa[d], data, first=first)
    if view.others.size:
        gap = np.abs(q[chain.idx_qa[view.others]] - qa[view.others])
        k = int(np.argmax(gap))
        if not gap[k] <= CONSISTENT:
            raise InconsistentActuation("qa", float(gap[k]), chain.actuated[view.others[k]],
                                        CONSISTENT)
        q = q.copy()
        q[chain.idx_qa] = qa
    return q, r, P, sig
