"""The closure rows of a chain as the kernel's ClosureRows reads them (``cpp/rows.cpp``)."""

from __future__ import annotations

import numpy as np

from ..model.chain import ClosedChain

__all__ = ["rows_spec"]


def rows_spec(chain: ClosedChain) -> tuple[np.ndarray, ...]:
    """The closure rows as the kernel's ClosureRows reads them (``cpp/rows.cpp``).

    (closures (K, 3): weld flag, joint1, joint2; placements (8 K, 4): the homogeneous
    placements of c1 in joint1 and c2 in joint2.)
    """
    model = chain.model
    closures, placements = [], []
    for c, (f1, f2) in zip(chain.closures, chain.closure_frames, strict=True):
        F1, F2 = model.frames[f1], model.frames[f2]
        closures.append((1.0 if c.kind == "frame" else 0.0, F1.parentJoint, F2.parentJoint))
        placements += [F1.placement.homogeneous, F2.placement.homogeneous]
    return np.array(closures, dtype=float).reshape(-1, 3), np.vstack(placements)
