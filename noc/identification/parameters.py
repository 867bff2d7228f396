"""The standard dynamic parameters of a closed chain: names, values, and a chain that carries them.

Every body of the tree (Pinocchio's bodies: body j moves with joint j) has ten inertial
parameters, in Pinocchio's order (``pin.Inertia.toDynamicParameters``)

    m, mx, my, mz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz

with (mx, my, mz) = m c the first moment [kg m] and I the inertia about the origin of the
BODY FRAME [kg m^2], both in the body frame. The body is named after the joint that carries it
(``model.names[j]``): ``"b1.m"``, ``"b1.mx"``, ... Massless bodies (a spherical joint's
intermediate links, a collar, a massless copy of a platform) are bodies like any other: their
ten parameters are zero and their regressor columns exist.

With friction, two more parameters per actuated joint, in the chain's actuated order:
``"<joint>.fv"`` (viscous, [N s/m or N m s/rad]) and ``"<joint>.fc"`` (Coulomb, [N or N m]),
the convention of :class:`noc.Friction` (tau_f = fv dq + fc sign(dq), sign(0) = 0), interleaved
per joint: ``a1.fv, a1.fc, a2.fv, a2.fc, ...``. Friction of the passive joints is not part of
the parameter vector.

The parameter vector theta (p,) has p = 10 n_bodies (+ 2 na with friction) entries; the
actuator forces are linear in it: tau_a = Y_a theta (:func:`noc.regressor`).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ..dynamics.friction import Friction
from ..errors import InvalidChain, ShapeError
from ..model.chain import ClosedChain, check_chain
from ..validation import as_float_array

__all__ = ["INERTIAL_NAMES", "friction_of", "parameter_names", "parameters", "with_parameters"]

#: The ten inertial parameters of a body, in Pinocchio's order (toDynamicParameters).
INERTIAL_NAMES = ("m", "mx", "my", "mz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")


def n_inertial(chain: ClosedChain) -> int:
    """10 n_bodies: the number of inertial parameters of the chain."""
    return 10 * (chain.model.njoints - 1)


def parameter_names(chain: ClosedChain, *, friction: bool = False) -> list[str]:
    """The names of the p standard parameters, in the order of theta and of Y_a's columns.

    Args:
        chain: the closed chain.
        friction: also name the friction parameters of the actuated joints.

    Returns:
        ``"<joint>.<m|mx|my|mz|Ixx|Ixy|Iyy|Ixz|Iyz|Izz>"`` per body in Pinocchio's order, then
        (with friction) ``"<joint>.fv"``, ``"<joint>.fc"`` per actuated joint.

    Raises:
        InvalidChain: ``chain`` is not a :class:`noc.ClosedChain`.
    """
    check_chain(chain)
    names = [f"{body}.{p}" for body in chain.body_names for p in INERTIAL_NAMES]
    if friction:
        names += [f"{j}.{k}" for j in chain.actuated for k in ("fv", "fc")]
    return names


def parameters(chain: ClosedChain, *, friction: Friction | None = None) -> np.ndarray:
    """The chain's standard parameter vector theta, in the order of :func:`parameter_names`.

    Args:
        chain: the closed chain.
        friction: a :class:`noc.Friction` to append the friction parameters of the actuated
            joints (a joint it does not name has zero coefficients), or None for the inertial
            parameters only.

    Returns:
        theta, (p,): p = 10 n_bodies, + 2 na with friction [kg, kg m, kg m^2, N s/m, N].

    Raises:
        InvalidChain: ``chain`` is not a :class:`noc.ClosedChain`, or ``friction`` gives a
            non-zero coefficient to a passive joint (the parameter vector holds the friction
            of the actuated joints only).
        UnknownName: ``friction`` names a joint that is not in the model.
        ShapeError: ``friction`` is not a :class:`noc.Friction`.
    """
    check_chain(chain)
    model = chain.model
    theta = np.concatenate([model.inertias[j].toDynamicParameters()
                            for j in range(1, model.njoints)])
    if friction is None:
        return theta
    return np.concatenate([theta, friction_vector(chain, friction)])


def friction_vector(chain: ClosedChain, friction: Friction) -> np.ndarray:
    """The friction parameters [fv, fc per actuated joint] of a Friction, (2 na,)."""
    if not isinstance(friction, Friction):
        raise ShapeError("friction", "a noc.Friction or None", type(friction).__name__)
    cv, cc = friction.coefficients(chain)
    passive = [chain.velocity_names[i] for i in chain.idx_u if cv[i] != 0.0 or cc[i] != 0.0]
    if passive:
        raise InvalidChain(f"the parameter vector holds the friction of the actuated joints "
                           f"({', '.join(chain.actuated)}) only; the friction given also names "
                           f"the passive joint(s) {', '.join(passive)}")
    out = np.empty(2 * chain.na)
    out[0::2], out[1::2] = cv[chain.idx_a], cc[chain.idx_a]
    return out


def friction_of(chain: ClosedChain, values: np.ndarray) -> Friction:
    """A :class:`noc.Friction` from the friction parameters (2 na,) [fv, fc per joint]."""
    values = np.asarray(values, dtype=float)
    return Friction(viscous={j: float(values[2 * k]) for k, j in enumerate(chain.actuated)},
                    coulomb={j: float(values[2 * k + 1]) for k, j in enumerate(chain.actuated)})


def _inertia(values: np.ndarray, name: str) -> pin.Inertia:
    """The pin.Inertia of ten standard parameters (a zero mass needs a zero first moment)."""
    m = float(values[0])
    if m != 0.0:
        return pin.Inertia.FromDynamicParameters(values)
    if np.any(values[1:4] != 0.0):
        raise ShapeError(f"theta of body {name}", "parameters with a zero first moment where "
                         "the mass is zero (a pin.Inertia has no centre of mass then)",
                         f"m = 0, m c = {values[1:4].tolist()}")
    ixx, ixy, iyy, ixz, iyz, izz = values[4:10]
    inertia = pin.Inertia.Zero()  # set, not constructed: the constructor refuses I < 0
    inertia.inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    return inertia


def with_parameters(chain: ClosedChain, theta: np.ndarray) -> ClosedChain:
    """A copy of the chain whose bodies carry the inertial parameters of theta.

    The copy has the chain's closures, actuated joints, completion, reference configuration and
    settings; only the bodies' inertias (and the chain's centre-of-mass frames, which follow
    them) differ. The chain given is not modified. Friction entries of theta, if any, are
    ignored here (friction is not part of a chain: pass a :class:`noc.Friction`, e.g.
    ``ConsistentEstimate.friction``, to the dynamics).

    Args:
        chain: the closed chain.
        theta: standard parameters, (10 n_bodies,) or (10 n_bodies + 2 na,), in the order of
            :func:`parameter_names`. Any finite values (also physically inconsistent ones:
            the dynamics stay linear in theta); a body of zero mass needs a zero first moment.

    Returns:
        the new chain.

    Raises:
        InvalidChain: ``chain`` is not a :class:`noc.ClosedChain`.
        ShapeError: theta of another size, not finite, or a zero mass with a non-zero first
            moment.
    """
    check_chain(chain)
    theta = as_float_array(theta, "theta")
    p = n_inertial(chain)
    if theta.ndim != 1 or theta.shape[0] not in (p, p + 2 * chain.na):
        raise ShapeError("theta", f"of shape ({p},) or ({p + 2 * chain.na},) (with friction)",
                         theta.shape)
    if not all(map(math.isfinite, theta.tolist())):
        bad = int(np.argmax(~np.isfinite(theta)))
        name = parameter_names(chain, friction=True)[bad]
        raise ShapeError("theta", "finite", f"{theta[bad]} at {name}")
    model = pin.Model(chain.model)
    names = chain.body_names
    for j in range(1, model.njoints):
        inertia = _inertia(theta[10 * (j - 1):10 * j], names[j - 1])
        model.inertias[j] = inertia
        # the chain's centre-of-mass frames are in the model already: ClosedChain reuses a
        # frame of the same name, so its placement must follow the new centre of mass here
        model.frames[chain.com_frames[j - 1]].placement = pin.SE3(np.eye(3), inertia.lever)
    return ClosedChain(model, chain.closures, chain.actuated, completion=chain.completion,
                       q_reference=chain.q_reference, singular_threshold=chain.singular_threshold,
                       tol=chain.tol, max_iter=chain.max_iter)
