"""A Pinocchio tree closed by loop closures, with a choice of actuated joints.

:class:`ClosedChain` holds what the paper's method needs: the model, its closures (eq. 2), and
the partition of the joint velocities into independent (actuated, ``q^a``) and dependent
(passive, ``q^u``) ones (eq. 1, 7). It completes the dependent coordinates from the independent
ones, either by a closed form that the robot provides or by Newton's method on the closure
residual, stepping on the configuration manifold with ``pin.integrate`` (so free-flyer,
spherical and planar joints work: nq may differ from nv).

Sizes: ``q`` has nq entries; ``dq``, ``ddq`` and every Jacobian column live in the tangent space
(nv). The actuated joints must be one-dof joints with nq = nv = 1 (prismatic or bounded
revolute), so ``qa``, ``dqa``, ``ddqa`` and ``tau_a`` all have n = ``chain.na`` entries, and
``chain.idx_qa`` (into q) and ``chain.idx_a`` (into dq) may differ. The passive indices
``chain.idx_u`` are tangent (nv) indices only: a passive free-flyer, spherical or planar joint
has no q-sized counterpart, so q is never indexed by ``idx_u``; it only changes through
``pin.integrate`` (and is compared by ``pin.difference``). Configurations given by the caller
(``q_reference``, ``q_guess``) are brought onto the manifold by ``pin.normalize`` (unit
quaternions and unit complex numbers); a closed-form completion must return one that already is.

Degrees of freedom: ``dof = nv - rank(Phi)`` (``chain.dof``). Every motion left free with the
actuators locked must be an idle spin (``chain.idle``, :mod:`noc.model.idle`), else
:class:`~noc.errors.MobilityError`; more actuated joints than the motions they drive is
redundant actuation (``chain.internal_forces``). Closure rows may be redundant (``nc > rank``:
a planar loop closed by a 3-D point or a weld, a parallelogram); the closure forces then have
statically indeterminate components (:meth:`noc.State.closure_forces_determined`). The count
(:class:`Mobility`, ``chain.mobility``) is made once: at construction by an SVD of Phi at
``q_reference`` if it closes the loops (within max(1e3 ``tol``, 1e-10)); otherwise at the first
closed state whose L is formed, where a NOC that solves proves dof = na without an SVD and a
failing one is told apart (by the SVD) from a singular configuration. Every state checks
cheaply that the NOC solves (Phi_u's factorisation and, with redundant rows, Phi_a in the range
of Phi_u), else :class:`~noc.errors.SingularConfiguration`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
import pinocchio as pin

from ..errors import (
    INTERNAL_FRAME_PREFIX,
    InvalidChain,
    MobilityError,
    NotConverged,
    ShapeError,
    UnknownName,
    shown,
)
from ..validation import as_vector
from .closing import MAX_ITER, solve_closure
from .closures import Closure, JointCoupling
from .equations import ClosureEquations
from .idle import IdleAnalysis, IdleCoordinate
from .mobility import RANK_RTOL, Mobility, check_mobility, count_mobility  # noqa: F401
from .newton import NewtonSteps
from .tracking import Start, follow, start_of

__all__ = ["RANK_RTOL", "ClosedChain", "Completion", "Mobility", "check_chain"]

#: A closed-form completion: actuated coordinates (na,) -> full configuration (nq,).
#: Optionally vectorised: a completion with an attribute ``batch``, a callable
#: (N, na) -> (N, nq) (or None to decline), gives the configurations of a whole batch at once
#: (the compiled path's batches use it; its rows must equal the per-sample results).
#: Optionally compiled: a completion with an attribute ``native``, a tuple (address, context,
#: owner), gives the compiled kernel a C function
#: ``long long f(const double *qa, double *q, const double *context)`` that writes q (nq,)
#: of qa (na,) and returns 0 (anything else: the sample goes the Python way, which calls the
#: completion itself and reports its errors). ``context`` is a float64 vector the kernel
#: copies and passes back, ``owner`` the object that keeps the code alive (a numba
#: ``cfunc``, say). The function must be thread-safe and give the completion's own q; the
#: kernel then uses it in place of the Python call, one sample or a batch. A ``native`` of
#: another form is an InvalidChain at the first compiled call; the address itself is trusted
#: (a wrong one cannot be detected, and may crash the process).
Completion = Callable[[np.ndarray], np.ndarray]

_COM_FRAME = INTERNAL_FRAME_PREFIX + "{}"


def check_chain(chain: object, name: str = "chain") -> ClosedChain:
    """``chain`` itself if it is a :class:`ClosedChain`, else :class:`InvalidChain`.

    The message names the type received and what to pass; an object with a ``chain()`` method
    (a robot such as ``psp3_pin.Psp3``) is told to pass its chain.
    """
    if isinstance(chain, ClosedChain):
        return chain
    kind = type(chain).__name__
    hint = (f" (e.g. {kind}().chain('spherical'))" if callable(getattr(chain, "chain", None))
            else " (build one with noc.ClosedChain(model, closures, actuated) or "
                 "noc.chain_from_urdf)")
    raise InvalidChain(f"{name} must be a noc.ClosedChain{hint}; got {kind}")


class ClosedChain(NewtonSteps, ClosureEquations):
    """A Pinocchio tree, its loop closures and its actuated joints.

    Args:
        model: the open tree. It is copied: the chain adds one centre-of-mass frame per body
            to its copy (``chain.model``) and never changes the caller's model.
        closures: the loop closures, :class:`~noc.Closure` of any kind and
            :class:`~noc.JointCoupling` (may be empty: an open chain).
        actuated: names of the independent joints, in the order of ``qa`` and ``tau_a``.
        completion: optional closed form ``qa -> q``; without it, Newton's method is used.
        q_reference: configuration (nq,) that Newton starts from when no guess is given;
            default ``pin.neutral(model)``. Choose it in the assembly mode you want. It is
            normalized (``pin.normalize``: unit quaternions) on the way in.
        singular_threshold: largest condition number of ``Phi_u`` accepted before
            :class:`~noc.errors.SingularConfiguration` is raised (default 1e8).
        tol: closure residual accepted by the completion [m, rad] (default 1e-12).
        max_iter: Newton iterations before :class:`~noc.errors.NotConverged` (default 50).

    Raises:
        UnknownName: an actuated joint or a closure frame is not in the model.
        InvalidChain: an actuated joint is not a one-dof joint, or is given twice.
        MobilityError: a motion that the closures leave free with the actuators locked is not
            an idle spin (:mod:`noc.model.idle`), counted at ``q_reference`` if it closes the
            loops, or, when the closures have fewer rows than the passive velocities, at
            ``q_reference`` closed by least squares (a bound if it cannot be closed; see the
            module notes for the count at the first state).

    The chain keeps one ``pin.Data`` as a cache (``chain.data``): a chain is not thread-safe;
    use one chain per thread.
    """

    def __init__(self, model: pin.Model, closures: Sequence[Closure | JointCoupling],
                 actuated: Sequence[str], *,
                 completion: Completion | None = None, q_reference: np.ndarray | None = None,
                 singular_threshold: float = 1e8, tol: float = 1e-12, max_iter: int = 50):
        if not isinstance(model, pin.Model):
            raise InvalidChain(f"model must be a pinocchio.Model; got {type(model).__name__}")
        self.model = pin.Model(model)
        #: no quaternion or unit-complex joint: every q is on the manifold, normalize is a copy
        self._flat = self.model.nq == self.model.nv
        self.closures: tuple[Closure | JointCoupling, ...] = tuple(closures)
        for c in self.closures:
            if not isinstance(c, (Closure, JointCoupling)):
                raise InvalidChain("closures must be noc.Closure or noc.JointCoupling objects; "
                                   f"got {shown(c)}")
        self.actuated: tuple[str, ...] = tuple(actuated)
        self.completion = completion
        self.singular_threshold = float(singular_threshold)
        self.tol = float(tol)
        self.max_iter = int(max_iter)
        self._accepted = max(1e3 * self.tol, 1e-10)  # closure residual of a closed form
        self._check_actuated()
        self._add_com_frames()
        self.data = self.model.createData()
        # a second cache, used only by noc.State (so that users of chain.data cannot spoil it)
        self._state_data = self.model.createData()
        self._state_owner: object = None
        self.q_reference = (pin.neutral(self.model) if q_reference is None
                            else self._normalized(q_reference, "q_reference"))
        self._index_closures()  # the kinds' axes in frame2 and lengths at q_reference
        #: (q_reference, its closed Start), on first use
        self._closed_reference: tuple[np.ndarray, Start] | None = None
        #: the degrees of freedom (:class:`Mobility`), once counted (see the module notes)
        self.mobility: Mobility | None = None
        #: idle coordinates and redundancy (:mod:`noc.model.idle`), None for the common chain
        self._idle: IdleAnalysis | None = None
        self._count_pending = True  # the first closed state still has to count
        r = self._evaluate(self.q_reference)[0] if self.nc else np.zeros(0)
        if math.sqrt(float(r @ r)) <= self._accepted:
            self._set_mobility(self.count_mobility(self.q_reference, "reference"))
        elif self.nc < self.model.nv - self.na:
            # fewer rows than passive velocities: idle spins, or too few closures. Count at
            # the reference closed by least squares; without a closed pose, the rank of Phi
            # is at most nc
            try:
                closed = self.reference_start.q
            except NotConverged:
                raise MobilityError(self.nv - self.nc, self.nc, self.nv, self.actuated,
                                    exact=False) from None
            self._set_mobility(self.count_mobility(closed, "first state"))

    # --------------------------------------------------------------------------- mobility

    def count_mobility(self, q: np.ndarray, where: str = "reference") -> Mobility:
        """The degrees of freedom at q (nq,): :func:`noc.model.mobility.count_mobility`."""
        return count_mobility(self, q, where)

    def _set_mobility(self, mobility: Mobility) -> None:
        """Keep the count, or raise :class:`~noc.errors.MobilityError` (a real passive dof)."""
        self._count_pending = False
        self.mobility, self._idle = check_mobility(self, mobility)

    def _counted(self) -> None:
        """Count the degrees of freedom now if still pending (at the closed reference)."""
        if self._count_pending:
            self._set_mobility(self.count_mobility(self.reference_start.q, "first state"))

    @property
    def dof(self) -> int:
        """The degrees of freedom, nv - rank Phi (counted at the reference pose, closed)."""
        self._counted()
        return self.mobility.dof  # type: ignore[union-attr]

    @property
    def idle(self) -> tuple[IdleCoordinate, ...]:
        """The idle coordinates (:class:`noc.model.idle.IdleCoordinate`), () if none.

        Motions that the closures leave free with the actuators locked and that only spin
        bodies about their own lines (a rod with two ball ends). Their velocities are zero
        unless given (``dq_idle=``); their accelerations follow from the dynamics with no
        force on them (hybrid dynamics, :mod:`noc.model.idle`).
        """
        self._counted()
        return () if self._idle is None else self._idle.idle

    @property
    def internal_forces(self) -> int:
        """The number of internal-force directions of redundant actuation (0: none)."""
        self._counted()
        return 0 if self._idle is None else self._idle.internal

    # --------------------------------------------------------------------------- set-up

    def _check_actuated(self) -> None:
        names = list(self.model.names)[1:]
        if len(set(self.actuated)) != len(self.actuated):
            raise InvalidChain(f"actuated joints given twice: {list(self.actuated)}")
        if not self.actuated:
            raise InvalidChain("at least one actuated joint is needed")
        idx_v, idx_q = [], []
        for name in self.actuated:
            if not isinstance(name, str) or not self.model.existJointName(name):
                raise UnknownName(str(name), "joint", names)
            joint = self.model.joints[self.model.getJointId(name)]
            if joint.nq != 1 or joint.nv != 1:
                raise InvalidChain(
                    f'actuated joint "{name}" has nq={joint.nq}, nv={joint.nv}: an actuated '
                    "joint must be a one-dof joint (prismatic or bounded revolute)")
            idx_v.append(joint.idx_v)
            idx_q.append(joint.idx_q)
        self.idx_a = np.array(idx_v, dtype=int)
        self.idx_qa = np.array(idx_q, dtype=int)
        self.idx_u = np.array([i for i in range(self.model.nv) if i not in set(idx_v)], dtype=int)

    def _add_com_frames(self) -> None:
        self.com_frames: list[int] = []
        for j in range(1, self.model.njoints):
            placement = pin.SE3(np.eye(3), self.model.inertias[j].lever)
            frame = pin.Frame(_COM_FRAME.format(self.model.names[j]), j, placement,
                              pin.FrameType.OP_FRAME)
            self.com_frames.append(self.model.addFrame(frame, False))

    # --------------------------------------------------------------------------- sizes, names

    @property
    def na(self) -> int:
        """Number of actuated (independent) coordinates n."""
        return len(self.actuated)

    @property
    def nq(self) -> int:
        """Size of the configuration vector q."""
        return self.model.nq

    @property
    def body_names(self) -> list[str]:
        """Names of the bodies in the order of K's block rows (body i moves with joint i)."""
        return list(self.model.names)[1:]

    @property
    def velocity_names(self) -> list[str]:
        """A label for each entry of dq, the joint name (with ``[k]`` for multi-dof joints)."""
        labels = []
        for j in range(1, self.model.njoints):
            nv = self.model.joints[j].nv
            name = self.model.names[j]
            labels += [name] if nv == 1 else [f"{name}[{k}]" for k in range(nv)]
        return labels

    def qa_of(self, q: np.ndarray) -> np.ndarray:
        """The actuated coordinates of a full configuration q (nq,), shape (na,)."""
        return np.asarray(q)[self.idx_qa]

    def _normalized(self, q: object, name: str) -> np.ndarray:
        """A copy of q (nq,) on the configuration manifold (``pin.normalize``).

        Only quaternions (free-flyer, spherical joints) and unit complex numbers (unbounded
        revolute, planar joints) change; with one-dof joints only this is an exact copy.

        Raises:
            ShapeError: q is not of shape (nq,) or not finite, or one of its quaternion or
                unit-complex blocks is zero (it has no direction to normalize).
        """
        q = as_vector(q, self.nq, name)
        out = pin.normalize(self.model, q)
        if not pin.isNormalized(self.model, out, 1e-10):
            raise ShapeError(name, "a configuration whose quaternion and unit-complex blocks are "
                             "non-zero", "a zero block")
        return out

    # --------------------------------------------------------------------------- completion

    def assemble(self, qa: np.ndarray, q_guess: np.ndarray | None = None, *,
                 tol: float | None = None, max_iter: int = MAX_ITER) -> np.ndarray:
        """A q (nq,) closing the loops at qa, in the mode of the start: :func:`noc.assemble`.

        The one completion routine (:mod:`noc.model.tracking`) from ``q_guess`` or
        ``chain.q_reference``, never the closed form. Arguments, result and errors as
        :func:`noc.assemble`.
        """
        qa = as_vector(qa, self.na, "qa")
        start = self.q_reference if q_guess is None else as_vector(q_guess, self.nq, "q_guess")
        tol = self.tol if tol is None else float(tol)
        if not (math.isfinite(tol) and tol > 0.0):
            raise ShapeError("tol", "a positive finite number [m, rad]", tol)
        q = self._normalized(start, "q_guess")
        if tol > self.tol:  # a looser projection of the start than the chain's own
            r = self._evaluate(q)[0] if self.nc else np.zeros(0)
            if math.sqrt(float(r @ r)) > tol:
                q = solve_closure(self, q, np.arange(self.nv), tol, int(max_iter))
        return self._track(qa, q)[0]

    def complete(self, qa: np.ndarray, q_guess: np.ndarray | None = None) -> np.ndarray:
        """The full configuration q (nq,) that closes the loops with the given actuated qa.

        With ``q_guess`` (nq,) (normalized on the way in), the one completion routine
        (:mod:`noc.model.tracking`) keeps its mode: a ``q_guess`` that does not close the
        loops is first projected onto the closure (least squares), then its actuated
        coordinates are carried to ``qa`` by continuation (one predicted step from a close
        start, such as the previous sample of a motion, halved on a suspicion of a mode
        change). Without it, the closed-form completion if the chain has one, else the same
        routine from ``chain.q_reference``.

        Raises:
            ShapeError: qa or q_guess of the wrong shape, not finite, or (q_guess) with a zero
                quaternion.
            InvalidChain: the closed form returned a q of the wrong shape, not finite, or not
                normalized (a quaternion of norm other than 1).
            NotConverged: Newton's method did not bring the residual under ``chain.tol``, or
                the closed form returned a configuration that does not close the loops.
            ModeChange: the continuation would cross a parallel singularity or jump to
                another assembly mode.
        """
        qa = as_vector(qa, self.na, "qa")
        guess = None if q_guess is None else as_vector(q_guess, self.nq, "q_guess")
        q, checked = self._complete(qa, guess)
        if not checked:
            self.check_closed_form(q, float(np.linalg.norm(self.residual(q))) if self.nc
                                   else 0.0)
        return q

    def _complete(self, qa: np.ndarray, q_guess: np.ndarray | None,
                  data: pin.Data | None = None) -> tuple[np.ndarray, bool]:
        """The q of validated qa (q_guess finite (nq,) or None), and whether it was checked.

        A closed-form q is returned unchecked: the caller checks its residual with
        :meth:`check_closed_form` (``noc.State`` does it from its own closure evaluation).
        """
        if q_guess is None and self.completion is not None:
            return self._closed_form(qa), False
        start = self.q_reference if q_guess is None else self._normalized(q_guess, "q_guess")
        return self._track(qa, start, data)[0], True

    def _track(self, qa: np.ndarray, start: np.ndarray, data: pin.Data | None = None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The one completion routine from a normalized start: q, r, Phi (local) at q.

        The start is projected onto the closure if it does not close the loops (the
        reference pose's projection is kept), then continued to qa (:func:`tracking.follow`).
        """
        closed = self.reference_start if start is self.q_reference else start_of(self, start)
        return follow(self, closed.q, qa, data, P=closed.P, first=True)[:3]

    def _complete_near(self, qa: np.ndarray, q_closed: np.ndarray) -> np.ndarray:
        """The q at validated qa from a closed q (nq,) near it (the previous sample), its mode."""
        return follow(self, q_closed, qa)[0]

    @property
    def reference_start(self) -> Start:
        """The reference pose, closed: the start of the default assembly mode.

        Projected by least squares if ``q_reference`` does not close the loops
        (:func:`noc.model.tracking.start_of`), with the distance it moved [m, rad].
        """
        ref = self.q_reference
        if self._closed_reference is None or self._closed_reference[0] is not ref:
            self._closed_reference = (ref, start_of(self, ref))
        return self._closed_reference[1]

    def _closed_form(self, qa: np.ndarray) -> np.ndarray:
        """The completion's q for validated qa, checked (shape, finite, on the manifold).

        Raises:
            InvalidChain: the closed form returned a q of the wrong shape, not finite, or
                off the manifold.
        """
        q = self.completion(qa)  # type: ignore[misc]
        if type(q) is not np.ndarray or q.dtype != np.float64:
            q = np.asarray(q, dtype=float)
        if q.shape != (self.nq,) or not all(map(math.isfinite, q.tolist())):
            finite = bool(np.all(np.isfinite(q)))
            raise InvalidChain(f"the completion returned shape {q.shape} with finite="
                               f"{finite}; expected ({self.nq},)")
        if not self._flat and not pin.isNormalized(self.model, q, 1e-10):
            raise InvalidChain("the completion returned a configuration off the manifold "
                               "(a quaternion or unit complex number whose norm is not 1)")
        return q

    def check_closed_form(self, q: np.ndarray, residual: float) -> None:
        """Refuse a closed-form q whose closure residual norm [m, rad] is too large.

        Raises:
            NotConverged: ``residual`` is above max(1e3 ``tol``, 1e-10).
        """
        if not residual <= self._accepted:  # NaN too
            raise NotConverged(residual, 0, q, self.tol)

    def __repr__(self) -> str:
        kinds = ", ".join(f"coupling({c.joint1}, {c.joint2})" if isinstance(c, JointCoupling)
                          else f"{c.kind}({c.frame1}, {c.frame2})" for c in self.closures)
        return (f"ClosedChain(nq={self.nq}, nv={self.nv}, na={self.na}, nc={self.nc}, "
                f"actuated={list(self.actuated)}, closures=[{kinds}])")
