"""The closure rows of a chain as the kernel's ClosureRows reads them (``cpp/rows.cpp``).

What is constant per chain is computed here once, from the chain's own evaluators (the
anchors of :mod:`noc.model.equations` and :mod:`noc.model.kinds`): the joints and placements
of c1 and c2, a kind's translation directions T and rotation rows N, B (from the axis and the
chain's reference pose), a distance's length, a coupling's indices in q and dq, offsets and
polynomial coefficients with those of its two derivatives. The kernel computes the
per-sample part (frame placements, Jacobians, velocities, accelerations) from Pinocchio.
"""

from __future__ import annotations

import numpy as np

from ..model.chain import ClosedChain
from ..model.kinds import CouplingRows, KindRows

__all__ = ["KIND_CODES", "rows_spec"]

#: the kind code of each closure in the spec's first column (2: a kind of noc.model.kinds)
KIND_CODES = {"point": 0.0, "frame": 1.0, "coupling": 3.0}


def _extra(ev: KindRows | CouplingRows | None) -> tuple:
    """What the kernel keeps of one closure beyond its joints and placements."""
    if ev is None:  # a point or a weld: the anchor needs nothing more
        return ()
    if isinstance(ev, CouplingRows):
        second = ev.iq2 is not None
        idx = np.array([ev.iq1, ev.iv1, ev.iq2 if second else -1, ev.iv2 if second else -1],
                       dtype=float)
        return (idx, np.array([ev.offset1, ev.offset2], dtype=float),
                *(np.asarray(c, dtype=float).reshape(-1) for c in (ev.c, ev.dc, ev.ddc)))
    if ev.distance:
        return (float(ev.length),)
    return tuple(np.ascontiguousarray(M, dtype=float) for M in (ev.T, ev.N, ev.B))


def rows_spec(chain: ClosedChain) -> tuple:
    """The closure rows as the kernel's ClosureRows reads them (``cpp/rows.cpp``).

    (closures (K, 3): kind code (:data:`KIND_CODES`, 2 for the other kinds), joint1, joint2;
    placements (8 K, 4): the homogeneous placements of c1 in joint1 and c2 in joint2;
    extras: K tuples, () for a point or a weld, (T (k, 3), N (m, 3), B (m, 3)) for an axis
    kind (directions in c1 for T and N, in c2 for B), (length [m],) for a distance, and
    (iq1, iv1, iq2, iv2 (4,) with -1 without joint2; offset1, offset2 (2,); the polynomial's
    coefficients and those of its first and second derivatives, ascending powers) for a
    joint coupling.) The rows are in the order of ``chain.closures``.
    """
    model = chain.model
    by_row = {ev.rows.start: ev for ev in chain._kind_rows}
    closures, placements, extras = [], [], []
    for c, (f1, f2), rows in zip(chain.closures, chain.closure_frames, chain.closure_rows,
                                 strict=True):
        F1, F2 = model.frames[f1], model.frames[f2]
        closures.append((KIND_CODES.get(c.kind, 2.0), F1.parentJoint, F2.parentJoint))
        placements += [F1.placement.homogeneous, F2.placement.homogeneous]
        extras.append(_extra(by_row.get(rows.start)))
    return (np.array(closures, dtype=float).reshape(-1, 3), np.vstack(placements),
            tuple(extras))
