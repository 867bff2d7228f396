"""The mechanism: a Pinocchio tree, its loop closures and its actuated joints (eq. 1-11).

- :mod:`~noc.model.closures`: a loop closure (:class:`~noc.Closure`, of any kind of
  :data:`~noc.CLOSURE_KINDS`), a :class:`~noc.JointCoupling`, and finding closures by frame
  name;
- :mod:`~noc.model.equations`: the closure residual phi(q) and its Jacobian Phi;
  :mod:`~noc.model.kinds`: the rows of the kinds beyond point and weld, and of couplings;
- :mod:`~noc.model.in_tree`: the same mechanism with those closures' joints put back in the
  tree and closed by welds (what :func:`noc.check_constraint_dynamics` checks them on);
- :mod:`~noc.model.chain`: :class:`~noc.ClosedChain`, the tree with its closures and its split
  into actuated and passive joints, completed by a closed form or by Newton's method;
- :mod:`~noc.model.mobility`: the degrees of freedom, nv - rank Phi;
- :mod:`~noc.model.idle`: idle coordinates (spins the closures leave free with the actuators
  locked) and redundant actuation, found once per chain; :mod:`~noc.model.driven`: the
  completion of a redundantly actuated chain;
- :mod:`~noc.model.closing` and :mod:`~noc.model.assembly`: closing the loops from afar
  (Levenberg-Marquardt), the actuated coordinates held: :func:`~noc.assemble`;
- :mod:`~noc.model.reference`: the reference pose, the closed pose nearest a given one with
  every joint free (from seeded starts), or the closures that no pose closes;
- :mod:`~noc.model.tracking`: the one completion routine, which keeps the assembly mode of
  its start along a motion (continuation in qa, :class:`~noc.ModeChange`);
- :mod:`~noc.model.modes`: the assembly modes at given qa, :func:`~noc.assembly_modes`.

Nothing here knows of one sample's state (:mod:`noc.sample`) or of the dynamics.
"""

from .assembly import assemble
from .chain import ClosedChain, Completion, check_chain
from .closures import CLOSURE_FRAME_PATTERN, CLOSURE_KINDS, Closure, JointCoupling, find_closures
from .idle import IdleCoordinate
from .mobility import RANK_RTOL, Mobility
from .modes import AssemblyMode, assembly_modes

__all__ = [
    "CLOSURE_FRAME_PATTERN",
    "CLOSURE_KINDS",
    "RANK_RTOL",
    "AssemblyMode",
    "ClosedChain",
    "Closure",
    "Completion",
    "IdleCoordinate",
    "JointCoupling",
    "Mobility",
    "assemble",
    "assembly_modes",
    "check_chain",
    "find_closures",
]
