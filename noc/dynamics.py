"""Inverse and forward dynamics of a closed chain by the natural orthogonal complement.

The power balance of all bodies with the constraint forces eliminated (eq. 23-27) gives the
actuator forces

    tau_a = T^T (M t_dot + Omega M t - w_g) + L^T tau_f                      (eq. 27, 29, 30)

which is ``method="noc"``, the paper's literal form. Since the sum over bodies of
K_i^T (M_i t_dot_i + Omega_i M_i t_i - w_i^g) is the tree's inverse dynamics, the same forces are
tau_a = L^T (rnea(q, dq, ddq) + tau_f): ``method="fast"``. In joint space (eq. 32-33):

    I ddqa + C dqa - tau_g = tau_a,  I = T^T M T,  C = T^T M T_dot + T^T Omega M T,
    tau_g = T^T w_g.

Friction (eq. 27's w^f, dropped by the paper) is optional: :class:`noc.Friction`, viscous and
Coulomb per joint (:mod:`noc.friction`), the force each joint's friction takes from the
actuators.

Sizes: qa, dqa, ddqa, tau_a have na entries (the actuated joints are one-dof); the completed q
has nq, dq, ddq, tau_f and the tree's forces nv (they differ when the tree has a free-flyer,
spherical or planar joint); lambda has nc.

The closure forces that the NOC eliminates are recovered afterwards from the tree equation
M ddq + h + tau_f = S^T tau_a + Phi^T lambda (least squares on the passive rows). Redundant
closure rows (rank Phi < nc) leave the actuator forces unique but the closure forces
statically indeterminate along the null space of Phi^T: the minimum-norm lambda is returned,
with a mask of the determined components (:class:`InverseDynamicsResult`).
lambda_k is the force (and, for a weld, the moment) that closure k exerts on the body of its
frame1, at the frame's origin, in {B} [N, N m]; the body of frame2 receives the opposite.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from scipy.linalg import lapack

from .chain import ClosedChain, check_chain
from .errors import (
    InvalidChain,
    NocError,
    ShapeError,
    SingularConfiguration,
    at_sample,
    shown,
)
from .friction import Friction
from .state import State
from .validation import as_batch, as_vector, check_result, same_batch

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


# ------------------------------------------------------------------------------ the loop


def _check_method(method: str) -> None:
    if method not in ("fast", "noc"):
        raise InvalidChain(f'method must be "fast" or "noc"; got {shown(method)}')


def _friction(chain: ClosedChain, friction: Friction | None
              ) -> Callable[[np.ndarray], np.ndarray] | None:
    """tau_f(dq) with the coefficients resolved once, or None."""
    if friction is None:
        return None
    if not isinstance(friction, Friction):
        raise ShapeError("friction", "a noc.Friction or None", type(friction).__name__)
    return friction.law(chain)


def validated(chain: ClosedChain, named: dict[str, object], q_guess: object
              ) -> tuple[list[np.ndarray], bool, np.ndarray | None]:
    """The inputs of a public function checked once: batches (N, na), single, q_guess.

    A single sample comes back as a list holding its vector (indexable and sized like a batch
    of one, without a copy).

    Raises:
        InvalidChain: ``chain`` is not a :class:`noc.ClosedChain`.
        ShapeError: wrong shapes, batches of different lengths, NaN or inf (naming the row).
    """
    check_chain(chain)
    na = chain.na
    if q_guess is None:
        # single float64 samples, the common case: one finiteness pass over all of them
        shape, flat, rows = (na,), [], []
        for v in named.values():
            if type(v) is not np.ndarray or v.dtype != np.float64 or v.shape != shape:
                break
            flat += v.tolist()
            rows.append([v])  # a batch of one: indexable like the (N, na) arrays
        else:
            if all(map(math.isfinite, flat)):
                return rows, True, None
    batches = [as_batch(v, na, k) for k, v in named.items()]
    _, single = same_batch(batches, list(named))
    guess = None if q_guess is None else as_vector(q_guess, chain.nq, "q_guess")
    return [b for b, _ in batches], single, guess


def for_each_sample(chain: ClosedChain, qa: np.ndarray, dqa: np.ndarray,
                    ddqa: np.ndarray | None, guess: np.ndarray | None, single: bool,
                    names: str, step: Callable[[int, State], tuple[np.ndarray, ...]]) -> None:
    """Run ``step(k, state)`` on the state of every sample of validated batches.

    The one per-sample loop of the public functions. qa, dqa (and ddqa, or None for states
    without accelerations) are (N, na); sample k's state is completed from them; with a
    guess, each sample starts Newton from the previous sample's q (continuation along the
    batch keeps the assembly mode). ``step`` returns the arrays it computed, which must be
    finite (else an overflow is reported); they must include dq and ddq where these are
    returned to the caller (an overflow in them reaches the forces too).

    Raises:
        NocError: any error of a sample; in a batch with ``sample`` set to its row.
    """
    complete = State._complete
    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(len(qa)):
            row = None if single else k
            try:
                s = complete(chain, qa[k], dqa[k], None if ddqa is None else ddqa[k], guess)
                check_result(step(k, s), names, row)
            except NocError as exc:
                raise at_sample(exc, row) from None
            if guess is not None:
                guess = s.q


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
            its origin, in {B}; rows as ``chain.closure_rows``. With redundant closure rows,
            the minimum-norm solution.
        chain: the chain used.
        closure_forces_determined: which components of ``closure_forces`` are determined,
            (nc,) bool: True where all solutions agree (orthogonal to the null space of
            Phi^T, from an SVD of Phi at the sample; :meth:`noc.State.closure_forces_determined`),
            False where the component is statically indeterminate. All True without
            redundant rows.
    """

    tau_a: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    closure_forces: np.ndarray
    chain: ClosedChain = field(repr=False, compare=False)
    closure_forces_determined: np.ndarray = field(default=None, repr=False)  # type: ignore

    def closure_force(self, k: int) -> np.ndarray:
        """Lambda of closure k, (3,) for a point, (6,) [force; moment] for a weld (or (N, .))."""
        return self.closure_forces[..., self.chain.closure_rows[k]]

    def constraint_residual(self) -> np.ndarray:
        """Norms of the position, velocity and acceleration closure residuals, (3,) or (N, 3).

        Position: ``|phi(q)|`` [m, rad]; velocity: ``|Phi dq|``; acceleration:
        ``|Phi ddq + gamma|``, all evaluated afresh by Pinocchio.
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
    (qa_b, dqa_b, ddqa_b), single, guess = validated(
        chain, {"qa": qa, "dqa": dqa, "ddqa": ddqa}, q_guess)
    fric = _friction(chain, friction)
    n = len(qa_b)
    tau = np.empty((n, chain.na))
    Q, V, A = np.empty((n, chain.nq)), np.empty((n, chain.nv)), np.empty((n, chain.nv))
    lam = np.empty((n, chain.nc))
    determined = np.ones((n, chain.nc), dtype=bool)
    redundant = chain.nc > chain.nv - chain.na  # else every component is determined

    def step(k: int, s: State) -> tuple[np.ndarray, ...]:
        tau_f = None if fric is None else fric(s.dq)
        tau[k] = s.inverse_dynamics(tau_f, method)
        lam[k] = s.closure_forces(tau_f)
        if redundant:
            determined[k] = s.closure_forces_determined()
        Q[k], V[k], A[k] = s.q, s.dq, s.ddq
        return tau[k], lam[k], V[k], A[k]

    for_each_sample(chain, qa_b, dqa_b, ddqa_b, guess, single, "qa, dqa, ddqa", step)
    if single:
        return InverseDynamicsResult(tau[0], Q[0], V[0], A[0], lam[0], chain, determined[0])
    return InverseDynamicsResult(tau, Q, V, A, lam, chain, determined)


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
        InvalidChain: ``chain`` is not a :class:`noc.ClosedChain`, or an unknown method.
        ShapeError: inputs of the wrong shape, mismatched batches, NaN or inf, or so large
            that the results overflow (the error names the sample).
        NotConverged: the loops could not be closed for some sample.
        SingularConfiguration: Phi_u is singular at some sample, or (redundant closure rows)
            the closures lock the actuated joints there.
        MobilityError: the chain's degrees of freedom, counted at the first state that closes
            the loops (unless counted at construction), differ from its actuated joints
            (redundant actuation is not supported: no minimum-norm actuator forces).
        In a batch, every error has ``sample`` set to the offending row.
    """
    _check_method(method)
    (qa_b, dqa_b, ddqa_b), single, guess = validated(
        chain, {"qa": qa, "dqa": dqa, "ddqa": ddqa}, q_guess)
    fric = _friction(chain, friction)
    tau = np.empty((len(qa_b), chain.na))

    def step(k: int, s: State) -> tuple[np.ndarray, ...]:
        tau[k] = s.inverse_dynamics(None if fric is None else fric(s.dq), method)
        return (tau[k],)

    for_each_sample(chain, qa_b, dqa_b, ddqa_b, guess, single, "qa, dqa, ddqa", step)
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
        InvalidChain, ShapeError, NotConverged, SingularConfiguration: as
            :func:`inverse_dynamics`; also SingularConfiguration if the generalized inertia I
            is not positive definite.
    """
    _check_method(method)
    (qa_b, dqa_b, tau_b), single, guess = validated(
        chain, {"qa": qa, "dqa": dqa, "tau_a": tau_a}, q_guess)
    fric = _friction(chain, friction)
    out = np.empty((len(qa_b), chain.na))

    def step(k: int, s: State) -> tuple[np.ndarray, ...]:
        tau_f = None if fric is None else fric(s.dq)
        if method == "fast":
            bias = s.bias(tau_f)  # tau_a at ddqa = 0 (the state has ddqa = 0)
            inertia = s.generalized_inertia()  # symmetric
        else:
            inertia, coriolis, tau_g = s.joint_space_model()
            bias = coriolis @ dqa_b[k] - tau_g
            if tau_f is not None:
                bias = bias + s.L.T @ tau_f
        rhs = tau_b[k] - bias
        check_result((rhs,), "qa, dqa, tau_a", None)
        out[k] = spd_solve(inertia, rhs, s.q, symmetric=True)
        return (out[k],)

    # the fast bias needs ddq at ddqa = 0; the joint-space route needs no ddq
    zero = np.zeros((len(qa_b), chain.na)) if method == "fast" else None
    for_each_sample(chain, qa_b, dqa_b, zero, guess, single, "qa, dqa, tau_a", step)
    return out[0] if single else out


def spd_solve(inertia: np.ndarray, rhs: np.ndarray, q: np.ndarray,
              symmetric: bool = False) -> np.ndarray:
    """The x with I x = rhs for a symmetric positive definite I (na, na), by Cholesky.

    I is symmetrized first unless ``symmetric`` says it already is.

    Raises:
        SingularConfiguration: I is not positive definite (its condition number is reported).
    """
    sym = inertia if symmetric else 0.5 * (inertia + inertia.T)
    c, info = lapack.dpotrf(sym, lower=1)
    if info == 0:  # two triangular solves; LAPACK's would thread (see noc._linalg)
        y, info = lapack.dtrtrs(c, rhs, lower=1)
        if info == 0:
            x, info = lapack.dtrtrs(c, y, lower=1, trans=1)
            if info == 0:
                return x
    eig = np.linalg.eigvalsh(sym)
    cond = float("inf") if eig[0] <= 0 else float(eig[-1] / eig[0])
    raise SingularConfiguration(q, cond, float("inf"),
                                what="the generalized inertia I (not positive definite)")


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

    Computed by :meth:`noc.State.joint_space_model` (from Pinocchio's tree terms projected by
    L, equal to the body sums of eq. 32).

    Args:
        chain: the closed chain.
        qa, dqa: actuated positions and velocities, (na,) or (N, na).
        q_guess: as in :func:`inverse_dynamics`.

    Raises:
        InvalidChain, ShapeError, NotConverged, SingularConfiguration: as
            :func:`inverse_dynamics`.
    """
    (qa_b, dqa_b), single, guess = validated(chain, {"qa": qa, "dqa": dqa}, q_guess)
    n = len(qa_b)
    Im, Cm, G = (np.empty((n, chain.na, chain.na)), np.empty((n, chain.na, chain.na)),
                 np.empty((n, chain.na)))
    Q, V = np.empty((n, chain.nq)), np.empty((n, chain.nv))

    def step(k: int, s: State) -> tuple[np.ndarray, ...]:
        Im[k], Cm[k], G[k] = s.joint_space_model()
        Q[k], V[k] = s.q, s.dq
        return Cm[k], Im[k], V[k]

    for_each_sample(chain, qa_b, dqa_b, None, guess, single, "qa, dqa", step)
    if single:
        return JointSpaceModel(Im[0], Cm[0], G[0], Q[0], V[0])
    return JointSpaceModel(Im, Cm, G, Q, V)
