"""Inverse dynamics of a closed chain by the natural orthogonal complement (eq. 27-30).

The power balance of all bodies with the constraint forces eliminated (eq. 23-27) gives the
actuator forces

    tau_a = T^T (M t_dot + Omega M t - w_g) + L^T tau_f                      (eq. 27, 29, 30)

which is ``method="noc"``, the paper's literal form. Since the sum over bodies of
K_i^T (M_i t_dot_i + Omega_i M_i t_i - w_i^g) is the tree's inverse dynamics, the same forces are
tau_a = L^T (rnea(q, dq, ddq) + tau_f): ``method="fast"``.

The closure forces that the NOC eliminates are recovered afterwards from the tree equation
M ddq + h + tau_f = S^T tau_a + Phi^T lambda (least squares on the passive rows). Redundant
closure rows (rank Phi < nc) leave the actuator forces unique but the closure forces
statically indeterminate along the null space of Phi^T: the minimum-norm lambda is returned,
with a mask of the determined components (:class:`InverseDynamicsResult`).
lambda_k is the force (and, for a weld, the moment) that closure k exerts on the body of its
frame1, at the frame's origin, in {B} [N, N m]; the body of frame2 receives the opposite.

Idle coordinates (``chain.idle``, :mod:`noc.model.idle`): hybrid dynamics, ddqa prescribed and
no force on the idle coordinates, whose velocities are ``dq_idle`` (default zero) and whose
accelerations follow (:mod:`noc.sample.hybrid`). Redundant actuation
(``chain.internal_forces`` > 0): the least 2-norm actuator forces, or the least weighted norm
with ``actuator_weights``; the result carries the internal-force directions.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..compiled import agree, comparing
from ..compiled.hybrid import inverse_hybrid
from ..compiled.inverse import inverse_fast
from ..compiled.lean import inverse_lean, inverse_noc_lean
from ..compiled.noc_method import inverse_noc
from ..model.chain import ClosedChain
from ..model.tracking import signature
from ..sample.complement import Phi, drift
from ..sample.state import State
from .friction import Friction
from .samples import Method, checked, for_each_sample, general_inputs

__all__ = ["InverseDynamicsResult", "inverse_dynamics", "inverse_dynamics_result"]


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
            its origin, in {B} for a point or a weld; in c1 for the other kinds (forces at
            frame2's origin, moments about the named axes) and on joint1 for a coupling; rows
            as ``chain.closure_rows``, named by ``chain.closure_row_names``. With redundant
            closure rows, the minimum-norm solution.
        chain: the chain used.
        closure_forces_determined: which components of ``closure_forces`` are determined,
            (nc,) bool: True where all solutions agree (orthogonal to the null space of
            Phi^T, from an SVD of Phi at the sample; :meth:`noc.State.closure_forces_determined`),
            False where the component is statically indeterminate. All True without
            redundant rows.
        mode: the assembly mode of each sample, () or (N,) int: its signature, the sign of
            det Phi_u (:func:`noc.model.tracking.signature`; +1 or -1, 0 if singular). One
            value along a motion (the completion never switches silently).
        internal_forces: the internal-force directions of redundant actuation, (na, k) or
            (N, na, k), orthonormal: tau_a + internal_forces @ c (any c (k,)) produces the same
            motion (k = ``chain.internal_forces``; 0 without redundant actuation).
        idle_velocity: the idle velocities N^T dq, (ni,) or (N, ni) [rad/s], in the order of
            ``chain.idle`` (the given ``dq_idle``).
        idle_acceleration: the idle accelerations N^T ddq, (ni,) or (N, ni) [rad/s^2], from
            the hybrid dynamics (no force on the idle coordinates).
    """

    tau_a: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    closure_forces: np.ndarray
    chain: ClosedChain = field(repr=False, compare=False)
    closure_forces_determined: np.ndarray = field(default=None, repr=False)  # type: ignore
    mode: np.ndarray = field(default=None, repr=False)  # type: ignore
    internal_forces: np.ndarray = field(default=None, repr=False)  # type: ignore
    idle_velocity: np.ndarray = field(default=None, repr=False)  # type: ignore
    idle_acceleration: np.ndarray = field(default=None, repr=False)  # type: ignore

    def closure_force(self, k: int) -> np.ndarray:
        """Lambda of closure k, (its rows,) or (N, its rows).

        (3,) for a point, (6,) [force; moment] for a weld, the kind's rows
        (``chain.closure_row_names``) for the others.
        """
        return self.closure_forces[..., self.chain.closure_rows[k]]

    def constraint_residual(self) -> np.ndarray:
        """Norms of the position, velocity and acceleration closure residuals, (3,) or (N, 3).

        Position: ``|phi(q)|`` [m, rad]; velocity: ``|Phi dq|``; acceleration:
        ``|Phi ddq + gamma|``, all evaluated afresh by Pinocchio.
        """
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
                            q_guess: np.ndarray | None = None,
                            dq_idle: np.ndarray | None = None,
                            actuator_weights: np.ndarray | None = None
                            ) -> InverseDynamicsResult:
    """Like :func:`inverse_dynamics`, returning the full state and the closure forces too."""
    (qa_b, dqa_b, ddqa_b), single, guess, fric = checked(
        chain, {"qa": qa, "dqa": dqa, "ddqa": ddqa}, q_guess, method, friction)
    n = len(qa_b)
    idle_b, weights = general_inputs(chain, n, dq_idle, actuator_weights)
    tau = np.empty((n, chain.na))
    Q, V, A = np.empty((n, chain.nq)), np.empty((n, chain.nv)), np.empty((n, chain.nv))
    lam = np.empty((n, chain.nc))
    determined = np.ones((n, chain.nc), dtype=bool)
    redundant = chain.nc > chain.nv - chain.na  # else every component is determined
    mode = np.ones(n, dtype=int)
    general: dict[str, list[np.ndarray]] = {"E": [], "v": [], "a": []}

    def step(k: int, s: State) -> tuple[np.ndarray, ...]:
        tau_f = None if fric is None else fric(s.dq)
        tau[k] = s.inverse_dynamics(tau_f, method)
        lam[k] = s.closure_forces(tau_f)
        if chain._idle is not None:
            general["E"].append(s.internal_force_directions())
            general["v"].append(s.idle_velocity())
            general["a"].append(s.idle_acceleration())
        if redundant or chain._idle is not None:
            determined[k] = s.closure_forces_determined()
        Q[k], V[k], A[k] = s.q, s.dq, s.ddq
        if chain.nc:
            mode[k] = signature(chain, s._P) if s._mode is None else s._mode
        return tau[k], lam[k], V[k], A[k]

    for_each_sample(chain, qa_b, dqa_b, ddqa_b, guess, single, "qa, dqa, ddqa", step,
                    dq_idle=idle_b, weights=weights, general=True)
    ni, k = len(chain.idle), chain.internal_forces
    E = np.array(general["E"]) if general["E"] else np.zeros((n, chain.na, k))
    iv = np.array(general["v"]) if general["v"] else np.zeros((n, ni))
    ia = np.array(general["a"]) if general["a"] else np.zeros((n, ni))
    if single:
        return InverseDynamicsResult(tau[0], Q[0], V[0], A[0], lam[0], chain, determined[0],
                                     mode[0], E[0], iv[0], ia[0])
    return InverseDynamicsResult(tau, Q, V, A, lam, chain, determined, mode, E, iv, ia)


def inverse_dynamics(chain: ClosedChain, qa: np.ndarray, dqa: np.ndarray, ddqa: np.ndarray,
                     *, method: Method = "fast", friction: Friction | None = None,
                     q_guess: np.ndarray | None = None, dq_idle: np.ndarray | None = None,
                     actuator_weights: np.ndarray | None = None) -> np.ndarray:
    """Actuator forces for a motion of the independent coordinates (eq. 27, 29, 30).

    A batch of independent samples (a closed form, no ``q_guess``) may run on several threads
    of the compiled kernel: ``NOC_KERNEL_THREADS`` (:mod:`noc.compiled.threads`).

    Args:
        chain: the closed chain.
        qa: actuated positions, (na,) or (N, na) [m or rad].
        dqa: actuated velocities, same shape [m/s or rad/s].
        ddqa: actuated accelerations, same shape [m/s^2 or rad/s^2].
        method: ``"fast"`` for L^T rnea(q, dq, ddq), ``"noc"`` for the paper's literal
            T^T (M t_dot + Omega M t - w_g). They agree to rounding.
        friction: optional joint friction; default none.
        q_guess: full configuration (nq,) near the assembly mode wanted. A batch is a motion:
            its first sample is reached from ``q_guess`` (else ``chain.q_reference``, the
            default mode) by continuation in qa, and each later sample from the previous one
            (:mod:`noc.model.tracking`); a change of mode raises
            :class:`~noc.errors.ModeChange`. A ``q_guess`` of shape (N, nq) makes the samples
            independent, each from its own row. Without it, a chain with a closed form uses
            it at every sample.
        dq_idle: the idle velocities, (ni,) for every sample or (N, ni) [rad/s], in the
            order of ``chain.idle``; default zero (dq orthogonal to the idle directions).
        actuator_weights: (na,) positive weights w: with redundant actuation the forces of
            least sum w_i tau_a,i^2 (default: least 2-norm); no effect otherwise.

    Returns:
        tau_a, the generalized force of each actuated joint, (na,) or (N, na) [N or N m].

    Raises:
        InvalidChain: ``chain`` is not a :class:`noc.ClosedChain`, or an unknown method.
        ShapeError: inputs of the wrong shape, mismatched batches, NaN or inf, or so large
            that the results overflow (the error names the sample).
        NotConverged: the loops could not be closed for some sample.
        ModeChange: the motion would leave its assembly mode between two samples (a
            crossing of a parallel singularity, or a jump the motion does not explain).
        SingularConfiguration: Phi_u is singular at some sample, or (redundant closure rows)
            the closures lock the actuated joints there.
        MobilityError: counted at the first state that closes the loops (unless counted at
            construction), a motion left free with the actuators locked is not idle.
        InconsistentActuation: redundant actuation, and qa, dqa or ddqa do not keep the
            closures (by how much, and the joint).
        In a batch, every error has ``sample`` set to the offending row.
    """
    plain = friction is None and dq_idle is None and actuator_weights is None
    # one plain sample: the lean compiled entries (None for anything else)
    fast = None
    if plain and method == "fast":
        fast = inverse_lean(chain, qa, dqa, ddqa, q_guess)
    elif plain and method == "noc":
        fast = inverse_noc_lean(chain, qa, dqa, ddqa, q_guess)
    if fast is not None and not comparing():
        return fast
    (qa_b, dqa_b, ddqa_b), single, guess, fric = checked(
        chain, {"qa": qa, "dqa": dqa, "ddqa": ddqa}, q_guess, method, friction)
    general = () if dq_idle is None and actuator_weights is None else \
        general_inputs(chain, len(qa_b), dq_idle, actuator_weights)
    if fast is None and method == "fast" and fric is None and chain._idle is not None:
        # idle coordinates or redundant actuation
        fast = inverse_hybrid(chain, qa_b, dqa_b, ddqa_b, guess, single, *(general or ()))
    elif fast is None and fric is None and not general:  # the compiled kernel, if it runs
        fast = (inverse_fast if method == "fast" else inverse_noc)(
            chain, qa_b, dqa_b, ddqa_b, guess, single)
    if fast is not None and not comparing():
        return fast
    tau = np.empty((len(qa_b), chain.na))

    def step(k: int, s: State) -> tuple[np.ndarray, ...]:
        tau[k] = s.inverse_dynamics(None if fric is None else fric(s.dq), method)
        return (tau[k],)

    if general:
        for_each_sample(chain, qa_b, dqa_b, ddqa_b, guess, single, "qa, dqa, ddqa", step,
                        dq_idle=general[0], weights=general[1], general=True)
    else:
        for_each_sample(chain, qa_b, dqa_b, ddqa_b, guess, single, "qa, dqa, ddqa", step,
                        general=True)
    out = tau[0] if single else tau
    if fast is not None:  # NOC_KERNEL=compare
        agree("noc.inverse_dynamics", {"tau_a": fast}, {"tau_a": out})
    return out
