"""An independent reference for closed-chain inverse dynamics: Pinocchio's constrained dynamics.

Given a ``pin.Model``, its closures (point or weld, between two named frames) and the actuated
joints, :func:`check_inverse_dynamics` judges an inverse-dynamics result (q, dq, ddq, tau_a)
by Pinocchio alone, never by noc's Phi, L or State:

- the closures as Pinocchio's legacy ``RigidConstraintModel`` (CONTACT_3D for a point,
  CONTACT_6D for a weld, between the frames' parent joints at the frames' placements, LOCAL),
  in ``StdVec_RigidConstraintModel`` / ``StdVec_RigidConstraintData`` containers, no
  Baumgarte correction;
- tau = S^T tau_a (tau_a on the actuated joints' velocity entries, zero on every other one);
- ``pin.constraintDynamics(model, data, q, dq, tau, ...)`` gives ddq, which must equal the
  result's ddq (its actuated entries the prescribed ddqa, the others, idle ones included, the
  result's solution) to ``rtol`` relative: ``|ddq_pin - ddq| / max(|ddq|, 1)``;
- the closure residuals of q and dq, by frame placements and frame velocities: for a point
  ``|p1 - p2|`` [m] and the relative velocity of the two points [m/s]; for a weld
  ``|log6(oMc1^-1 oMc2)|`` and the relative spatial velocity in c1.

Closure rows that are redundant (a planar loop closed by a 3-D point, a weld of a planar
linkage) make the KKT system of ``constraintDynamics`` singular at mu = 0; the proximal
iterations with mu > 0 solve it (the accelerations are unique even where the closure forces
are not). mu is taken relative to the least non-zero eigenvalue of Pinocchio's Delassus
matrix J M^-1 J^T. Pinocchio's own convergence test does not settle (its relative residual
scales like 1/mu), so the reference measures its precision instead: the same call with 100 mu
must give the same ddq to half the tolerance, else the check fails saying so (a mass matrix
too ill-conditioned for the reference to judge at that tolerance).

Besides, Pinocchio's own terms judge the result without the proximal solver: with M
(``crba``), h (``nonLinearEffects``) and the closure Jacobian J, the equations of motion
``M ddq + h = S^T tau_a + J^T lambda`` (lambda by least squares) must hold to ``rtol``
relative to the largest of ``|M ddq|``, ``|h|``, ``|S^T tau_a|``, and the closures' relative
accelerations at ddq (classical ones of the two points for a point, ``c1Xc2 a2 - a1 - v1 x
c1Xc2 v2`` of the LOCAL frame accelerations for a weld: ``J ddq + gamma``) must vanish. Where a
motion has almost no inertia (a spin of 1e-11 kg m^2), its acceleration moves these residuals
by no more than round-off, so only the comparison with ``constraintDynamics`` sees it; a wrong
acceleration of a motion with inertia, or a force off by 1e-6, fails both.

A motion that the closures allow and that carries no inertia at all (a rod with zero inertia
about its own axis, spinning between two ball ends) has no acceleration law: any acceleration
along it satisfies the dynamics, and the two solutions are compared modulo such motions (their
number is reported as ``undetermined``). Where the closures do not hold what M leaves free (a
massless leaf body), ``constraintDynamics`` returns NaN, or the Delassus matrix is degenerate:
that is reported as :class:`ReferenceUnavailable`, never as a pass.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

__all__ = ["ReferenceCheck", "ReferenceUnavailable", "check_inverse_dynamics", "check_result",
           "kkt_inverse_dynamics", "closure_acceleration",
           "closure_residuals", "closure_spec", "constraint_jacobian", "constraints"]

#: Proximal mu relative to the least non-zero eigenvalue of J M^-1 J^T, and the iterations
#: run (Pinocchio stops early only where its own test is met).
MU_RELATIVE, MAX_ITER = 1e-3, 200

_KINDS = {"point": pin.ContactType.CONTACT_3D, "3d": pin.ContactType.CONTACT_3D,
          "frame": pin.ContactType.CONTACT_6D, "6d": pin.ContactType.CONTACT_6D}


class ReferenceUnavailable(RuntimeError):
    """Pinocchio's constrained dynamics cannot judge this case (say why)."""


def closure_spec(closure: object) -> tuple[str, str, str]:
    """(frame1, frame2, kind) of a closure given as a tuple or as an object with those fields."""
    if isinstance(closure, tuple | list):
        frame1, frame2, kind = closure
    else:  # a noc.Closure (a noc.JointCoupling has no frames: refused below)
        frame1, frame2 = getattr(closure, "frame1", None), getattr(closure, "frame2", None)
        kind = getattr(closure, "kind", None)
    kind = str(kind).lower()
    if kind not in _KINDS:
        raise ReferenceUnavailable(f"the reference handles point and weld closures only; got "
                                   f"{kind!r} between {frame1!r} and {frame2!r}")
    return str(frame1), str(frame2), kind


@dataclass(frozen=True)
class ReferenceCheck:
    """What the reference found, per sample (leading axis N).

    Attributes:
        ddq: the result's accelerations, (N, nv).
        ddq_pinocchio: ``pin.constraintDynamics`` for tau = S^T tau_a, (N, nv).
        ddqa: the prescribed actuated accelerations, (N, na), or None.
        ddqa_result: the result's actuated accelerations, (N, na).
        position_residual: ``|closure residual of q|`` over all closures, (N,) [m, rad].
        velocity_residual: ``|relative velocity of the closure frames|``, (N,) [m/s, rad/s].
        settling: the reference's own precision, (N,): ``|ddq_pin(mu) - ddq_pin(100 mu)|`` /
            max(``|ddq_pin|``, 1) for two proximal mu (see the module notes).
        undetermined: the number of motions the closures allow that carry no inertia (no
            force and no acceleration law: any acceleration along them satisfies the
            dynamics), (N,) int; the accelerations are compared modulo these.
        dynamics_residual: ``|M ddq + h - S^T tau_a - J^T lambda|`` (lambda by least
            squares) over the largest of ``|M ddq|``, ``|h|``, ``|S^T tau_a|``, (N,).
        acceleration_residual: ``|J ddq + gamma|``, the closures' relative accelerations at
            ddq, (N,) [m/s^2, rad/s^2].
    """

    ddq: np.ndarray
    ddq_pinocchio: np.ndarray
    ddqa: np.ndarray | None
    ddqa_result: np.ndarray
    position_residual: np.ndarray
    velocity_residual: np.ndarray
    settling: np.ndarray
    undetermined: np.ndarray
    _difference: np.ndarray
    dynamics_residual: np.ndarray | None = None
    acceleration_residual: np.ndarray | None = None

    @property
    def acceleration_error(self) -> np.ndarray:
        """``|ddq_pin - ddq| / max(|ddq|, 1)`` per sample, (N,), modulo the motions without
        inertia (:attr:`undetermined`)."""
        return (np.linalg.norm(self._difference, axis=-1)
                / np.maximum(np.linalg.norm(self.ddq, axis=-1), 1.0))

    @property
    def prescribed_error(self) -> np.ndarray:
        """``|ddqa_result - ddqa| / max(|ddqa|, 1)`` per sample, (N,) (zeros without ddqa)."""
        if self.ddqa is None:
            return np.zeros(len(self.ddq))
        diff = np.linalg.norm(self.ddqa_result - self.ddqa, axis=-1)
        return diff / np.maximum(np.linalg.norm(self.ddqa, axis=-1), 1.0)

    def failures(self, rtol: float = 1e-9, residual: float = 1e-9) -> list[str]:
        """The checks that fail, one line each (empty if all pass; NaN fails)."""
        out = []
        for name, values, tol in (("acceleration error vs constraintDynamics",
                                   self.acceleration_error, rtol),
                                  ("prescribed ddqa error", self.prescribed_error, rtol),
                                  ("closure residual of q", self.position_residual, residual),
                                  ("closure residual of dq", self.velocity_residual, residual),
                                  ("equations of motion by Pinocchio's M, h and J",
                                   _or_zeros(self.dynamics_residual), rtol),
                                  ("closure residual of ddq",
                                   _or_zeros(self.acceleration_residual), residual),
                                  ("the reference's own precision (constraintDynamics at two "
                                   "proximal mu)", self.settling, 0.5 * rtol)):
            worst = float(np.max(values)) if values.size else 0.0
            if not (np.all(np.isfinite(values)) and worst <= tol):
                out.append(f"{name}: {worst:.3e} > {tol:.0e} (sample {int(np.argmax(values))})")
        return out

    def ok(self, rtol: float = 1e-9, residual: float = 1e-9) -> bool:
        """True if every check passes."""
        return not self.failures(rtol, residual)

    def max_error(self) -> float:
        """The largest acceleration error over the samples (for reports)."""
        return float(np.max(self.acceleration_error))


def constraints(model: pin.Model, closures: Sequence[object]
                ) -> tuple[list[tuple[str, str, str]], object, object]:
    """The closures' (frame1, frame2, kind), and their legacy constraint models and datas
    (StdVec containers, LOCAL)."""
    specs = [closure_spec(c) for c in closures]
    cms, cds = pin.StdVec_RigidConstraintModel(), pin.StdVec_RigidConstraintData()
    for frame1, frame2, kind in specs:
        for name in (frame1, frame2):
            if not model.existFrame(name):
                raise ReferenceUnavailable(f"frame {name!r} is not in the model")
        F1, F2 = (model.frames[model.getFrameId(n)] for n in (frame1, frame2))
        rc = pin.RigidConstraintModel(_KINDS[kind], model, F1.parentJoint, F1.placement,
                                      F2.parentJoint, F2.placement, pin.LOCAL)
        cms.append(rc)
        cds.append(rc.createData())
    return specs, cms, cds


def closure_residuals(model: pin.Model, data: pin.Data,
                      specs: list[tuple[str, str, str]], q: np.ndarray, dq: np.ndarray
                      ) -> tuple[float, float]:
    """|closure residual| of q and of dq, from frame placements and velocities."""
    pin.forwardKinematics(model, data, q, dq)
    pos, vel = [], []
    for frame1, frame2, kind in specs:
        F1, F2 = (model.frames[model.getFrameId(n)] for n in (frame1, frame2))
        oM1 = data.oMi[F1.parentJoint] * F1.placement
        oM2 = data.oMi[F2.parentJoint] * F2.placement
        v1 = pin.getFrameVelocity(model, data, F1.parentJoint, F1.placement, pin.LOCAL)
        v2 = pin.getFrameVelocity(model, data, F2.parentJoint, F2.placement, pin.LOCAL)
        c1Mc2 = oM1.actInv(oM2)
        if _KINDS[kind] == pin.ContactType.CONTACT_3D:
            pos.append(oM2.translation - oM1.translation)
            # the classical velocities of the two points, in {B}
            vel.append(oM2.rotation @ v2.linear - oM1.rotation @ v1.linear)
        else:
            pos.append(pin.log6(c1Mc2).vector)
            vel.append((c1Mc2.act(v2) - v1).vector)
    return (float(np.linalg.norm(np.concatenate(pos))) if pos else 0.0,
            float(np.linalg.norm(np.concatenate(vel))) if vel else 0.0)


def constraint_jacobian(model: pin.Model, data: pin.Data, q: np.ndarray, cms: object,
                        cds: object) -> np.ndarray:
    """Pinocchio's Jacobian of the legacy constraints at q, (rows, nv) (calc first, as
    Pinocchio requires)."""
    pin.computeJointJacobians(model, data, q)
    for cm, cd in zip(cms, cds, strict=True):
        cm.calc(model, data, cd)
    return pin.getConstraintsJacobian(model, data, cms, cds)


def _settings(model: pin.Model, data: pin.Data, q: np.ndarray, cms: object, cds: object
              ) -> pin.ProximalSettings:
    """mu relative to the least non-zero eigenvalue of the Delassus matrix J M^-1 J^T at q
    (Pinocchio's own J and M): each proximal iteration then shrinks the error of every
    determined direction by about MU_RELATIVE; the redundant directions (zero eigenvalues)
    do not change the accelerations."""
    J = constraint_jacobian(model, data, q, cms, cds)
    M = pin.crba(model, data, q)
    # (a pseudo-inverse: a spin without inertia makes M singular, and constraintDynamics
    # still solves the closed chain where the closures hold what M leaves free)
    eig = np.linalg.eigvalsh(J @ np.linalg.pinv(M) @ J.T)
    if not np.all(np.isfinite(eig)) or eig[-1] <= 0:
        raise ReferenceUnavailable("the closure Jacobian or the mass matrix is degenerate at "
                                   "this q: constraintDynamics cannot judge it")
    least = float(np.min(eig[eig > 1e-10 * eig[-1]]))
    return pin.ProximalSettings(1e-13, 1e-13, MU_RELATIVE * least, MAX_ITER)


def check_inverse_dynamics(model: pin.Model, closures: Sequence[object],
                           actuated: Sequence[str], q: np.ndarray, dq: np.ndarray,
                           ddq: np.ndarray, tau_a: np.ndarray,
                           ddqa: np.ndarray | None = None) -> ReferenceCheck:
    """Judge an inverse-dynamics result by ``pin.constraintDynamics`` (see the module notes).

    Args:
        model: the open tree (Pinocchio), with the closure frames and gravity.
        closures: (frame1, frame2, kind) tuples or objects with those fields; kind ``point``
            (``3d``) or ``frame`` (``6d``).
        actuated: the actuated one-dof joints, in the order of ``tau_a``.
        q: configurations, (N, nq) or (nq,).
        dq, ddq: velocities and accelerations, (N, nv) or (nv,).
        tau_a: actuator forces, (N, na) or (na,) [N or N m].
        ddqa: the prescribed actuated accelerations, (N, na) or (na,), or None.

    Returns:
        a :class:`ReferenceCheck` with a leading sample axis.

    Raises:
        ReferenceUnavailable: an unsupported closure kind, a frame or joint not in the model,
            a joint that is not one-dof, a mass matrix that Pinocchio cannot invert, or NaN
            from constraintDynamics.
    """
    q, dq, ddq, tau_a = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, dq, ddq, tau_a))
    n = q.shape[0]
    idx = []
    for name in actuated:
        if not model.existJointName(name):
            raise ReferenceUnavailable(f"joint {name!r} is not in the model")
        joint = model.joints[model.getJointId(name)]
        if joint.nv != 1:
            raise ReferenceUnavailable(f"actuated joint {name!r} has nv={joint.nv}, not 1")
        idx.append(joint.idx_v)
    specs, cms, cds = constraints(model, closures)
    data = model.createData()
    ddq_pin = np.empty((n, model.nv))
    pos, vel, settling = np.empty(n), np.empty(n), np.zeros(n)
    undetermined, difference = np.zeros(n, dtype=int), np.empty((n, model.nv))
    dynamics, accelerations = np.empty(n), np.empty(n)
    if len(cms):
        pin.initConstraintDynamics(model, data, cms, cds)
    for k in range(n):
        tau = np.zeros(model.nv)
        tau[idx] = tau_a[k]
        free = np.zeros((model.nv, 0))
        if len(cms):
            settings = _settings(model, data, q[k], cms, cds)
            ddq_pin[k] = pin.constraintDynamics(model, data, q[k], dq[k], tau, cms, cds,
                                                settings)
            other = pin.ProximalSettings(1e-13, 1e-13, 100.0 * settings.mu, MAX_ITER)
            again = pin.constraintDynamics(model, data, q[k], dq[k], tau, cms, cds, other)
            free = _without_inertia(model, data, q[k], cms, cds)
            settling[k] = (np.linalg.norm(_modulo(again - ddq_pin[k], free))
                           / max(np.linalg.norm(ddq_pin[k]), 1.0))
        else:
            ddq_pin[k] = pin.aba(model, data, q[k], dq[k], tau)
        if not np.all(np.isfinite(ddq_pin[k])):
            raise ReferenceUnavailable(f"constraintDynamics returned NaN at sample {k} (a "
                                       "massless leaf body makes the mass matrix singular)")
        undetermined[k] = free.shape[1]
        difference[k] = _modulo(ddq_pin[k] - ddq[k], free)
        pos[k], vel[k] = closure_residuals(model, data, specs, q[k], dq[k])
        dynamics[k] = _dynamics_residual(model, data, q[k], dq[k], ddq[k], tau, cms, cds)
        accelerations[k] = closure_acceleration(model, data, specs, q[k], dq[k], ddq[k])
    given = None if ddqa is None else np.atleast_2d(np.asarray(ddqa, dtype=float))
    return ReferenceCheck(ddq, ddq_pin, given, ddq[:, idx], pos, vel, settling, undetermined,
                          difference, dynamics, accelerations)


def _or_zeros(values: np.ndarray | None) -> np.ndarray:
    return np.zeros(0) if values is None else values


def _dynamics_residual(model: pin.Model, data: pin.Data, q: np.ndarray, dq: np.ndarray,
                       ddq: np.ndarray, tau: np.ndarray, cms: object, cds: object) -> float:
    """|M ddq + h - tau - J^T lambda| / max(|M ddq|, |h|, |tau|), lambda by least squares."""
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    h = pin.nonLinearEffects(model, data, q, dq)
    r = M @ ddq + h - tau
    scale = max(float(np.linalg.norm(M @ ddq)), float(np.linalg.norm(h)),
                float(np.linalg.norm(tau)), 1e-300)
    if len(cms):
        J = constraint_jacobian(model, data, q, cms, cds)
        r = r - J.T @ np.linalg.lstsq(J.T, r, rcond=None)[0]
    return float(np.linalg.norm(r)) / scale


def closure_acceleration(model: pin.Model, data: pin.Data, specs: list[tuple[str, str, str]],
                         q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> float:
    """|J ddq + gamma|: the closures' relative accelerations at ddq, from Pinocchio's frame
    accelerations (classical, in {B}, for a point; the derivative of the relative spatial
    velocity in c1, ``c1Xc2 a2 - a1 - v1 x c1Xc2 v2``, for a weld)."""
    pin.forwardKinematics(model, data, q, dq, ddq)
    out = []
    for frame1, frame2, kind in specs:
        F1, F2 = (model.frames[model.getFrameId(n)] for n in (frame1, frame2))
        if _KINDS[kind] == pin.ContactType.CONTACT_3D:
            a1, a2 = (pin.getFrameClassicalAcceleration(model, data, F.parentJoint, F.placement,
                                                        pin.LOCAL_WORLD_ALIGNED).linear
                      for F in (F1, F2))
            out.append(a2 - a1)
            continue
        X = (data.oMi[F1.parentJoint] * F1.placement).actInv(
            data.oMi[F2.parentJoint] * F2.placement)
        v1, v2 = (pin.getFrameVelocity(model, data, F.parentJoint, F.placement, pin.LOCAL)
                  for F in (F1, F2))
        a1, a2 = (pin.getFrameAcceleration(model, data, F.parentJoint, F.placement, pin.LOCAL)
                  for F in (F1, F2))
        out.append((X.act(a2) - a1 - v1.cross(X.act(v2))).vector)
    return float(np.linalg.norm(np.concatenate(out))) if out else 0.0


#: A motion that the closures allow is without inertia where the mass matrix on the closures'
#: null space has an eigenvalue below this fraction of its largest.
NO_INERTIA = 1e-12


def _without_inertia(model: pin.Model, data: pin.Data, q: np.ndarray, cms: object,
                     cds: object) -> np.ndarray:
    """An orthonormal basis (nv, k) of the motions the closures allow that carry no inertia:
    N V0, N the null space of Pinocchio's closure Jacobian, V0 the eigenvectors of N^T M N with
    (numerically) zero eigenvalues (a spin of a body with no inertia about its axis)."""
    J = constraint_jacobian(model, data, q, cms, cds)
    _, s, vt = np.linalg.svd(J)
    N = vt[int(np.sum(s > 1e-10 * s[0])):].T
    if N.shape[1] == 0:
        return N
    M = pin.crba(model, data, q)
    eig, V = np.linalg.eigh(N.T @ M @ N)
    return N @ V[:, eig < NO_INERTIA * max(eig[-1], 0.0)]


def _modulo(x: np.ndarray, basis: np.ndarray) -> np.ndarray:
    """x without its components along the orthonormal columns of ``basis``."""
    return x - basis @ (basis.T @ x) if basis.shape[1] else x


def check_result(result: object, ddqa: np.ndarray | None = None) -> ReferenceCheck:
    """:func:`check_inverse_dynamics` of a ``noc.InverseDynamicsResult``: its chain's model,
    closures and actuated joints (names only), its q, dq, ddq and tau_a."""
    chain = result.chain  # type: ignore[attr-defined]
    return check_inverse_dynamics(chain.model, chain.closures, chain.actuated, result.q,
                                  result.dq, result.ddq, result.tau_a, ddqa)


def kkt_inverse_dynamics(model: pin.Model, closures: Sequence[object], actuated: Sequence[str],
                         q: np.ndarray, dq: np.ndarray, ddqa: np.ndarray
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Hybrid inverse dynamics at one closed state by Pinocchio's terms alone (for the tests of
    the judges): ddq and tau_a with M ddq + h = S^T tau_a + J^T lambda, J ddq + gamma = 0 and
    S ddq = ddqa, by least squares (the least-norm tau_a where the motors are redundant). The
    drift gamma = -J ddq0 for any ddq0 that ``constraintDynamics`` returns at (q, dq).

    Returns:
        ddq (nv,) and tau_a (na,).
    """
    specs, cms, cds = constraints(model, closures)
    data = model.createData()
    J = constraint_jacobian(model, data, q, cms, cds)
    pin.initConstraintDynamics(model, data, cms, cds)
    settings = _settings(model, data, q, cms, cds)
    ddq0 = pin.constraintDynamics(model, data, q, dq, np.zeros(model.nv), cms, cds, settings)
    gamma = -J @ ddq0
    nv, nc, na = model.nv, J.shape[0], len(actuated)
    S = np.zeros((na, nv))
    for r, name in enumerate(actuated):
        S[r, model.joints[model.getJointId(name)].idx_v] = 1.0
    A = np.zeros((nv + nc + na, nv + na + nc))
    A[:nv, :nv], A[:nv, nv:nv + na], A[:nv, nv + na:] = pin.crba(model, data, q), -S.T, -J.T
    A[nv:nv + nc, :nv], A[nv + nc:, :nv] = J, S
    b = np.concatenate([-pin.nonLinearEffects(model, data, q, dq), -gamma, ddqa])
    x = np.linalg.lstsq(A, b, rcond=None)[0]
    return x[:nv], x[nv:nv + na]
