"""noc: the Natural Orthogonal Complement method for closed chains on Pinocchio.

A generic layer: any Pinocchio tree closed by loop closures (:class:`Closure`) with a chosen
set of actuated joints (:class:`ClosedChain`). It gives the paper's matrices (Phi, L, K, T, M,
Omega, w_g; eq. 5-31), inverse and forward dynamics (eq. 27-33), the joint-space model, and a
check against Pinocchio's constrained dynamics, and simulation in the independent coordinates.

Every quantity at one sample reads one :class:`State` (built once per sample by the public
functions; build it yourself for several quantities at one sample). :mod:`noc.validation` holds
the input checks, public for packages built on noc. :mod:`noc.viewer` (imported on first use,
as ``noc.ChainViewer``) shows any chain in Meshcat and exports an offline HTML page.
:mod:`noc.identification` identifies the dynamic parameters from measured motions and forces:
the regressor Y_a = L^T Y_tree, base parameters, weighted least squares, consistent sets.

The subpackages follow the stages of the method, each importing only the ones below it:
:mod:`noc.model` (the mechanism: closures, the chain, mobility, assembly), :mod:`noc.sample`
(the state of one sample and its terms), :mod:`noc.dynamics` (inverse and forward dynamics,
the joint-space model, derivatives, friction), and their users (:mod:`noc.verify`,
:mod:`noc.simulate`, :mod:`noc.identification`, :mod:`noc.loaders`, :mod:`noc.viewer`).
"""

import sys as _sys

from . import validation
from .dynamics import (
    ForwardDynamicsDerivatives,
    Friction,
    InverseDynamicsDerivatives,
    InverseDynamicsResult,
    JointSpaceModel,
    forward_dynamics,
    forward_dynamics_derivatives,
    inverse_dynamics,
    inverse_dynamics_derivatives,
    inverse_dynamics_result,
    joint_space_model,
)
from .errors import (
    InconsistentActuation,
    InvalidChain,
    InvalidFile,
    KernelMismatch,
    KernelUnavailable,
    KernelWarning,
    MobilityError,
    ModeChange,
    NearSingularity,
    NocError,
    NotConverged,
    ShapeError,
    SingularConfiguration,
    UnknownName,
)
from .identification import (
    BaseParameters,
    ConsistentEstimate,
    ExcitationError,
    Identification,
    base_parameters,
    identify,
    parameter_names,
    parameters,
    regressor,
    with_parameters,
)
from .loaders import chain_from_mjcf, chain_from_urdf, read_urdf
from .model import (
    CLOSURE_FRAME_PATTERN,
    CLOSURE_KINDS,
    AssemblyMode,
    ClosedChain,
    Closure,
    Completion,
    IdleCoordinate,
    JointCoupling,
    Mobility,
    assemble,
    assembly_modes,
    check_chain,
    find_closures,
)
from .sample import (
    Complement,
    K,
    K_dot,
    L,
    L_dot,
    L_dot_dqa,
    M,
    Omega,
    Phi,
    Phi_a,
    Phi_dot,
    Phi_u,
    State,
    T,
    complement,
    drift,
    twist_rates,
    twists,
    w_g,
)
from .simulate import SimulationError, SimulationResult, simulate
from .verify import (
    ConstraintDynamicsCheck,
    check_constraint_dynamics,
    energy,
    regularized_chain,
    rigid_constraints,
)

# The modules of noc 0.1's flat layout, each now in the subpackage of its stage: the old
# paths (``import noc.state``, ``from noc.assembly import ...``) stay importable, as the same
# module objects (``noc.dynamics`` is itself the subpackage of the same name).
_MOVED_MODULES = {
    old: _sys.modules[f"{__name__}.{new}"] for old, new in (
        ("assembly", "model.assembly"), ("bodies", "sample.bodies"), ("chain", "model.chain"),
        ("closures", "model.closures"), ("complement", "sample.complement"),
        ("derivatives", "dynamics.derivatives"), ("forces", "sample.forces"),
        ("friction", "dynamics.friction"), ("mobility", "model.mobility"),
        ("rates", "sample.rates"), ("state", "sample.state"), ("twists", "sample.twists"))
}
for _old, _module in _MOVED_MODULES.items():
    _sys.modules.setdefault(f"{__name__}.{_old}", _module)

__version__ = "0.1.0"


def __getattr__(name: str) -> object:
    """``noc.ChainViewer`` and ``noc.viewer``, imported on first use (``import noc`` stays light).

    Meshcat itself is imported only when a viewer is made. The flat module paths of noc 0.1
    that no public name shadows (``noc.state``, ``noc.chain``, ...) give the moved modules.
    """
    if name in ("ChainViewer", "viewer"):
        import importlib

        module = importlib.import_module(".viewer", __name__)
        return module if name == "viewer" else module.ChainViewer
    if name in _MOVED_MODULES:  # noc.state, noc.chain, ...: the moved modules (not shadowed)
        return _MOVED_MODULES[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "CLOSURE_FRAME_PATTERN",
    "CLOSURE_KINDS",
    "K",
    "L",
    "M",
    "T",
    "AssemblyMode",
    "BaseParameters",
    "ChainViewer",
    "ClosedChain",
    "Closure",
    "Complement",
    "Completion",
    "ConsistentEstimate",
    "ConstraintDynamicsCheck",
    "ExcitationError",
    "ForwardDynamicsDerivatives",
    "Friction",
    "Identification",
    "IdleCoordinate",
    "InconsistentActuation",
    "InvalidChain",
    "JointCoupling",
    "InvalidFile",
    "KernelMismatch",
    "KernelUnavailable",
    "KernelWarning",
    "InverseDynamicsDerivatives",
    "InverseDynamicsResult",
    "JointSpaceModel",
    "K_dot",
    "L_dot",
    "L_dot_dqa",
    "Mobility",
    "MobilityError",
    "NocError",
    "NotConverged",
    "Omega",
    "Phi",
    "Phi_a",
    "Phi_dot",
    "Phi_u",
    "ShapeError",
    "SimulationError",
    "SimulationResult",
    "SingularConfiguration",
    "ModeChange",
    "NearSingularity",
    "State",
    "UnknownName",
    "__version__",
    "assemble",
    "assembly_modes",
    "base_parameters",
    "chain_from_mjcf",
    "chain_from_urdf",
    "check_chain",
    "check_constraint_dynamics",
    "complement",
    "drift",
    "energy",
    "find_closures",
    "forward_dynamics",
    "forward_dynamics_derivatives",
    "identify",
    "inverse_dynamics",
    "inverse_dynamics_derivatives",
    "inverse_dynamics_result",
    "joint_space_model",
    "parameter_names",
    "parameters",
    "read_urdf",
    "regressor",
    "regularized_chain",
    "rigid_constraints",
    "simulate",
    "twist_rates",
    "twists",
    "validation",
    "viewer",
    "w_g",
    "with_parameters",
]
