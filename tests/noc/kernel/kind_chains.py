"""The chains of the kernel's kind tests (test_kinds_compiled*.py; their helpers: both_paths).

The mechanisms of ``tests/noc/kinds/mechanisms.py`` (a spatial arm closed by each kind), a
kind and a coupling together, and the couplings of ``test_coupling.py`` (linear, polynomial,
without joint2), each with its mobility counted (the kernel runs from the second call).
"""

import sys
from pathlib import Path

import numpy as np

import noc

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "kinds"))
import mechanisms as mm  # noqa: E402
import test_coupling as tc  # noqa: E402

__all__ = ["COUPLED", "NAMES", "NEW", "TIMES", "kind_chain", "mm", "samples", "tc"]

NEW = ["revolute", "distance", "universal", "prismatic", "cylindrical", "planar"]
TIMES = np.linspace(0.0, 5.0, 6)


def kind_chain(name):
    """A chain of one new kind, a kind with a coupling, or a coupling alone, its mobility
    counted (as the first call of any function does: the kernel runs from the second)."""
    chain = _kind_chain(name)
    chain.dof  # noqa: B018
    return chain


def _kind_chain(name):
    if name == "revolute+coupling":
        return mm.coupled("revolute")
    if name == "linear coupling":
        return tc.chain((0.2, 0.7))
    if name == "polynomial coupling":
        return tc.chain((0.1, 0.8, -0.5, 0.3), 0.05, 0.2)
    if name == "coupling without joint2":
        return noc.ClosedChain(tc.tree(), [noc.JointCoupling("follow", None, (0.3,),
                                                             offset1=0.1)], tc.ACTUATED)
    return mm.built(name)[0]


COUPLED = ["revolute+coupling", "linear coupling", "polynomial coupling",
           "coupling without joint2"]
NAMES = NEW + COUPLED


def samples(name, times=TIMES):
    """qa, dqa, ddqa (N, 2) of a smooth motion of the chain's two actuated joints."""
    fn = tc.motion if "coupling" in name and "+" not in name else mm.motion
    if name == "revolute+coupling":
        times = np.linspace(0.0, 2.0, max(3, len(times)))  # its workspace ends before t = 2.5
    rows = [fn(t) for t in times]
    return tuple(np.array([r[k] for r in rows]) for k in range(3))
