"""One sample of a closed chain: the state every NOC quantity at that sample reads from.

:class:`State` is built once from a configuration (and optionally velocities and
accelerations), in the spirit of pink's and mink's ``Configuration``. Building it runs one
``computeJointJacobians`` and, per closure, the Pinocchio 4 anchor constraint's ``calc`` and
``jacobian``; it factorises the passive block Phi_u of the constraint Jacobian once (LU;
normal equations or QR for redundant rows; :mod:`noc._linalg`), and from that factorisation
come the complement X = Phi_u^+ Phi_a (so dq_u = -X dq_a, L = [1; -X], eq. 9-11), the
dependent accelerations, the actuator forces tau_a = tau[a] - X^T tau[u] (eq. 27, 29), the
closure forces, the joint-space model (eq. 32-33) and the paper's matrices K, T, M, Omega,
w_g (eq. 14-31). Everything is computed when first asked for and kept.

:meth:`State.from_actuated` completes the state from the actuated coordinates, as the public
functions do: qa -> q by the one completion routine (``noc.model.tracking``: the chain's
closed form, or a predicted step corrected by Newton, in the start's assembly mode), dq = L dqa,
and ddq from one ``forwardKinematics(q, dq, [ddqa; 0])`` (Phi_a ddqa + gamma in one pass).

Redundant closure rows (nc > nv - na: a planar loop closed by a point or a weld, an
overconstrained parallelogram) are checked per sample at little cost: Phi_a must lie in the
range of Phi_u (|Phi - Phi_u Phi_u^+ Phi| <= 1e-8), so that rank Phi = nv - na and L spans
exactly the motions that keep the closures; the closure forces are then the minimum-norm ones
(:mod:`noc.sample.forces`). The chain's first closed state also counts its degrees of freedom
(:mod:`noc.model.mobility`).

Frames: internally the closure rows are in each closure's frame c1 (the anchors' convention,
sign p2 - p1), an orthogonal change of rows that changes neither L nor any least-squares
solution. What the state returns is in the documented {B} convention: :attr:`State.Phi` and
:meth:`State.closure_forces` as :func:`noc.Phi` and :class:`noc.InverseDynamicsResult`.

A state keeps Pinocchio's results in a cache of its chain that only states use; a later state
takes it over (the earlier one then recomputes what it is asked). Not thread-safe.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from .._linalg import PassiveFactor
from ..errors import ShapeError, SingularConfiguration
from ..model.chain import ClosedChain, check_chain
from ..model.equations import rows_to_local, rows_to_public
from ..model.mobility import Mobility
from ..model.tracking import follow
from ..validation import as_vector
from .bodies import BodyTerms
from .checks import ComplementChecks
from .forces import ForceTerms
from .hybrid import HybridTerms
from .rates import RateTerms

__all__ = ["State"]

_LWA = pin.LOCAL_WORLD_ALIGNED


class State(HybridTerms, ComplementChecks, ForceTerms, BodyTerms, RateTerms):
    """The closed chain at one sample: kinematics, closure Jacobians, split, factorisation, L.

    Args:
        chain: the closed chain.
        q: a configuration that closes the loops, (nq,); normalized (``pin.normalize``).
        dq: optional joint velocity, (nv,) (for the quantities that need one).
        ddq: optional joint acceleration, (nv,).

    Raises:
        InvalidChain: ``chain`` is not a :class:`noc.ClosedChain`.
        ShapeError: q, dq or ddq of the wrong shape or not finite.

    The complement is factorised on first use (:attr:`L` and everything built on it), so a
    state at a singular configuration still gives Phi and K; those raise
    :class:`~noc.errors.SingularConfiguration`.

    Attributes:
        chain: the chain.
        q: the configuration (nq,), normalized.
        dq: the velocity (nv,), or None.
        ddq: the acceleration (nv,), or None.
    """

    def __init__(self, chain: ClosedChain, q: np.ndarray, dq: np.ndarray | None = None,
                 ddq: np.ndarray | None = None):
        check_chain(chain)
        q = chain._normalized(q, "q")
        self._setup(chain, q, None)
        self.dq = None if dq is None else as_vector(dq, chain.nv, "dq").copy()
        self.ddq = None if ddq is None else as_vector(ddq, chain.nv, "ddq").copy()

    @classmethod
    def from_actuated(cls, chain: ClosedChain, qa: np.ndarray, dqa: np.ndarray | None = None,
                      ddqa: np.ndarray | None = None, *,
                      q_guess: np.ndarray | None = None,
                      dq_idle: np.ndarray | None = None) -> State:
        """The state completed from the actuated coordinates (eq. 9-11 and their rate).

        Args:
            chain: the closed chain.
            qa: actuated positions, (na,) [m or rad].
            dqa: actuated velocities, (na,), or None.
            ddqa: actuated accelerations, (na,), or None (needs dqa).
            q_guess: full configuration (nq,) near the assembly mode wanted; without it, the
                chain's closed form or the mode of ``chain.q_reference``
                (:mod:`noc.model.tracking`: projection, then continuation in qa).
            dq_idle: the idle velocities (ni,) [rad/s] (``chain.idle``), default zero.

        Raises:
            InvalidChain, ShapeError: as :class:`State`; ShapeError also for ddqa without dqa.
            NotConverged: the loops cannot be closed.
            ModeChange: the continuation from the start would leave its assembly mode.
            SingularConfiguration: Phi_u is singular (when dqa is given).
        """
        check_chain(chain)
        qa = as_vector(qa, chain.na, "qa")
        dqa = None if dqa is None else as_vector(dqa, chain.na, "dqa")
        ddqa = None if ddqa is None else as_vector(ddqa, chain.na, "ddqa")
        if ddqa is not None and dqa is None:
            raise ShapeError("dqa", "given with ddqa", None)
        guess = None if q_guess is None else as_vector(q_guess, chain.nq, "q_guess")
        idle = None if dq_idle is None else as_vector(dq_idle, len(chain.idle), "dq_idle")
        return cls._complete(chain, qa, dqa, ddqa, guess, dq_idle=idle)

    @classmethod
    def _complete(cls, chain: ClosedChain, qa: np.ndarray, dqa: np.ndarray | None,
                  ddqa: np.ndarray | None, guess: np.ndarray | None,
                  previous: State | np.ndarray | None = None,
                  dq_idle: np.ndarray | None = None) -> State:
        """from_actuated without validation (the public functions validate once).

        With ``previous`` (the state of the previous sample of a motion, or a closed q (nq,)
        near qa), one step of the completion from it (:func:`noc.model.tracking.follow`,
        predicted by the state's X), subdivided only on a suspicion; ``guess`` is then
        ignored.
        """
        data = chain._state_data
        closed_form = previous is None and guess is None and chain.completion is not None
        mode = None
        if isinstance(previous, np.ndarray):
            q, r, P, mode = follow(chain, previous, qa, data)
        elif previous is not None:
            X = previous._X
            if X is None and previous._factor is not None:  # from the factor at hand
                X = previous._factor.solve(previous._P[:, chain.idx_a])
            q, r, P, mode = follow(chain, previous.q, qa, data, P=previous._P, X=X,
                                   sig=previous._mode)
        elif closed_form:
            q = chain._closed_form(qa)
            if not chain._flat:
                q = pin.normalize(chain.model, q)
            if chain.nc:
                r, P = chain._evaluate(q, data, exact=False)
                res2 = float(r @ r)
                if res2 > chain._accepted ** 2 or res2 != res2:
                    chain.check_closed_form(q, math.sqrt(res2))
            else:
                r = P = None
        else:
            start = chain.q_reference if guess is None else chain._normalized(guess, "q_guess")
            q, r, P = chain._track(qa, start, data)
        self = cls.__new__(cls)
        if not chain.nc:
            pin.computeJointJacobians(chain.model, data, q)
            P = np.zeros((0, chain.nv))
        # as _setup, inline: this runs once per sample of every public function
        self.chain, self.q, self._data, self._P = chain, q, data, P
        chain._state_owner = self
        self._have = {"jac"}
        self._R1 = self._factor = self._X = None
        self._at_rest = False
        self._cache = {}
        self._closed = True
        self._mode = mode  # the signature, if the completion found it
        # a weld's residual from the closed-form check is the anchor's own (inexact) error
        self._r = None if chain._has_weld and closed_form else r
        self._weights = None
        self._N_previous = previous._cache.get("N") if isinstance(previous, State) else None
        if dqa is not None:
            self._actuated_rates(dqa, ddqa, owned=True)
            if chain._idle is not None:  # idle coordinates, redundant actuation
                self._general_rates(ddqa, dq_idle)
        else:
            self.dq = self.ddq = None
        return self

    def _setup(self, chain: ClosedChain, q: np.ndarray, P: np.ndarray | None) -> None:
        self.chain, self.q = chain, q
        self._r: np.ndarray | None = None  # the closure residual of the pass, if exact
        self._data = data = chain._state_data
        if not chain.nc:
            pin.computeJointJacobians(chain.model, data, q)
            P = np.zeros((0, chain.nv))
        elif P is None:
            self._r, P = chain._evaluate(q, data)
        chain._state_owner = self
        self._have = {"jac"}
        self._P = P  # Phi in the closures' frames (c1), (nc, nv)
        self._R1: np.ndarray | None = None
        self._factor: PassiveFactor | None = None
        self._X: np.ndarray | None = None
        self._at_rest = False
        self._cache: dict[str, object] = {}
        self._mode: int | None = None
        self._weights: np.ndarray | None = None
        self._N_previous: np.ndarray | None = None
        self._closed = (self._r is not None and chain.nc > 0
                        and float(self._r @ self._r) <= chain._accepted ** 2)

    # ------------------------------------------------------------------ Pinocchio's cache

    def _own(self, need: str) -> pin.Data:
        """The state data holding ``need`` ("jac": J and placements at q) for this state."""
        chain = self.chain
        if chain._state_owner is not self:
            self._have = set()
        if need not in self._have:
            if chain.nc:
                chain._evaluate(self.q, self._data)
            else:
                pin.computeJointJacobians(chain.model, self._data, self.q)
            chain._state_owner = self
            self._have = {"jac"}
        return self._data

    def _time_variation(self) -> pin.Data:
        """The state data after computeJointJacobiansTimeVariation(q, dq) and the frames."""
        data = self._own("jac")
        if "dJ" not in self._have:
            pin.computeJointJacobiansTimeVariation(self.chain.model, data, self.q,
                                                   self._need("dq"))
            pin.updateFramePlacements(self.chain.model, data)
            self._have.add("dJ")
        return data

    def _rotations(self) -> np.ndarray:
        """R1 (c1 to {B}) per 3-row block, (nc / 3, 3, 3); the row map (nc, nc) if general."""
        if self._R1 is None:
            self._own("jac")
            chain = self.chain
            R = chain._row_map() if chain._general else np.array(chain._rotations())
            self._R1 = R[chain._block_owner] if chain._has_weld and R.ndim == 3 else R
        return self._R1

    def _to_world(self, local: np.ndarray) -> np.ndarray:
        """Closure rows (nc,) or (nc, k) from the c1 frames to the public ones (p1 - p2)."""
        return rows_to_public(self._rotations(), local)

    def _to_local(self, world: np.ndarray) -> np.ndarray:
        """Closure rows (nc,) or (nc, k) from {B} to the c1 frames (the inverse of _to_world)."""
        return rows_to_local(self._rotations(), world)

    # ------------------------------------------------------------------ the complement

    @property
    def factor(self) -> PassiveFactor:
        """The factorisation of Phi_u (LU, QR, or the SVD where the estimate is poor).

        Raises:
            SingularConfiguration: Phi_u is (nearly) rank deficient here.
            MobilityError: so, at the chain's first closed state, because the chain's degrees
                of freedom differ from its actuated joints (:mod:`noc.model.chain`).
        """
        if self._factor is None:
            chain = self.chain
            if chain._idle is None:
                try:
                    self._factor = PassiveFactor(self._P[:, chain.idx_u], self.q,
                                                 chain.singular_threshold)
                    return self._factor
                except SingularConfiguration as exc:
                    self._count_failure(exc)  # returns if the count found idle coordinates
            self._factor = self._general_factor()
        return self._factor

    @property
    def X(self) -> np.ndarray:
        """X = Phi_u^+ Phi_a, (nv - na, na): dq_u = -X dq_a (eq. 9).

        With redundant closure rows (nc > nv - na), Phi_a must lie in the range of Phi_u
        (checked per state: ``|Phi_a - Phi_u X|`` <= 1e-8 max(``|Phi|``, 1)); then
        rank Phi = nv - na and L spans exactly the motions that keep the closures.

        Raises:
            SingularConfiguration: Phi_u is (nearly) singular, or the closures lock the
                actuated joints here (Phi_a is not in the range of Phi_u).
            MobilityError: so, at the chain's first closed state, because the chain's degrees
                of freedom differ from its actuated joints.
        """
        if self._X is None:
            chain, P = self.chain, self._P
            if chain.nc > len(chain.idx_u):  # redundant rows
                M = self.factor.pinv @ P
                self._check_range(M)
                X = M[:, chain.idx_a]
            elif chain.nc:
                X = self.factor.solve(P[:, chain.idx_a])
            else:
                X = np.zeros((len(chain.idx_u), chain.na))
            self._X = X
            if chain._count_pending and self._closed:
                # the NOC solves at a closed state: rank Phi = nu, dof = na
                nu = len(chain.idx_u)
                chain._set_mobility(Mobility(nu, chain.na, chain.nc - nu, self.q.copy(),
                                             "first state"))
        return self._X

    @property
    def L(self) -> np.ndarray:
        """The joint orthogonal complement (eq. 11), (nv, na): dq = L dqa, Phi L = 0."""
        Lm = self._cache.get("L")
        if Lm is None:
            chain = self.chain
            Lm = _identity_rows(chain).copy()
            Lm[chain.idx_u] = -self.X
            self._cache["L"] = Lm
        return Lm  # type: ignore[return-value]

    @property
    def Phi(self) -> np.ndarray:
        """The constraint Jacobian (eq. 5-6), (nc, nv), rows in {B} (:func:`noc.Phi`)."""
        if "Phi" not in self._cache:
            self._cache["Phi"] = self._to_world(self._P) if self.chain.nc else self._P.copy()
        return self._cache["Phi"]  # type: ignore[return-value]

    @property
    def Phi_a(self) -> np.ndarray:
        """The actuated columns of Phi (eq. 7), (nc, na)."""
        return self.Phi[:, self.chain.idx_a]

    @property
    def Phi_u(self) -> np.ndarray:
        """The passive columns of Phi (eq. 7), (nc, nv - na)."""
        return self.Phi[:, self.chain.idx_u]

    @property
    def closure_residual(self) -> float:
        """The norm of the closure residual phi(q) (eq. 2) [m, rad].

        From the state's own closure pass: equal to ``|chain.residual(q)|`` (its rows rotated).
        """
        if self._r is None:
            self._r = self.chain._evaluate(self.q, self._own("jac"))[0] if self.chain.nc \
                else np.zeros(0)
            self.chain._state_owner = self
        return float(np.linalg.norm(self._r))

    @property
    def condition_number(self) -> float:
        """The 2-norm condition number of Phi_u (by the SVD; 1.0 without passive joints).

        With idle coordinates, of its nu - ni non-zero singular values.
        """
        Pu = self._P[:, self.chain.idx_u]
        if Pu.size == 0:
            return 1.0
        s = np.linalg.svd(Pu, compute_uv=False)
        ni = len(self.chain.idle) if self.chain._idle is not None else 0
        s = s[:len(s) - ni] if ni < len(s) else s  # idle coordinates: the non-zero ones
        return float(s[0] / s[-1]) if s[-1] > 0.0 else float("inf")

    def passive(self, rhs: np.ndarray) -> np.ndarray:
        """The least-squares x of Phi_u x = rhs, rhs (nc,) or (nc, k) in {B}'s rows."""
        if not self.chain.nc:
            return np.zeros((len(self.chain.idx_u), *np.shape(rhs)[1:]))
        return self.factor.solve(self._to_local(np.asarray(rhs, dtype=float)))

    def _need(self, name: str) -> np.ndarray:
        value = getattr(self, name)
        if value is None:
            raise ShapeError(name, f"given to the noc.State (it was built without {name})",
                             None)
        return value

    def __repr__(self) -> str:
        return (f"State(q={np.round(self.q, 6)}, dq={'given' if self.dq is not None else None}"
                f", ddq={'given' if self.ddq is not None else None})")


# ---------------------------------------------------------------------- per-chain constants


def _identity_rows(chain: ClosedChain) -> np.ndarray:
    """L's actuated rows (the identity) in an (nv, na) array of zeros, cached per chain."""
    cached = getattr(chain, "_noc_L0", None)
    if cached is None:
        cached = np.zeros((chain.nv, chain.na))
        cached[chain.idx_a, np.arange(chain.na)] = 1.0
        chain._noc_L0 = cached
    return cached
