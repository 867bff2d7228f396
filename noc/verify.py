"""Checks of the NOC results against independent routes.

:func:`check_constraint_dynamics` applies the actuator forces (S^T tau_a, on the actuated joints
only) to the open tree through Pinocchio's ``constraintDynamics`` with the same closures, and
compares the accelerations that come back with the prescribed ones, and Pinocchio's constraint
forces with those the NOC recovers.

Massless leaf bodies (a subtree without any mass, such as the massless copies of the platform in
the 15-coordinate form) make the tree's mass matrix singular, and ``constraintDynamics`` then
returns NaN. For the check only, every body whose whole subtree is massless receives a small
regularising inertia (mass epsilon, by default 1e-3 of the tree's total mass, with rotational
inertia epsilon * (0.1 m)^2 about its joint origin), and the NOC forces are recomputed on that
same regularised model, so the check compares two methods on one model: epsilon changes the
robot being checked slightly, not the verdict. The errors grow like 1e-16 / epsilon (measured on
the 3-PSP: 1e-10 at 1e-6 kg, 1e-14 at 2.5e-3 kg), hence the relative default. The bodies
regularised are reported.

Closures of the other kinds (revolute, prismatic, cylindrical, universal, planar, distance)
have no constraint model in Pinocchio 4.1. For them :func:`check_constraint_dynamics` checks
the chain against its in-tree formulation (:func:`noc.model.in_tree.in_tree_chain`: the cut joint
put back in the tree, the loop closed by a weld that Pinocchio handles): the NOC's actuator
forces of the chain itself are applied to the in-tree mechanism through
``pin.constraintDynamics``, and the accelerations that come back must be the prescribed
motion. What this checks, per kind: the actuator forces and the motion (q, dq, ddq) of every
closure kind, independently of the kind's rows; the closure forces compared are the in-tree
weld's, not the kind's own rows. Joint couplings have no Pinocchio constraint (its mimic joints
are refused by ``aba`` and ``constraintDynamics``): a chain with couplings is checked by a KKT
solve (:func:`_check_kkt`) with Pinocchio's ``crba``, ``nonLinearEffects``, frame Jacobians and
accelerations, and the couplings' rows written anew from their polynomials.

Sizes: q is (nq,), dq, ddq and tau are (nv,): ``pin.constraintDynamics`` works on the tangent
space like the NOC, so trees with free-flyer, spherical or planar joints are checked alike.

:func:`energy` gives kinetic and potential energy from Pinocchio for work-energy checks.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .dynamics.friction import Friction
from .dynamics.inverse import inverse_dynamics_result
from .errors import InvalidChain
from .model.chain import ClosedChain, check_chain
from .model.in_tree import in_tree_chain
from .sample.state import State
from .validation import as_batch, same_batch

__all__ = ["ConstraintDynamicsCheck", "check_constraint_dynamics", "energy",
           "regularized_chain", "rigid_constraints"]

#: Default regularising mass for massless leaf subtrees, relative to the tree's total mass.
REGULARIZING_FRACTION = 1e-3


def _massless_subtrees(model: pin.Model) -> list[int]:
    """Joints whose subtree (the body and all below it) has zero mass."""
    out = []
    for j in range(1, model.njoints):
        if all(model.inertias[k].mass == 0.0 for k in model.subtrees[j]):
            out.append(j)
    return out


def regularized_chain(chain: ClosedChain, epsilon: float | None = None
                      ) -> tuple[ClosedChain, list[str]]:
    """A copy of the chain whose massless leaf subtrees get a small inertia.

    Args:
        chain: the chain.
        epsilon: the regularising mass [kg]; default 1e-3 of the total mass (1e-3 kg if the
            tree has no mass at all).

    Returns:
        the chain to use for the check (``chain`` itself if nothing is massless), and the
        names of the bodies that were given an inertia.

    Raises:
        InvalidChain: ``chain`` is not a :class:`noc.ClosedChain`.
    """
    joints = _massless_subtrees(check_chain(chain).model)
    if not joints:
        return chain, []
    if epsilon is None:
        total = sum(chain.model.inertias[j].mass for j in range(1, chain.model.njoints))
        epsilon = REGULARIZING_FRACTION * total if total > 0 else 1e-3
    model = pin.Model(chain.model)
    for j in joints:
        model.inertias[j] = pin.Inertia(epsilon, np.zeros(3), epsilon * 1e-2 * np.eye(3))
    reg = ClosedChain(model, chain.closures, chain.actuated, completion=chain.completion,
                      q_reference=chain.q_reference, singular_threshold=chain.singular_threshold,
                      tol=chain.tol, max_iter=chain.max_iter)
    return reg, [chain.model.names[j] for j in joints]


def rigid_constraints(chain: ClosedChain) -> tuple[list, list]:
    """The chain's closures as Pinocchio's legacy ``RigidConstraintModel`` s, with datas.

    CONTACT_3D for a point, CONTACT_6D for a weld, between the closure frames' parent joints
    at the frames' placements, in LOCAL_WORLD_ALIGNED: the models that
    ``pin.initConstraintDynamics`` and ``pin.constraintDynamics`` accept (the newer anchor
    constraints are not accepted there). Their forces ``data.lambda_c`` follow the convention
    of :attr:`noc.InverseDynamicsResult.closure_forces`.

    Returns:
        (models, datas), two lists of length ``len(chain.closures)``.

    Raises:
        InvalidChain: ``chain`` is not a :class:`noc.ClosedChain`, or it has a closure of
            another kind than point and frame, or a joint coupling.
    """
    check_chain(chain)
    models, datas = [], []
    for c, (f1, f2) in zip(chain.closures, chain.closure_frames, strict=True):
        if c.kind not in ("point", "frame"):
            raise InvalidChain(f"Pinocchio has no constraint model for a {c.kind} closure; "
                               "check the chain with noc.check_constraint_dynamics (its "
                               "in-tree formulation) or use noc.model.in_tree.in_tree_chain")
        F1, F2 = chain.model.frames[f1], chain.model.frames[f2]
        kind = pin.ContactType.CONTACT_3D if c.kind == "point" else pin.ContactType.CONTACT_6D
        rc = pin.RigidConstraintModel(kind, chain.model, F1.parentJoint, F1.placement,
                                      F2.parentJoint, F2.placement, pin.LOCAL_WORLD_ALIGNED)
        models.append(rc)
        datas.append(rc.createData())
    return models, datas


@dataclass(frozen=True)
class ConstraintDynamicsCheck:
    """The outcome of :func:`check_constraint_dynamics`; arrays have a leading batch axis.

    Attributes:
        ddq_noc: the accelerations the NOC prescribes, (N, nv).
        ddq_pinocchio: those ``pin.constraintDynamics`` returns for tau = S^T tau_a, (N, nv).
        lambda_noc: closure forces recovered by the NOC, (N, nc), convention of
            :class:`~noc.dynamics.InverseDynamicsResult`.
        lambda_pinocchio: Pinocchio's ``data.lambda_c``, (N, nc), same convention.
        tau_a: the actuator forces applied, (N, na).
        regularized: names of bodies given a regularising inertia for the check.
    """

    ddq_noc: np.ndarray
    ddq_pinocchio: np.ndarray
    lambda_noc: np.ndarray
    lambda_pinocchio: np.ndarray
    tau_a: np.ndarray
    regularized: tuple[str, ...]

    @property
    def acceleration_error(self) -> np.ndarray:
        """Per sample, ``|ddq_pin - ddq_noc|`` / max(``|ddq_noc|``, 1), shape (N,)."""
        diff = np.linalg.norm(self.ddq_pinocchio - self.ddq_noc, axis=-1)
        return diff / np.maximum(np.linalg.norm(self.ddq_noc, axis=-1), 1.0)

    @property
    def force_error(self) -> np.ndarray:
        """Per sample, ``|lambda_pin - lambda_noc|`` / max(``|lambda_noc|``, 1), shape (N,)."""
        diff = np.linalg.norm(self.lambda_pinocchio - self.lambda_noc, axis=-1)
        return diff / np.maximum(np.linalg.norm(self.lambda_noc, axis=-1), 1.0)

    def ok(self, rtol: float = 1e-9) -> bool:
        """True if both errors are below ``rtol`` for every sample (and nothing is NaN)."""
        errs = np.concatenate([self.acceleration_error, self.force_error])
        return bool(np.all(np.isfinite(errs)) and np.all(errs <= rtol))

    def __repr__(self) -> str:
        """A short summary: the samples, the largest errors and the verdict at 1e-9."""
        acc, lam = float(np.max(self.acceleration_error)), float(np.max(self.force_error))
        extra = f", regularized {list(self.regularized)}" if self.regularized else ""
        return (f"ConstraintDynamicsCheck({self.tau_a.shape[0]} samples: acceleration error "
                f"{acc:.2e}, force error {lam:.2e}, {'PASS' if self.ok() else 'FAIL'} at "
                f"1e-9{extra})")


def check_constraint_dynamics(chain: ClosedChain, qa: np.ndarray, dqa: np.ndarray,
                              ddqa: np.ndarray, *, friction: Friction | None = None,
                              q_guess: np.ndarray | None = None,
                              epsilon: float | None = None,
                              tau_a: np.ndarray | None = None) -> ConstraintDynamicsCheck:
    """Check NOC inverse dynamics against Pinocchio's constrained forward dynamics.

    The NOC gives tau_a and the full ddq for the prescribed (qa, dqa, ddqa); then
    ``pin.constraintDynamics`` with tau = S^T tau_a - tau_f and the same closures (as
    ``RigidConstraintModel`` CONTACT_3D / CONTACT_6D in LOCAL_WORLD_ALIGNED, no Baumgarte
    correction, proximal iterations with mu > 0 so that redundant closure rows are handled)
    must give that ddq back. With redundant rows both sides' lambda are the minimum-norm
    closure forces (the proximal mu is chosen so that Pinocchio's converge to it; see
    :data:`REDUNDANT_MU`).

    Args:
        chain: the closed chain.
        qa, dqa, ddqa: the motion, (na,) or (N, na).
        friction, q_guess: as in :func:`noc.inverse_dynamics`.
        epsilon: regularising mass for massless leaf subtrees [kg]; default 1e-3 of the
            total mass (see the module notes).
        tau_a: optional actuator forces to check, (na,) or (N, na) like ``qa``, computed by
            any route for ``chain`` (e.g. a compiled one). Without it the NOC's own forces are
            applied. With it, these forces are applied, plus, where massless subtrees were
            regularised, the share of the regularising inertias (the NOC forces on the
            regularised chain minus those on ``chain``: exact, as the dynamics are linear in
            the inertias), so that a wrong force shows as an acceleration error.

    Closures of the other kinds are checked on the chain's in-tree formulation (see the
    module notes): the forces of ``chain`` (``tau_a``, or the NOC's) are applied to it, and
    the accelerations, the closure forces and ``ddq_noc`` of the result are the in-tree
    chain's, (N, its nv) and (N, its nc).

    Returns:
        a :class:`ConstraintDynamicsCheck` (batched, N >= 1).

    Raises:
        InvalidChain: the chain has a joint coupling (no route Pinocchio can check).
    """
    check_chain(chain)
    if chain._general:
        return _check_in_tree(chain, qa, dqa, ddqa, friction, q_guess, epsilon, tau_a)
    batches = [as_batch(x, chain.na, n) for n, x in (("qa", qa), ("dqa", dqa), ("ddqa", ddqa))]
    same_batch(batches, ["qa", "dqa", "ddqa"])
    work, regularized = regularized_chain(chain, epsilon)
    res = inverse_dynamics_result(work, batches[0][0], batches[1][0], batches[2][0],
                                  friction=friction, q_guess=q_guess)
    applied = res.tau_a
    if tau_a is not None:
        given, single = as_batch(tau_a, chain.na, "tau_a")
        same_batch([batches[0], (given, single)], ["qa", "tau_a"])
        applied = given
        if work is not chain:
            own = inverse_dynamics_result(chain, batches[0][0], batches[1][0], batches[2][0],
                                          friction=friction, q_guess=q_guess).tau_a
            applied = given + (res.tau_a - own)
    cms, cds = rigid_constraints(work)
    model, data = work.model, work.model.createData()
    if cms:
        pin.initConstraintDynamics(model, data, cms, cds)
    settings = _proximal_settings(work, res.q[0])
    n = res.tau_a.shape[0]
    ddq_pin = np.empty((n, work.nv))
    lam_pin = np.empty((n, work.nc))
    for k in range(n):
        tau = np.zeros(work.nv)
        tau[work.idx_a] = applied[k]
        if friction is not None:
            tau -= friction.torques(work, res.dq[k])
        if cms:
            ddq_pin[k] = pin.constraintDynamics(model, data, res.q[k], res.dq[k], tau, cms, cds,
                                                settings)
            lam_pin[k] = data.lambda_c
        else:
            ddq_pin[k] = pin.aba(model, data, res.q[k], res.dq[k], tau)
    return ConstraintDynamicsCheck(res.ddq, ddq_pin, res.closure_forces, lam_pin,
                                   res.tau_a if tau_a is None else given, tuple(regularized))


#: chain -> its in-tree formulation (:func:`noc.model.in_tree.in_tree_chain`)
_IN_TREE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _check_in_tree(chain: ClosedChain, qa: np.ndarray, dqa: np.ndarray, ddqa: np.ndarray,
                   friction: Friction | None, q_guess: np.ndarray | None,
                   epsilon: float | None, tau_a: np.ndarray | None) -> ConstraintDynamicsCheck:
    """check_constraint_dynamics of a chain with other kinds, on its in-tree formulation."""
    couplings = any(c.kind == "coupling" for c in chain.closures)
    if all(c.kind in ("point", "frame", "coupling") for c in chain.closures):
        return _check_kkt(chain, qa, dqa, ddqa, friction, q_guess, epsilon, tau_a)
    tree = _IN_TREE.get(chain)
    if tree is None:  # once per chain: the command line checks up to 101 samples
        tree = _IN_TREE[chain] = in_tree_chain(chain)
    if tau_a is None:
        tau_a = inverse_dynamics_result(chain, qa, dqa, ddqa, friction=friction,
                                        q_guess=q_guess).tau_a
    guess = None if q_guess is None else tree.q_of(chain._normalized(q_guess, "q_guess"))
    check = _check_kkt if couplings else check_constraint_dynamics
    return check(tree.chain, qa, dqa, ddqa, friction=friction, q_guess=guess,
                 epsilon=epsilon, tau_a=tau_a)


def _coupling_rows(chain: ClosedChain, q: np.ndarray, dq: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Rows (k, nv) and drifts (k,) of the couplings, from their polynomials (written anew)."""
    model = chain.model
    rows, drift = [], []
    for c in chain.closures:
        if c.kind != "coupling":
            continue
        row = np.zeros(chain.nv)
        j1 = model.joints[model.getJointId(c.joint1)]
        row[j1.idx_v] = 1.0
        g = 0.0
        if c.joint2 is not None:
            j2 = model.joints[model.getJointId(c.joint2)]
            x = float(q[j2.idx_q]) - c.offset2
            k = np.arange(len(c.polycoef))
            slope = sum(k[i] * c.polycoef[i] * x ** (i - 1) for i in k if i >= 1)
            curve = sum(k[i] * (k[i] - 1) * c.polycoef[i] * x ** (i - 2) for i in k if i >= 2)
            row[j2.idx_v] -= slope
            g = -curve * float(dq[j2.idx_v]) ** 2
        rows.append(row)
        drift.append(g)
    return np.array(rows).reshape(-1, chain.nv), np.array(drift)


def _check_kkt(chain: ClosedChain, qa: np.ndarray, dqa: np.ndarray, ddqa: np.ndarray,
               friction: Friction | None = None, q_guess: np.ndarray | None = None,
               epsilon: float | None = None, tau_a: np.ndarray | None = None
               ) -> ConstraintDynamicsCheck:
    """The check of points, welds and couplings: M ddq + h = tau + J^T lambda, J ddq = -gamma.

    Solved by least squares; J, gamma: J1 - J2 and a1 - a2 ({B}, Pinocchio) for points and
    welds, :func:`_coupling_rows` for couplings (see the module notes).
    """
    batches = [as_batch(x, chain.na, n) for n, x in (("qa", qa), ("dqa", dqa), ("ddqa", ddqa))]
    same_batch(batches, ["qa", "dqa", "ddqa"])
    work, regularized = regularized_chain(chain, epsilon)
    res = inverse_dynamics_result(work, batches[0][0], batches[1][0], batches[2][0],
                                  friction=friction, q_guess=q_guess)
    applied = res.tau_a
    given = None if tau_a is None else as_batch(tau_a, chain.na, "tau_a")[0]
    if given is not None:
        applied = given if work is chain else given + (res.tau_a - inverse_dynamics_result(
            chain, batches[0][0], batches[1][0], batches[2][0], friction=friction,
            q_guess=q_guess).tau_a)
    model, data, nv, lwa = work.model, work.model.createData(), work.nv, pin.LOCAL_WORLD_ALIGNED
    n = res.tau_a.shape[0]
    ddq_k, lam_k = np.empty((n, nv)), np.empty((n, work.nc))
    for k in range(n):
        q, dq = res.q[k], res.dq[k]
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        h = pin.nonLinearEffects(model, data, q, dq)
        pin.computeJointJacobians(model, data, q)
        pin.forwardKinematics(model, data, q, dq, np.zeros(nv))
        J, g = np.zeros((work.nc, nv)), np.zeros(work.nc)
        C, gc = _coupling_rows(work, q, dq)
        i = 0
        for c, (f1, f2), rows in zip(work.closures, work.closure_frames, work.closure_rows,
                                     strict=True):
            if c.kind == "coupling":
                J[rows], g[rows] = C[i], gc[i]
                i += 1
                continue
            m = c.size
            J[rows] = (pin.getFrameJacobian(model, data, f1, lwa)
                       - pin.getFrameJacobian(model, data, f2, lwa))[:m]
            a1 = pin.getFrameClassicalAcceleration(model, data, f1, lwa).vector
            a2 = pin.getFrameClassicalAcceleration(model, data, f2, lwa).vector
            g[rows] = (a1 - a2)[:m]
        tau = np.zeros(nv)
        tau[work.idx_a] = applied[k]
        if friction is not None:
            tau -= friction.torques(work, dq)
        K = np.block([[M, -J.T], [J, np.zeros((work.nc, work.nc))]])
        sol = np.linalg.lstsq(K, np.concatenate([tau - h, -g]), rcond=1e-12)[0]
        ddq_k[k], lam_k[k] = sol[:nv], sol[nv:]
    return ConstraintDynamicsCheck(res.ddq, ddq_k, res.closure_forces, lam_k,
                                   res.tau_a if given is None else given, tuple(regularized))


#: Proximal mu relative to the mean diagonal of the Delassus matrix Phi M^-1 Phi^T, for
#: chains with redundant closure rows.
REDUNDANT_MU = 1e-3


def _proximal_settings(chain: ClosedChain, q: np.ndarray) -> pin.ProximalSettings:
    """The settings of ``pin.constraintDynamics`` for the check.

    Without redundant rows: mu = 1e-8, up to 50 proximal iterations. With redundant rows
    (nc > nv - na), the proximal iteration converges to the minimum-norm lambda, but rounding
    walks along the null space of Phi^T by about eps / mu per iteration (1e-6 relative with
    mu = 1e-8 on the redundant parallelogram), so mu is taken large, :data:`REDUNDANT_MU` times
    the mean diagonal of the Delassus matrix Phi M^-1 Phi^T at q, with up to 1000 iterations
    (lambda then equals the minimum-norm solution to about 1e-13 on the test chains).
    """
    if chain.nc <= chain.nv - chain.na:
        return pin.ProximalSettings(1e-14, 1e-14, 1e-8, 50)
    model, data = chain.model, chain.model.createData()
    P = State(chain, q).Phi
    Mq = pin.crba(model, data, q)
    delassus = P @ np.linalg.solve(Mq, P.T)
    mu = REDUNDANT_MU * float(np.trace(delassus)) / chain.nc
    return pin.ProximalSettings(1e-14, 1e-14, mu if mu > 0 else 1e-8, 1000)


def energy(chain: ClosedChain, q: np.ndarray, dq: np.ndarray) -> tuple[float, float]:
    """Kinetic and potential energy [J] of the chain at (q, dq), from Pinocchio.

    The potential is -sum m_i g . c_i with g = ``chain.model.gravity.linear``.

    Raises:
        InvalidChain: ``chain`` is not a :class:`noc.ClosedChain`.
    """
    model, data = check_chain(chain).model, chain.data
    kinetic = pin.computeKineticEnergy(model, data, q, dq)
    potential = pin.computePotentialEnergy(model, data, q)
    return float(kinetic), float(potential)
