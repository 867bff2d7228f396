"""Derivatives of the closed-chain dynamics in the actuated coordinates (issue 16).

The NOC gives the actuator forces as tau_a = L(q)^T rnea(q, dq, ddq) (eq. 27, 29) with the
passive coordinates, velocities and accelerations completed from the actuated ones: q = q(qa)
on the closure manifold phi(q) = 0, dq = L dqa, ddq = L ddqa + L_dot dqa (eq. 9-11). Every
dependence on (qa, dqa, ddqa) goes through q, dq and ddq; this module differentiates that
composition exactly, with Pinocchio's analytic derivatives of the tree, the implicit-function
theorem on the closures, and no finite differences:

    d tau_a / d ddqa = L^T M L = I                                  (the joint-space inertia)
    d tau_a / d dqa  = L^T (tau_v L + M D_v ddq)
    d tau_a / d qa   = L^T (tau_q L + tau_v D_q dq + M D_q ddq - G)

where tau_q, tau_v, M are ``computeRNEADerivatives`` at (q, dq, ddq) and

* D_q q = L: q(qa + e) = integrate(q, L e) to first order;
* D_q dq: the velocity closure V(q, dq) = Phi(q) dq = 0 holds along the manifold, so
  Phi_u (D_q dq)_u = -V_q L with V_q = d(Phi v)/dq at v = dq, and (D_q dq)_a = 0;
* D_q ddq, D_v ddq: the acceleration closure E(q, dq, ddq) = Phi ddq + gamma(q, dq) = 0 (the
  closure frames' relative classical acceleration), so Phi_u (D_q ddq)_u = -(E_q L + E_v D_q dq)
  and Phi_u (D_v ddq)_u = -E_v L, with (D ddq)_a = 0; E_q, E_v, V_q from
  ``computeForwardKinematicsDerivatives`` and the point / frame acceleration derivatives;
* G, from d(L^T)/dqa applied to rnea: Phi L = 0 with L_a = 1 gives
  Phi_u dL_u[e_i] = -Phi_dot(q, L e_i) L (Phi_dot(q, v) is d Phi / dq along v, Pinocchio's
  Jacobian time variation at velocity v), so dL[e_i]^T tau = -L^T Phi_dot(q, L e_i)^T lambda
  with lambda = Phi_u^+T tau_u the closure forces; G's column i is Phi_dot(q, L e_i)^T lambda.
  L^T G comes from the closure frames' kinematic Hessians (``getFrameKinematicHessian``, one
  pass), or one ``computeJointJacobiansTimeVariation`` per actuated direction where the
  Hessians' memory layout is not the one checked (:func:`_hessian_layout`).

Cost: 2-4x one :func:`noc.inverse_dynamics`. Other kinds, couplings: :mod:`noc.model.kind_partials`.

The forward dynamics ddqa = f(qa, dqa, tau_a) solves tau_a(qa, dqa, f) = tau_a, so by the
implicit-function theorem at the forward solution

    d ddqa / d tau_a = I^-1,   d ddqa / d qa = -I^-1 d tau_a / d qa,
    d ddqa / d dqa = -I^-1 d tau_a / d dqa.

Frames and tangent spaces: a point closure's rows of Phi, V_q, E_q, E_v and lambda are in {B}
(Pinocchio's LOCAL_WORLD_ALIGNED), as :attr:`noc.State.Phi`; a weld's are its frames'
relative spatial twist in Pinocchio's WORLD frame (an invertible change of its {B} rows on the
manifold, which changes neither L nor any derivative, and whose derivatives take one
``getFrameAccelerationDerivatives`` per frame). The actuated joints are one-dof, so qa is flat
and the derivatives are ordinary (na, na) matrices. The passive coordinates may live on a Lie
group (the floating cut's free-flyer, spherical joints): their variations are tangent vectors
(nv), q moving as ``pin.integrate(q, L e)``, and Pinocchio's derivatives with respect to q are
taken in the same tangent space, with dq and ddq held as fixed component vectors (the joints'
local velocities): the chain rule above is exact on the manifold. Redundant closure rows
(nc > nv - na) change nothing: every system solved is consistent, and its least-squares
solution is the exact one.
"""

from __future__ import annotations

import weakref
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from .._linalg import PassiveFactor, spd_solve
from ..model.chain import ClosedChain
from ..model.kind_partials import kind_partials, kind_stiffness, world_partials
from ..sample.state import State
from .samples import for_each_sample, validated

__all__ = [
    "ForwardDynamicsDerivatives",
    "InverseDynamicsDerivatives",
    "forward_dynamics_derivatives",
    "inverse_dynamics_derivatives",
]

_LWA = pin.LOCAL_WORLD_ALIGNED


class InverseDynamicsDerivatives(NamedTuple):
    """The partial derivatives of tau_a(qa, dqa, ddqa), each (na, na) or (N, na, na).

    Entry [i, j] is d tau_a[i] / d x[j]. Units: [N/m, N/rad, N m/rad, ...] as the joints.

    Attributes:
        dtau_dqa: d tau_a / d qa, along the closed chain (q completed at every qa).
        dtau_ddqa: d tau_a / d dqa.
        dtau_dddqa: d tau_a / d ddqa = I = L^T M L, the joint-space inertia (eq. 32).
    """

    dtau_dqa: np.ndarray
    dtau_ddqa: np.ndarray
    dtau_dddqa: np.ndarray


class ForwardDynamicsDerivatives(NamedTuple):
    """The partial derivatives of ddqa(qa, dqa, tau_a), each (na, na) or (N, na, na).

    Attributes:
        dddqa_dqa: d ddqa / d qa = -I^-1 d tau_a / d qa at the forward solution.
        dddqa_ddqa: d ddqa / d dqa = -I^-1 d tau_a / d dqa.
        dddqa_dtau: d ddqa / d tau_a = I^-1.
    """

    dddqa_dqa: np.ndarray
    dddqa_ddqa: np.ndarray
    dddqa_dtau: np.ndarray


# ---------------------------------------------------------------------- per-chain constants


class _Plan:
    """What the kernel needs of a chain's closures, computed once per chain.

    The kernel's own closure rows: every point closure's 3 rows first (the relative classical
    velocity of its points in {B}, as :attr:`noc.State.Phi`), then every weld's 6 rows as the
    relative spatial twist of its frames in Pinocchio's WORLD frame ([linear at the world
    origin; angular]). On the manifold these rows vanish exactly when {B}'s do (an invertible
    change of a weld's rows), so L, and every derivative, is the same; the WORLD twist's
    derivatives come from one ``getFrameAccelerationDerivatives`` per frame.

    Attributes:
        points: the point closures as (joint1, placement1, joint2, placement2).
        welds: the welds as (frame1, frame2).
        frames: the closure frames with the reference frame of their rows, points first.
        select: (nc, 6 nframes) with +1 / -1 where a kernel row reads frame1 / frame2's
            Jacobian row, so that Phi_dot = select @ stacked frame Jacobian variations.
        eye: the identity (nc, nc).
        L0: (nv, na), zero but for L's actuated rows (the identity).
        ia: the actuated velocity indices.
        iu: the passive velocity indices (a slice where they are contiguous).
    """

    def __init__(self, chain: ClosedChain):
        model = chain.model
        self.points: list[tuple[int, pin.SE3, int, pin.SE3]] = []
        self.welds: list[tuple[int, int]] = []
        for c, (f1, f2) in zip(chain.closures, chain.closure_frames, strict=True):
            if c.kind == "frame":
                self.welds.append((f1, f2))
            elif c.kind == "point":  # the other kinds: noc.model.kind_partials
                F1, F2 = model.frames[f1], model.frames[f2]
                self.points.append((F1.parentJoint, F1.placement, F2.parentJoint,
                                    F2.placement))
        nc = chain.nc
        pairs = [(F1, F2, _LWA, 3) for c, (F1, F2) in zip(chain.closures, chain.closure_frames,
                                                           strict=True) if c.kind == "point"]
        pairs += [(F1, F2, pin.WORLD, 6) for F1, F2 in self.welds]
        self.frames: list[tuple[int, pin.ReferenceFrame]] = []
        self.select = np.zeros((nc, 12 * len(pairs)))
        row = 0
        for k, (F1, F2, rf, size) in enumerate(pairs):
            self.frames += [(F1, rf), (F2, rf)]
            for i in range(size):
                self.select[row + i, 12 * k + i] = 1.0
                self.select[row + i, 12 * k + 6 + i] = -1.0
            row += size
        self.eye = np.eye(nc)
        self.L0 = np.zeros((chain.nv, chain.na))  # L's actuated rows, the identity
        self.L0[chain.idx_a, np.arange(chain.na)] = 1.0
        self.ia = np.asarray(chain.idx_a)
        #: the layout of the frames' kinematic Hessians, or None: Jacobian time variations
        self.hessian = _hessian_layout(chain, [f for f, _ in self.frames]) if nc else None
        iu = np.asarray(chain.idx_u)
        contiguous = len(iu) and np.array_equal(iu, np.arange(iu[0], iu[0] + len(iu)))
        self.iu = slice(int(iu[0]), int(iu[0]) + len(iu)) if contiguous else iu


#: chain -> its _Plan
_PLANS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _plan(chain: ClosedChain) -> _Plan:
    plan = _PLANS.get(chain)
    if plan is None:
        plan = _PLANS[chain] = _Plan(chain)
    return plan


# ---------------------------------------------------------------------- the kernel


def _closure_partials(chain: ClosedChain, data: pin.Data, plan: _Plan) -> np.ndarray:
    """[V_q, E_q, E_v, Phi] of the kernel's rows, (4, nc, nv), after the FK derivatives.

    V_q = d(Phi v)/dq at v = dq; E_q, E_v the partials of the rows' time derivative
    Phi ddq + Phi_dot dq (a point closure's relative classical acceleration in {B}, a weld's
    relative spatial acceleration in WORLD), and Phi = E_a itself (rows as :class:`_Plan`).
    """
    model = chain.model
    parts = []
    if plan.points:
        get = pin.getPointClassicAccelerationDerivatives
        sides = []
        for j1, M1, j2, M2 in plan.points:
            sides.append(get(model, data, j1, M1, _LWA))
            sides.append(get(model, data, j2, M2, _LWA))
        A = np.array(sides)  # (2 points, 4, 3, nv)
        parts.append((A[0::2] - A[1::2]).transpose(1, 0, 2, 3).reshape(4, -1, chain.nv))
    if plan.welds:  # WORLD partials from LOCAL: Pinocchio's WORLD a_dq fails on ball joints
        sides = []
        for f1, f2 in plan.welds:
            sides.append(world_partials(model, data, f1))
            sides.append(world_partials(model, data, f2))
        A = np.array(sides)  # (2 welds, 4, 6, nv)
        parts.append((A[0::2] - A[1::2]).transpose(1, 0, 2, 3).reshape(4, -1, chain.nv))
    return np.concatenate(parts, axis=1) if parts else np.zeros((4, 0, chain.nv))


def _stiffness(chain: ClosedChain, data: pin.Data, plan: _Plan, q: np.ndarray,
               L: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """L^T G (na, na), G's column i = Phi_dot(q, L e_i)^T lambda (the kernel's rows).

    Entry [k, i] = lambda^T (d Phi / dq along L e_i) L e_k. From the frames' kinematic
    Hessians (one pass; data.J must hold the Jacobians at q, as after
    computeForwardKinematicsDerivatives), or, where the Hessians' memory layout is not the
    one checked, one Jacobian time variation per actuated direction.
    """
    model, nv, nf = chain.model, chain.nv, len(plan.frames)
    w = lam @ plan.select  # the closure forces on the frames' Jacobian rows, (6 nf,)
    if plan.hessian is not None:
        pin.computeJointKinematicHessians(model, data)
        get = pin.getFrameKinematicHessian
        hs = np.array([get(model, data, f, rf) for f, rf in plan.frames])
        if plan.hessian == "F":  # block f holds d J[x, c] / d q_l at x + 6 c + 6 nv l
            S = (hs.reshape(nf, nv * nv, 6) @ w.reshape(nf, 6, 1)).sum(0).reshape(nv, nv).T
        else:  # laid out as documented: [x, c, l]
            S = np.tensordot(w, hs.reshape(6 * nf, nv, nv), 1)
        return L.T @ S @ L  # S[c, l] = lambda . d J[:, c] / d q_l
    get = pin.getFrameJacobianTimeVariation
    mats = []
    for v in L.T:
        pin.computeJointJacobiansTimeVariation(model, data, q, v)
        mats += [get(model, data, f, rf) for f, rf in plan.frames]
    stack = np.array(mats).reshape(chain.na, 6 * nf, nv)
    return (w @ stack @ L).T


def _hessian_layout(chain: ClosedChain, frames: list[int]) -> str | None:
    """How this Pinocchio lays out getFrameKinematicHessian: "F", "C", or None (unknown).

    Pinocchio 4.1's binding returns the Eigen tensor's column-major memory as a C-ordered
    (6, nv, nv) array; a later binding may fix that. Checked once per chain against the
    Jacobian time variation at a fixed velocity (d J / dt = H . v).
    """
    model = chain.model
    data = model.createData()
    q = chain.q_reference
    v = np.sin(1.0 + np.arange(model.nv))  # a fixed velocity with no zero entries
    pin.computeJointJacobiansTimeVariation(model, data, q, v)
    pin.computeJointKinematicHessians(model, data)
    nv = model.nv
    for layout in ("F", "C"):
        ok = True
        for f in frames:
            dJ = pin.getFrameJacobianTimeVariation(model, data, f, _LWA)
            H = np.asarray(pin.getFrameKinematicHessian(model, data, f, _LWA))
            Hr = H.reshape(-1).reshape((6, nv, nv), order=layout)
            scale = max(1.0, float(np.abs(dJ).max()))
            ok = ok and H.shape == (6, nv, nv) and \
                float(np.abs(Hr @ v - dJ).max()) <= 1e-12 * scale
        if ok:
            return layout
    return None


def _differentiate(s: State, ddq: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The derivatives d tau_a / d qa, d tau_a / d dqa and I at s, with the acceleration ddq.

    ``s`` holds q and dq = L dqa (its own ddq is not used: the forward route passes the
    acceleration of its solution); ``ddq`` (nv,) must satisfy the acceleration closure.
    Pinocchio's work goes to ``chain.data`` (the chain's scratch data, not the state's).
    """
    chain = s.chain
    model, data = chain.model, chain.data
    q, dq = s.q, s.dq
    na, nv, nc = chain.na, chain.nv, chain.nc
    # views of data.dtau_dq, data.dtau_dv, data.M, which the kinematics calls below leave alone
    tq, tv, M = pin.computeRNEADerivatives(model, data, q, dq, ddq)
    if not nc:
        L = s.L
        R = (L.T @ np.concatenate((tq, tv, M), axis=1)).reshape(na, 3, nv)
        RL = R @ L
        return RL[:, 0], RL[:, 1], RL[:, 2]
    plan = _plan(chain)
    iu = plan.iu
    tau_u = data.tau[iu]  # rnea(q, dq, ddq) on the passive joints (a copy)
    pin.computeForwardKinematicsDerivatives(model, data, q, dq, ddq)
    C = _closure_partials(chain, data, plan)
    n_frames = C.shape[1]  # the point and weld rows; then the other kinds' (local) rows
    C = np.concatenate([C, kind_partials(chain, data, q, dq, ddq)], 1) if chain._general else C
    # Phi_u^+ of the kernel's rows (nu, nc); the state's factorisation is of other rows
    P = PassiveFactor(C[3][:, iu], q, chain.singular_threshold).pinv
    L = plan.L0.copy()  # the complement from these rows: L_a = 1, L_u = -Phi_u^+ Phi_a
    L[iu] = -(P @ C[3][:, plan.ia])
    # L^T [tau_q, tau_v, M] in one product; then each block times L
    R = (L.T @ np.concatenate((tq, tv, M), axis=1)).reshape(na, 3, nv)
    RL = R @ L  # [:, 0] = L^T tau_q L, [:, 1] = L^T tau_v L, [:, 2] = I (symmetric to rounding)
    lam = tau_u @ P  # the closure forces on the kernel's rows: Phi_u^T lambda = tau_u
    W = R[:, 1:, iu] @ P  # (na, 2, nc): [(L^T tau_v)_u P, (L^T M)_u P]
    CL = C[:3] @ L  # (3, nc, na): V_q L, E_q L, E_v L
    H = _stiffness(chain, data, plan, q, L, lam) if n_frames else 0.0  # L^T G
    H += kind_stiffness(chain, data, q, L, lam[n_frames:]) if chain._general else 0.0
    Wm = W[:, 1]
    dtau_dqa = (RL[:, 0] - H - W.reshape(na, 2 * nc) @ CL[:2].reshape(2 * nc, na)
                + Wm @ (C[2][:, iu] @ (P @ CL[0])))
    dtau_ddqa = RL[:, 1] - Wm @ CL[2]
    return dtau_dqa, dtau_ddqa, RL[:, 2]


# ---------------------------------------------------------------------- public


def inverse_dynamics_derivatives(chain: ClosedChain, qa: np.ndarray, dqa: np.ndarray,
                                 ddqa: np.ndarray, *, q_guess: np.ndarray | None = None
                                 ) -> InverseDynamicsDerivatives:
    """The partial derivatives of the actuator forces tau_a(qa, dqa, ddqa) (eq. 27, 29).

    tau_a = L^T rnea(q, dq, ddq) along the closed chain, differentiated analytically (module
    notes): d tau_a / d qa, d tau_a / d dqa and d tau_a / d ddqa = I = L^T M L.

    Args:
        chain: the closed chain.
        qa: actuated positions, (na,) or (N, na) [m or rad].
        dqa: actuated velocities, same shape [m/s or rad/s].
        ddqa: actuated accelerations, same shape [m/s^2 or rad/s^2].
        q_guess: as in :func:`noc.inverse_dynamics` (picks the assembly mode; continuation
            along a batch).

    Returns:
        (dtau_dqa, dtau_ddqa, dtau_dddqa), an :class:`InverseDynamicsDerivatives`; each
        (na, na), or (N, na, na) for a batch; entry [i, j] = d tau_a[i] / d x[j]
        [N/m, N s/m, N s^2/m, or the N m / rad equivalents].

    Raises:
        InvalidChain, ShapeError, NotConverged, SingularConfiguration, MobilityError: as
            :func:`noc.inverse_dynamics` (in a batch with ``sample`` set to the row).
    """
    (qa_b, dqa_b, ddqa_b), single, guess = validated(
        chain, {"qa": qa, "dqa": dqa, "ddqa": ddqa}, q_guess)
    n, na = len(qa_b), chain.na
    Dq, Dv, Da = np.empty((n, na, na)), np.empty((n, na, na)), np.empty((n, na, na))

    def step(k: int, s: State) -> tuple[np.ndarray, ...]:
        Dq[k], Dv[k], Da[k] = _differentiate(s, s.ddq)
        return Dq[k], Dv[k], Da[k]

    for_each_sample(chain, qa_b, dqa_b, ddqa_b, guess, single, "qa, dqa, ddqa", step)
    if single:
        return InverseDynamicsDerivatives(Dq[0], Dv[0], Da[0])
    return InverseDynamicsDerivatives(Dq, Dv, Da)


def forward_dynamics_derivatives(chain: ClosedChain, qa: np.ndarray, dqa: np.ndarray,
                                 tau_a: np.ndarray, *, q_guess: np.ndarray | None = None
                                 ) -> ForwardDynamicsDerivatives:
    """The partial derivatives of the forward dynamics ddqa(qa, dqa, tau_a) (eq. 33 solved).

    At the forward solution ddqa = I^-1 (tau_a - bias) (:func:`noc.forward_dynamics`), by
    the implicit-function theorem on tau_a(qa, dqa, ddqa) = tau_a:
    d ddqa / d tau_a = I^-1, d ddqa / d qa = -I^-1 d tau_a / d qa, d ddqa / d dqa =
    -I^-1 d tau_a / d dqa (the inverse derivatives of
    :func:`inverse_dynamics_derivatives`, taken at (qa, dqa, ddqa)), by one Cholesky
    factorisation of I.

    Args:
        chain: the closed chain.
        qa, dqa: actuated positions and velocities, (na,) or (N, na) [m or rad, per s].
        tau_a: actuator forces, same shape [N or N m].
        q_guess: as in :func:`noc.inverse_dynamics`.

    Returns:
        (dddqa_dqa, dddqa_ddqa, dddqa_dtau), a :class:`ForwardDynamicsDerivatives`; each
        (na, na) or (N, na, na); entry [i, j] = d ddqa[i] / d x[j].

    Raises:
        InvalidChain, ShapeError, NotConverged, SingularConfiguration: as
            :func:`noc.forward_dynamics` (SingularConfiguration also when I is not positive
            definite).
    """
    (qa_b, dqa_b, tau_b), single, guess = validated(
        chain, {"qa": qa, "dqa": dqa, "tau_a": tau_a}, q_guess)
    n, na = len(qa_b), chain.na
    Fq, Fv, Ft = np.empty((n, na, na)), np.empty((n, na, na)), np.empty((n, na, na))
    eye = np.eye(na)

    def step(k: int, s: State) -> tuple[np.ndarray, ...]:
        # the state has ddqa = 0: its ddq is L_dot dqa and its forces are the bias
        inertia = s.generalized_inertia()
        ddqa = spd_solve(inertia, tau_b[k] - s.bias(), s.q, symmetric=True)
        ddq = s.ddq + s.L @ ddqa
        dq_d, dv_d, inertia = _differentiate(s, ddq)
        sol = spd_solve(inertia, np.hstack([dq_d, dv_d, eye]), s.q, symmetric=True)
        Fq[k], Fv[k], Ft[k] = -sol[:, :na], -sol[:, na:2 * na], sol[:, 2 * na:]
        return Fq[k], Fv[k], Ft[k]

    zero = np.zeros((n, na))
    for_each_sample(chain, qa_b, dqa_b, zero, guess, single, "qa, dqa, tau_a", step)
    if single:
        return ForwardDynamicsDerivatives(Fq[0], Fv[0], Ft[0])
    return ForwardDynamicsDerivatives(Fq, Fv, Ft)
