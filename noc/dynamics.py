"""Inverse and forward dynamics of a closed chain by the natural orthogonal complement.

The power balance of all bodies with the constraint forces eliminated (eq. 23-27) gives the
actuator forces

    tau_a = T^T (M t_dot + Omega M t - w_g) + L^T tau_f                      (eq. 27, 29, 30)

which is ``method="noc"``, the paper's literal form. Since the sum over bodies of
K_i^T (M_i t_dot_i + Omega_i M_i t_i - w_i^g) is the tree's inverse dynamics, the same forces are
tau_a = L^T (rnea(q, dq, ddq) + tau_f): ``method="fast"``. In joint space (eq. 32-33):

    I ddqa + C dqa - tau_g = tau_a,  I = T^T M T,  C = T^T M T_dot + T^T Omega M T,
    tau_g = T^T w_g.

Friction (eq. 27's w^f, dropped by the paper) is optional: viscous and Coulomb per joint,
tau_f = c_v dq + c_c sign(dq), the force each joint's friction takes from the actuators.

Sizes: qa, dqa, ddqa, tau_a have na entries (the actuated joints are one-dof); the completed q
has nq, dq, ddq, tau_f and the tree's forces nv (they differ when the tree has a free-flyer,
spherical or planar joint); lambda has nc.

The closure forces that the NOC eliminates are recovered afterwards from the tree equation
M ddq + h + tau_f = S^T tau_a + Phi^T lambda (least squares on the passive rows).
lambda_k is the force (and, for a weld, the moment) that closure k exerts on the body of its
frame1, at the frame's origin, in {B} [N, N m]; the body of frame2 receives the opposite.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import pinocchio as pin

from ._validate import as_batch, as_vector, check_result, same_batch
from .chain import ClosedChain
from .complement import Complement, L_dot, L_dot_dqa, complement
from .errors import InvalidChain, ShapeError, SingularConfiguration, UnknownName
from .twists import K, K_dot, body_inertias, twist_rates, twists, w_g

__all__ = [
    "Friction",
    "InverseDynamicsResult",
    "JointSpaceModel",
    "forward_dynamics",
    "inverse_dynamics",
    "inverse_dynamics_result",
    "joint_space_model",
]

Method = Literal["fast", "noc"]


@dataclass(frozen=True)
class Friction:
    """Viscous and Coulomb friction per one-dof joint (eq. 27's w^f).

    Attributes:
        viscous: joint name -> coefficient c_v >= 0 [N s/m or N m s/rad].
        coulomb: joint name -> force c_c >= 0 [N or N m]; sign(0) = 0.
    """

    viscous: Mapping[str, float] = field(default_factory=dict)
    coulomb: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for kind in ("viscous", "coulomb"):
            for name, value in getattr(self, kind).items():
                if not (isinstance(value, (int, float, np.floating)) and np.isfinite(value)
                        and value >= 0):
                    raise ShapeError(f"{kind} friction of {name}", "a finite number >= 0",
                                     value)

    def coefficients(self, chain: ClosedChain) -> tuple[np.ndarray, np.ndarray]:
        """The coefficients as vectors over the chain's velocities (nv,), (nv,).

        Raises:
            UnknownName: a joint name is not in the chain's model.
            InvalidChain: a joint is not a one-dof joint.
        """
        cv, cc = np.zeros(chain.nv), np.zeros(chain.nv)
        for kind, out in (("viscous", cv), ("coulomb", cc)):
            for name, value in getattr(self, kind).items():
                if not chain.model.existJointName(name):
                    raise UnknownName(name, "joint", list(chain.model.names)[1:])
                joint = chain.model.joints[chain.model.getJointId(name)]
                if joint.nv != 1:
                    raise InvalidChain(f'friction needs a one-dof joint; "{name}" has '
                                       f"nv={joint.nv}")
                out[joint.idx_v] = float(value)
        return cv, cc

    def torques(self, chain: ClosedChain, dq: np.ndarray) -> np.ndarray:
        """tau_f = c_v dq + c_c sign(dq), shape (nv,)."""
        cv, cc = self.coefficients(chain)
        return cv * dq + cc * np.sign(dq)


# ------------------------------------------------------------------------------ one sample


@dataclass
class _Sample:
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    comp: Complement


def _sample(chain: ClosedChain, qa: np.ndarray, dqa: np.ndarray, ddqa: np.ndarray | None,
            q_guess: np.ndarray | None, row: int | None = None) -> _Sample:
    q = chain.complete(qa, q_guess)
    comp = complement(chain, q)
    dq = comp.L @ dqa
    check_result((dq,), "qa, dqa", row)
    ddq = None
    if ddqa is not None:
        ddq = comp.L @ ddqa + L_dot_dqa(chain, q, dq, comp)
    return _Sample(q, dq, ddq, comp)


def _friction_torque(chain: ClosedChain, friction: Friction | None,
                     dq: np.ndarray) -> np.ndarray:
    return np.zeros(chain.nv) if friction is None else friction.torques(chain, dq)


def _tau_fast(chain: ClosedChain, s: _Sample, tau_f: np.ndarray) -> np.ndarray:
    tree = pin.rnea(chain.model, chain.data, s.q, s.dq, s.ddq) + tau_f
    return s.comp.L.T @ tree


def _tau_noc(chain: ClosedChain, s: _Sample, tau_f: np.ndarray) -> np.ndarray:
    t = twists(chain, s.q, s.dq)
    t_dot = twist_rates(chain, s.q, s.dq, s.ddq)
    blocks = body_inertias(chain, s.q)
    g = w_g(chain).reshape(-1, 6)
    wrench = np.empty_like(t)
    for i, (Mi, ti, tdi, gi) in enumerate(zip(blocks, t, t_dot, g, strict=True)):
        Omega_M_t = np.zeros(6)
        Omega_M_t[:3] = np.cross(ti[:3], Mi[:3, :3] @ ti[:3])
        wrench[i] = Mi @ tdi + Omega_M_t - gi
    Tm = K(chain, s.q) @ s.comp.L
    return Tm.T @ wrench.reshape(-1) + s.comp.L.T @ tau_f


def _closure_forces(chain: ClosedChain, s: _Sample, tau_f: np.ndarray) -> np.ndarray:
    if not chain.nc:
        return np.zeros(0)
    tree = pin.rnea(chain.model, chain.data, s.q, s.dq, s.ddq) + tau_f
    return s.comp.Phi_u_pinv.T @ tree[chain.idx_u]


def _check_method(method: str) -> None:
    if method not in ("fast", "noc"):
        raise InvalidChain(f'method must be "fast" or "noc"; got {method!r}')


def _inputs(chain: ClosedChain, named: dict[str, object]) -> tuple[list[np.ndarray], bool]:
    batches = [as_batch(v, chain.na, k) for k, v in named.items()]
    _, single = same_batch(batches, list(named))
    return [b for b, _ in batches], single


def _guess(chain: ClosedChain, q_guess: object) -> np.ndarray | None:
    return None if q_guess is None else as_vector(q_guess, chain.nq, "q_guess")


# ------------------------------------------------------------------------------ public


@dataclass(frozen=True)
class InverseDynamicsResult:
    """Actuator forces with the full state and the closure forces, for one sample or a batch.

    Shapes have a leading batch axis (N, ...) if the inputs had one.

    Attributes:
        tau_a: actuator forces, (na,) [N or N m].
        q: full configuration, (nq,).
        dq: full velocity, (nv,).
        ddq: full acceleration, (nv,).
        closure_forces: stacked lambda_k of all closures, (nc,) [N, N m]: on frame1's body, at
            its origin, in {B}; rows as ``chain.closure_rows``.
        chain: the chain used.
    """

    tau_a: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    closure_forces: np.ndarray
    chain: ClosedChain = field(repr=False, compare=False)

    def closure_force(self, k: int) -> np.ndarray:
        """Lambda of closure k, (3,) for a point, (6,) [force; moment] for a weld (or (N, .))."""
        return self.closure_forces[..., self.chain.closure_rows[k]]

    def constraint_residual(self) -> np.ndarray:
        """Norms of the position, velocity and acceleration closure residuals, (3,) or (N, 3).

        Position: |phi(q)| [m, rad]; velocity: |Phi dq|; acceleration: |Phi ddq + gamma|,
        all evaluated afresh by Pinocchio.
        """
        from .complement import Phi, drift

        q, dq, ddq = (np.atleast_2d(x) for x in (self.q, self.dq, self.ddq))
        out = np.zeros((q.shape[0], 3))
        if self.chain.nc:
            for k in range(q.shape[0]):
                P = Phi(self.chain, q[k])
                out[k] = (np.linalg.norm(self.chain.residual(q[k])),
                          np.linalg.norm(P @ dq[k]),
                          np.linalg.norm(P @ ddq[k] + drift(self.chain, q[k], dq[k])))
        return out[0] if self.tau_a.ndim == 1 else out


def inverse_dynamics_result(chain: ClosedChain, qa: np.ndarray, dqa: np.ndarray,
                            ddqa: np.ndarray, *, method: Method = "fast",
                            friction: Friction | None = None,
                            q_guess: np.ndarray | None = None) -> InverseDynamicsResult:
    """Like :func:`inverse_dynamics`, returning the full state and the closure forces too."""
    _check_method(method)
    (qa_b, dqa_b, ddqa_b), single = _inputs(chain, {"qa": qa, "dqa": dqa, "ddqa": ddqa})
    guess = _guess(chain, q_guess)
    n = qa_b.shape[0]
    tau = np.empty((n, chain.na))
    Q, V, A = np.empty((n, chain.nq)), np.empty((n, chain.nv)), np.empty((n, chain.nv))
    lam = np.empty((n, chain.nc))
    solve = _tau_fast if method == "fast" else _tau_noc
    for k in range(n):
        row = None if single else k
        with np.errstate(over="ignore", invalid="ignore"):
            s = _sample(chain, qa_b[k], dqa_b[k], ddqa_b[k], guess, row)
        check_result((s.dq, s.ddq), "qa, dqa, ddqa", row)
        with np.errstate(over="ignore", invalid="ignore"):
            tau_f = _friction_torque(chain, friction, s.dq)
            tau[k] = solve(chain, s, tau_f)
            lam[k] = _closure_forces(chain, s, tau_f)
        check_result((tau[k], lam[k]), "qa, dqa, ddqa", row)
        Q[k], V[k], A[k] = s.q, s.dq, s.ddq
        if guess is not None:
            guess = s.q  # continuation along a batch: stay in the chosen assembly mode
    if single:
        return InverseDynamicsResult(tau[0], Q[0], V[0], A[0], lam[0], chain)
    return InverseDynamicsResult(tau, Q, V, A, lam, chain)


def inverse_dynamics(chain: ClosedChain, qa: np.ndarray, dqa: np.ndarray, ddqa: np.ndarray,
                     *, method: Method = "fast", friction: Friction | None = None,
                     q_guess: np.ndarray | None = None) -> np.ndarray:
    """Actuator forces for a motion of the independent coordinates (eq. 27, 29, 30).

    Args:
        chain: the closed chain.
        qa: actuated positions, (na,) or (N, na) [m or rad].
        dqa: actuated velocities, same shape [m/s or rad/s].
        ddqa: actuated accelerations, same shape [m/s^2 or rad/s^2].
        method: ``"fast"`` for L^T rnea(q, dq, ddq), ``"noc"`` for the paper's literal
            T^T (M t_dot + Omega M t - w_g). They agree to rounding.
        friction: optional joint friction; default none.
        q_guess: full configuration (nq,) to start the completion from (picks the assembly
            mode); along a batch each sample then starts from the previous solution. Without
            it, the chain's closed form (if any) or Newton from ``chain.q_reference``.

    Returns:
        tau_a, the generalized force of each actuated joint, (na,) or (N, na) [N or N m].

    Raises:
        ShapeError: inputs of the wrong shape, mismatched batches, NaN or inf, or so large
            that the results overflow (the error names the sample).
        NotConverged: the loops could not be closed for some sample.
        SingularConfiguration: Phi_u is singular at some sample.
    """
    _check_method(method)
    (qa_b, dqa_b, ddqa_b), single = _inputs(chain, {"qa": qa, "dqa": dqa, "ddqa": ddqa})
    guess = _guess(chain, q_guess)
    tau = np.empty((qa_b.shape[0], chain.na))
    solve = _tau_fast if method == "fast" else _tau_noc
    for k in range(qa_b.shape[0]):
        row = None if single else k
        with np.errstate(over="ignore", invalid="ignore"):
            s = _sample(chain, qa_b[k], dqa_b[k], ddqa_b[k], guess, row)
        check_result((s.dq, s.ddq), "qa, dqa, ddqa", row)
        with np.errstate(over="ignore", invalid="ignore"):
            tau[k] = solve(chain, s, _friction_torque(chain, friction, s.dq))
        check_result((tau[k],), "qa, dqa, ddqa", row)
        if guess is not None:
            guess = s.q
    return tau[0] if single else tau


def forward_dynamics(chain: ClosedChain, qa: np.ndarray, dqa: np.ndarray, tau_a: np.ndarray,
                     *, method: Method = "fast", friction: Friction | None = None,
                     q_guess: np.ndarray | None = None) -> np.ndarray:
    """Actuated accelerations under given actuator forces (eq. 33 solved for ddqa).

    ``method="fast"``: I = L^T crba L and the bias b = tau_a(ddqa = 0) from rnea;
    ``method="noc"``: I, C, tau_g of :func:`joint_space_model`. Both solve
    I ddqa = tau_a - b by Cholesky.

    Args:
        chain: the closed chain.
        qa, dqa: actuated positions and velocities, (na,) or (N, na).
        tau_a: actuator forces, same shape [N or N m].
        method, friction, q_guess: as in :func:`inverse_dynamics`.

    Returns:
        ddqa, (na,) or (N, na).

    Raises:
        ShapeError, NotConverged, SingularConfiguration: as :func:`inverse_dynamics`; also
            SingularConfiguration if the generalized inertia I is not positive definite.
    """
    _check_method(method)
    (qa_b, dqa_b, tau_b), single = _inputs(chain, {"qa": qa, "dqa": dqa, "tau_a": tau_a})
    guess = _guess(chain, q_guess)
    out = np.empty_like(qa_b)
    for k in range(qa_b.shape[0]):
        with np.errstate(over="ignore", invalid="ignore"):
            s = _sample(chain, qa_b[k], dqa_b[k], np.zeros(chain.na), guess)
        check_result((s.dq, s.ddq), "qa, dqa, tau_a", None if single else k)
        with np.errstate(over="ignore", invalid="ignore"):
            tau_f = _friction_torque(chain, friction, s.dq)
            if method == "fast":
                bias = _tau_fast(chain, s, tau_f)
                Mq = pin.crba(chain.model, chain.data, s.q)
                inertia = s.comp.L.T @ Mq @ s.comp.L
            else:
                jsm = _joint_space(chain, s)
                bias = jsm[1] @ dqa_b[k] - jsm[2] + s.comp.L.T @ tau_f
                inertia = jsm[0]
            rhs = tau_b[k] - bias
        check_result((s.dq, rhs), "qa, dqa, tau_a", None if single else k)
        out[k] = _spd_solve(inertia, rhs, s.q)
        check_result((out[k],), "qa, dqa, tau_a", None if single else k)
        if guess is not None:
            guess = s.q
    return out[0] if single else out


def _spd_solve(inertia: np.ndarray, rhs: np.ndarray, q: np.ndarray) -> np.ndarray:
    sym = 0.5 * (inertia + inertia.T)
    try:
        c = np.linalg.cholesky(sym)
    except np.linalg.LinAlgError:
        eig = np.linalg.eigvalsh(sym)
        cond = float("inf") if eig[0] <= 0 else float(eig[-1] / eig[0])
        raise SingularConfiguration(q, cond, float("inf"),
                                    what="the generalized inertia I (not positive definite)"
                                    ) from None
    return np.linalg.solve(c.T, np.linalg.solve(c, rhs))


def _joint_space(chain: ClosedChain, s: _Sample) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """I, C, tau_g (eq. 32) at one completed state."""
    Lm = s.comp.L
    Km = K(chain, s.q)
    Tm = Km @ Lm
    T_dot = K_dot(chain, s.q, s.dq) @ Lm + Km @ L_dot(chain, s.q, s.dq, s.comp)
    blocks = body_inertias(chain, s.q)
    t = (Km @ s.dq).reshape(-1, 6)
    nb = len(blocks)
    MT = np.empty((6 * nb, chain.na))
    MT_dot = np.empty((6 * nb, chain.na))
    OmMT = np.zeros((6 * nb, chain.na))
    for i, Mi in enumerate(blocks):
        rows = slice(6 * i, 6 * i + 6)
        MT[rows] = Mi @ Tm[rows]
        MT_dot[rows] = Mi @ T_dot[rows]
        OmMT[6 * i:6 * i + 3] = pin.skew(t[i, :3]) @ MT[6 * i:6 * i + 3]
    inertia = Tm.T @ MT
    coriolis = Tm.T @ MT_dot + Tm.T @ OmMT
    tau_g = Tm.T @ w_g(chain)
    return 0.5 * (inertia + inertia.T), coriolis, tau_g


@dataclass(frozen=True)
class JointSpaceModel:
    """The joint-space model I ddqa + C dqa - tau_g = tau_a (eq. 32-33).

    Shapes have a leading batch axis if the inputs had one.

    Attributes:
        I: generalized inertia T^T M T, (na, na), symmetric positive definite.
        C: Coriolis and centrifugal matrix T^T M T_dot + T^T Omega M T, (na, na); with this
            choice I_dot - 2 C is skew-symmetric.
        tau_g: gravity term T^T w_g, (na,) (the force gravity exerts on the actuated joints).
        q: full configuration, (nq,).
        dq: full velocity, (nv,).
    """

    I: np.ndarray  # noqa: E741 (the paper's name, eq. 33)
    C: np.ndarray
    tau_g: np.ndarray
    q: np.ndarray
    dq: np.ndarray

    def tau_a(self, dqa: np.ndarray, ddqa: np.ndarray) -> np.ndarray:
        """I ddqa + C dqa - tau_g (no friction), (na,) or (N, na)."""
        return (np.einsum("...ij,...j->...i", self.I, ddqa)
                + np.einsum("...ij,...j->...i", self.C, dqa) - self.tau_g)


def joint_space_model(chain: ClosedChain, qa: np.ndarray, dqa: np.ndarray, *,
                      q_guess: np.ndarray | None = None) -> JointSpaceModel:
    """I, C and tau_g of eq. 32-33 at a state of the independent coordinates.

    Args:
        chain: the closed chain.
        qa, dqa: actuated positions and velocities, (na,) or (N, na).
        q_guess: as in :func:`inverse_dynamics`.

    Raises:
        ShapeError, NotConverged, SingularConfiguration: as :func:`inverse_dynamics`.
    """
    (qa_b, dqa_b), single = _inputs(chain, {"qa": qa, "dqa": dqa})
    guess = _guess(chain, q_guess)
    n = qa_b.shape[0]
    Im, Cm, G = (np.empty((n, chain.na, chain.na)), np.empty((n, chain.na, chain.na)),
                 np.empty((n, chain.na)))
    Q, V = np.empty((n, chain.nq)), np.empty((n, chain.nv))
    for k in range(n):
        with np.errstate(over="ignore", invalid="ignore"):
            s = _sample(chain, qa_b[k], dqa_b[k], None, guess)
        check_result((s.dq,), "qa, dqa", None if single else k)
        with np.errstate(over="ignore", invalid="ignore"):
            Im[k], Cm[k], G[k] = _joint_space(chain, s)
        check_result((s.dq, Cm[k]), "qa, dqa", None if single else k)
        Q[k], V[k] = s.q, s.dq
        if guess is not None:
            guess = s.q
    if single:
        return JointSpaceModel(Im[0], Cm[0], G[0], Q[0], V[0])
    return JointSpaceModel(Im, Cm, G, Q, V)
