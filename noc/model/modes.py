"""The assembly modes of a closed chain at given actuated coordinates.

:func:`assembly_modes` lists the distinct configurations that close the loops at qa: the
mode of the reference pose (reached by the completion's continuation,
:mod:`noc.model.tracking`) first, then those that damped least squares
(:func:`noc.model.closing.solve_closure`) reaches from many seeded starts. Two closed
configurations are one mode when ``pin.difference`` between them, with the angle of every
one-dof revolute joint taken modulo 2 pi (a joint turned by a full turn is the same pose), is
below :data:`SAME`; for a chain with idle coordinates, when every connection point of every
body (:func:`noc.model.idle.connection_points`) is within :data:`SAME` (a spin of a rod is not
another mode). Each mode has its signature (the sign of det Phi_u,
:func:`noc.model.tracking.signature`) and its distance from the reference pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from ..errors import NocError, NotConverged, ShapeError
from ..validation import as_vector
from .chain import ClosedChain, check_chain
from .closing import solve_closure
from .idle import connection_points
from .tracking import signature

__all__ = ["SAME", "AssemblyMode", "assembly_modes", "pose_distance"]

#: Two closed configurations closer than this (wrapped ``pin.difference`` norm [m, rad]) are
#: one mode.
SAME = 1e-6

_REVOLUTE = {"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"}


@dataclass(frozen=True)
class AssemblyMode:
    """One closed configuration at the actuated coordinates asked for.

    Attributes:
        q: the configuration (nq,), with ``q[chain.idx_qa] == qa``; its passive one-dof
            revolute angles within pi of the reference pose's.
        signature: the sign of det Phi_u there (+1 or -1; 0 if singular).
        distance: its distance from the (closed) reference pose, the norm of the wrapped
            ``pin.difference`` [m, rad].
        condition_number: the 2-norm condition number of Phi_u there.
        reference: whether it is the reference pose's mode (the completion's default).
    """

    q: np.ndarray = field(repr=False)
    signature: int
    distance: float
    condition_number: float
    reference: bool


def _wrapped(chain: ClosedChain) -> np.ndarray:
    """The tangent (nv) indices of one-dof revolute joints (angles modulo 2 pi), cached."""
    idx = getattr(chain, "_noc_wrapped", None)
    if idx is None:
        model = chain.model
        idx = np.array([model.joints[j].idx_v for j in range(1, model.njoints)
                        if model.joints[j].shortname() in _REVOLUTE], dtype=int)
        chain._noc_wrapped = idx
    return idx


def pose_distance(chain: ClosedChain, q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """``pin.difference(q1, q2)`` (nv,) with one-dof revolute angles wrapped to [-pi, pi)."""
    d = pin.difference(chain.model, q1, q2)
    w = _wrapped(chain)
    d[w] = (d[w] + math.pi) % (2.0 * math.pi) - math.pi
    return d


def _near(chain: ClosedChain, ref: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The configuration q with its passive revolute angles within pi of ref's (whole turns)."""
    out = q.copy()
    model = chain.model
    held = set(chain.idx_qa.tolist())
    for j in range(1, model.njoints):
        joint = model.joints[j]
        if joint.shortname() in _REVOLUTE and joint.idx_q not in held:
            i = joint.idx_q
            out[i] = ref[i] + (q[i] - ref[i] + math.pi) % (2.0 * math.pi) - math.pi
    return out


def _same(chain: ClosedChain, p: np.ndarray, q: np.ndarray) -> bool:
    """Whether two closed configurations are one mode (see the module notes)."""
    if chain.idle:
        gap = connection_points(chain, p) - connection_points(chain, q)
        return float(np.abs(gap).max(initial=0.0)) <= SAME
    return float(np.linalg.norm(pose_distance(chain, p, q))) <= SAME


def assembly_modes(chain: ClosedChain, qa: np.ndarray, *, starts: int = 64,
                   seed: int = 0) -> tuple[AssemblyMode, ...]:
    """The distinct closed configurations (assembly modes) of ``chain`` at ``qa``.

    Args:
        chain: the closed chain.
        qa: the actuated coordinates, (na,) [m or rad].
        starts: seeded starts of damped least squares (the passive coordinates drawn about
            the reference pose, up to pi in each tangent direction).
        seed: the seed of the starts (the result is repeatable).

    Returns:
        The modes (:class:`AssemblyMode`): the reference pose's mode first (if the
        continuation reaches qa in it), then the others by increasing distance from the
        reference pose. Empty if the loops close nowhere (qa outside the workspace). A
        mechanism's modes may be more than the starts find; more starts find more.

    Raises:
        InvalidChain: ``chain`` is not a :class:`~noc.ClosedChain`.
        ShapeError: qa of the wrong shape or not finite; starts not a positive integer.
    """
    check_chain(chain)
    qa = as_vector(qa, chain.na, "qa")
    if isinstance(starts, bool) or not isinstance(starts, int) or starts < 1:
        raise ShapeError("starts", "a positive integer", starts)
    try:
        ref = chain.reference_start.q
    except NotConverged:
        ref = chain.q_reference
    found: list[tuple[np.ndarray, bool]] = []
    try:
        found.append((chain.assemble(qa), True))
    except NocError:
        pass
    rng = np.random.default_rng(seed)
    dv = np.zeros(chain.nv)
    for _ in range(starts):
        dv[:] = 0.0
        dv[chain.idx_u] = rng.uniform(-math.pi, math.pi, len(chain.idx_u))
        q0 = pin.integrate(chain.model, ref, dv)
        q0[chain.idx_qa] = qa
        try:
            q = solve_closure(chain, q0, chain.idx_u, chain.tol)
        except NotConverged:
            continue
        q = chain.newton(qa, q)  # to round-off
        if not any(_same(chain, p, q) for p, _ in found):
            found.append((q, False))
    modes = []
    for q, is_ref in found:
        q = _near(chain, ref, q)
        _, P = chain._evaluate(q)
        Pu = P[:, chain.idx_u]
        s = np.linalg.svd(Pu, compute_uv=False) if Pu.size else np.ones(1)
        s = s[:len(s) - len(chain.idle)] if len(chain.idle) < len(s) else s  # idle: rank nu - ni
        modes.append(AssemblyMode(q, signature(chain, P),
                                  float(np.linalg.norm(pose_distance(chain, ref, q))),
                                  float(s[0] / s[-1]) if s[-1] > 0 else math.inf, is_ref))
    head = [m for m in modes if m.reference]
    return tuple(head + sorted((m for m in modes if not m.reference),
                               key=lambda m: m.distance))
