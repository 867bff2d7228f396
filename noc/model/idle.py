"""Idle coordinates and redundant actuation: what the closures leave free with the motors locked.

At the reference pose (closed, regular), once per chain, :func:`analyse` splits the motions
that keep the closures, null(Phi) = span B (nv x dof), by what the actuators do to them:

* Z = null(S B), the motions with every actuated joint locked (S selects the actuated
  velocities). A direction of Z is **idle** if it moves no body except by spinning bodies
  about their own lines: every point where a body connects to another (its joint's origin,
  its children's joint origins, its closure frames) keeps zero velocity. A body with two
  distinct such points can then only turn about the line through them (a rod with two ball
  ends). A body whose connections all sit at one point (a link inside a composite ball
  joint, a pendulum) must also keep its centre of mass still: it may only spin in place (a
  ball in its socket), a pendulum's swing is a real degree of freedom. Every direction of Z
  that is not idle is refused (:class:`~noc.errors.MobilityError`, with the body it moves).
* The idle basis N (nv x ni, orthonormal, zero actuated rows) is cut into coordinates, one per
  group of joints it moves (a reduced row-echelon form of N^T: a direct sum of spins with
  disjoint joints gives one coordinate per spin), each named after the body that spins and the
  two connections its line runs through.
* rank(S B) = dof - ni motions are driven by the actuators. With more actuated joints than
  that the chain is **redundantly actuated**: ``internal = na - (dof - ni)`` combinations of
  actuator forces (the null space of (S B)^T) move nothing. ``drivers`` are dof - ni actuated
  joints whose velocities determine the driven motion (pivoted QR of (S B)^T at the
  reference): the completion solves the others with the passive joints and checks them.

Zero idle velocity means dq orthogonal (Euclidean, in the tangent space) to N; the idle
velocities and accelerations are N^T dq and N^T ddq (the sample's N, continued from the
reference's; :func:`aligned`). The passive solves become minimum-norm (an SVD of Phi_u,
whose rank is nu - ni) and the assembly mode is the sign of det of the reduced block
Phi_u Q_ref (Q_ref an orthonormal basis of the complement of N_u at the reference).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from ..errors import MobilityError

__all__ = ["IDLE_RTOL", "NEAR_IDLE_RTOL", "IdleAnalysis", "IdleCoordinate", "aligned", "analyse",
           "connection_points", "connection_velocity", "null_basis"]

#: Point velocities (per unit idle velocity) below IDLE_RTOL times max(1, the largest entry of
#: the connection-point Jacobian) count as zero; singular values below RANK_RTOL (of
#: :mod:`noc.model.mobility`) times the largest count as zero.
IDLE_RTOL = 1e-8

#: Free motions whose connection points move by less than NEAR_IDLE_RTOL times the scale are
#: accepted as idle with a warning (a CAD file's joint origins a fraction of a millimetre off
#: the rod's line); above, they are a real passive freedom.
NEAR_IDLE_RTOL = 1e-2

_RANK_RTOL = 1e-9  # the mobility count's (noc.model.mobility.RANK_RTOL), without the import
_FREE_JOINTS = ("JointModelFreeFlyer", "JointModelPlanar", "JointModelTranslation")


@dataclass(frozen=True)
class IdleCoordinate:
    """One idle coordinate of a chain, at its reference pose.

    Attributes:
        name: what spins, e.g. ``"spin of rod about its line ball1--ball2"``.
        bodies: the links (URDF link names) that turn along it.
        joints: the joints whose velocities it moves (Pinocchio's order).
        direction: its unit direction in the tangent space at the reference, (nv,), zero on
            the actuated velocities; idle velocity v moves the joints by v * direction.
    """

    name: str
    bodies: tuple[str, ...]
    joints: tuple[str, ...]
    direction: np.ndarray = field(repr=False, compare=False)


@dataclass(frozen=True)
class IdleAnalysis:
    """What :func:`analyse` found at the reference pose.

    Attributes:
        dof: the degrees of freedom, nv - rank Phi.
        rank: the rank of Phi.
        idle: the idle coordinates.
        N: their directions as columns, (nv, ni), orthonormal.
        Q_u: an orthonormal basis of the complement of N's passive rows, (nu, nu - ni).
        drivers: positions (into ``chain.actuated``) of the dof - ni actuated joints that
            determine the driven motion.
        internal: the number of internal-force directions, na - (dof - ni) (0: not
            redundantly actuated).
    """

    dof: int
    rank: int
    idle: tuple[IdleCoordinate, ...]
    N: np.ndarray = field(repr=False)
    Q_u: np.ndarray = field(repr=False)
    drivers: np.ndarray = field(repr=False)
    internal: int

    @property
    def general(self) -> bool:
        """Whether the chain needs the general path (idle coordinates or redundancy)."""
        return bool(self.idle) or self.internal > 0


def null_basis(A: np.ndarray, rtol: float = _RANK_RTOL) -> tuple[np.ndarray, int]:
    """An orthonormal basis of null(A), (n, n - rank), and the rank, by the SVD of A (m, n)."""
    n = A.shape[1]
    if A.size == 0:
        return np.eye(n), 0
    _, s, Vt = np.linalg.svd(A)
    rank = int(np.count_nonzero(s > rtol * s[0])) if s.size and s[0] > 0.0 else 0
    return Vt[rank:].T.copy(), rank


def aligned(N: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """N (n, k) turned within its span to be closest to ``reference`` (n, k) (Procrustes).

    Keeps a basis of a moving subspace continuous: N R with R the orthogonal polar factor of
    N^T reference; for k = 1, the sign that makes N . reference >= 0.
    """
    if N.shape[1] == 0:
        return N
    U, _, Vt = np.linalg.svd(N.T @ reference)
    return N @ (U @ Vt)


def _link_names(model: pin.Model) -> list[str]:
    """The URDF link of every joint (its first BODY frame), else the joint's name."""
    names = list(model.names)
    found = [""] * model.njoints
    for f in model.frames:
        if f.type == pin.FrameType.BODY and not found[f.parentJoint]:
            found[f.parentJoint] = f.name
    return [found[j] or names[j] for j in range(model.njoints)]


def _connections(chain, data: pin.Data) -> list[list[tuple[str, np.ndarray]]]:
    """Per joint j (body j), its connection points in {B}: (name, position (3,))."""
    model = chain.model
    out: list[list[tuple[str, np.ndarray]]] = [[] for _ in range(model.njoints)]
    for j in range(1, model.njoints):
        if model.joints[j].shortname() not in _FREE_JOINTS:
            p = data.oMi[j].translation.copy()
            out[j].append((model.names[j], p))
            parent = model.parents[j]
            if parent:
                out[parent].append((model.names[j], p))
    for pair in chain.closure_frames:
        for f in pair or ():  # a joint coupling has no frames
            frame = model.frames[f]
            out[frame.parentJoint].append((frame.name, data.oMf[f].translation.copy()))
    return out


def connection_points(chain, q: np.ndarray) -> np.ndarray:
    """Every body's connection points at q (nq,), stacked, (k, 3) [m] in {B}.

    The idle spins do not move them: two closed configurations with the same points differ
    only by idle coordinates (:func:`noc.assembly_modes` counts them as one mode).
    """
    model = chain.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    pts = [p for points in _connections(chain, data) for _, p in points]
    return np.array(pts) if pts else np.zeros((0, 3))


def connection_velocity(chain, q: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """The velocity of every connection point along each direction, (3 k, d) [m/s per unit].

    ``directions`` (nv, d); the rows stack, for every body, the velocities of its connection
    points (zero for idle directions) and, for a body whose connections all sit at one point,
    the velocity of its centre of mass (which must also be zero). The check of
    :func:`analyse`; at another q, it tells whether the directions are still idle there.
    """
    return _rows(chain, q)[0] @ directions


def _rows(chain, q: np.ndarray) -> tuple[np.ndarray, list[tuple[int, str]]]:
    """The connection-point Jacobian (3 k, nv) at q and, per 3-row block, (joint, what)."""
    model = chain.model
    data = model.createData()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    rows, owners = [], []
    for j, points in enumerate(_connections(chain, data)):
        if j == 0:
            continue
        J = pin.getJointJacobian(model, data, j, pin.WORLD)  # [v at the origin; omega]
        v, w = J[:3], J[3:]
        for name, p in points:
            rows.append(v - np.cross(p, w.T).T)  # v(p) = v_O + omega x p
            owners.append((j, f"point {name}"))
        spread = max((float(np.linalg.norm(p - points[0][1])) for _, p in points),
                     default=0.0)
        inertia = model.inertias[j]
        if spread <= 1e-9 and inertia.mass > 0.0:
            # every connection at one point (a link of a composite ball, a pendulum): the
            # body may only spin in place, its centre of mass still
            c = data.oMi[j].act(inertia.lever)
            rows.append(v - np.cross(c, w.T).T)
            owners.append((j, "centre of mass"))
    return (np.vstack(rows) if rows else np.zeros((0, model.nv))), owners


def _groups(N: np.ndarray, small: float = 1e-12) -> list[np.ndarray]:
    """N's span cut into blocks with disjoint supports: a list of (nv, k_i) orthonormal.

    Entries below ``small`` times a vector's largest do not count in its support.
    """
    ni = N.shape[1]
    # reduced row-echelon form of N^T with partial pivoting on columns
    R = N.T.copy()
    pivots = []
    row = 0
    for col in range(R.shape[1]):
        if row == ni:
            break
        k = row + int(np.argmax(np.abs(R[row:, col])))
        if abs(R[k, col]) < 1e-8:
            continue
        R[[row, k]] = R[[k, row]]
        R[row] /= R[row, col]
        for i in range(ni):
            if i != row:
                R[i] -= R[i, col] * R[row]
        pivots.append(col)
        row += 1
    support = [set(np.flatnonzero(np.abs(r) > small * np.abs(r).max())) for r in R]
    label = list(range(ni))
    for a in range(ni):  # union of overlapping supports
        for b in range(a + 1, ni):
            if support[a] & support[b]:
                old, new = label[b], label[a]
                label = [new if x == old else x for x in label]
    out = []
    for g in sorted(set(label)):
        vecs = R[[i for i in range(ni) if label[i] == g]].T
        Q, _ = np.linalg.qr(vecs)
        out.append(Q)
    return out


def analyse(chain, q: np.ndarray, P: np.ndarray, where: str = "reference") -> IdleAnalysis:
    """The degrees of freedom, idle coordinates and redundancy at a closed, regular q (nq,).

    ``P`` is Phi at q (nc, nv), in any orthogonal change of rows (the closures' frames).

    Raises:
        MobilityError: some motion with the actuators locked is not idle (a real passive
            degree of freedom); the message names the body it moves.
    """
    model, nv = chain.model, chain.nv
    idx_a, idx_u = chain.idx_a, chain.idx_u
    B, rank = null_basis(P) if chain.nc else (np.eye(nv), 0)
    dof = nv - rank
    Zu = null_basis(P[:, idx_u])[0] if chain.nc else np.eye(len(idx_u))
    Z = np.zeros((nv, Zu.shape[1]))
    Z[idx_u] = Zu
    N = np.zeros((nv, 0))
    if Z.shape[1]:
        C, owners = _rows(chain, q)
        W = C @ Z
        scale = max(1.0, float(np.abs(C).max(initial=0.0)))
        _, s, Vt = np.linalg.svd(W) if W.size else (None, np.zeros(0), np.eye(Z.shape[1]))
        moving = int(np.count_nonzero(s > NEAR_IDLE_RTOL * scale))
        if moving:
            worst = W @ Vt[0]
            blocks = np.linalg.norm(worst[: 3 * (len(worst) // 3)].reshape(-1, 3), axis=1) \
                if worst.size else np.zeros(0)
            k = int(np.argmax(blocks)) if blocks.size else 0
            j, what = owners[k] if owners else (0, "")
            link = _link_names(model)[j]
            reason = (f"{moving} of the {Z.shape[1]} motion(s) left free with the actuators "
                      f"locked {'is' if moving == 1 else 'are'} not an idle spin: it moves "
                      f'body "{link}" (joint {model.names[j]}, its '
                      f"{what})")
            raise MobilityError(dof, rank, nv, chain.actuated,
                                q if chain.nc else None,
                                where="at q_reference" if where == "reference" else
                                "at the first state that closes the loops",
                                reason=reason, idle=Z.shape[1] - moving,
                                missing=moving)
        near = float(s[0]) / scale if s.size else 0.0
        if near > IDLE_RTOL:
            _warn_nearly_idle(chain, W, Vt, owners, near, int(np.count_nonzero(
                s > IDLE_RTOL * scale)))
        N = Z
    else:
        near = 0.0
    groups = _groups(N, max(1e-12, min(0.1, 10.0 * near))) if N.shape[1] else []
    N = np.hstack(groups) if groups else np.zeros((nv, 0))
    if N.shape[1]:  # the closest orthonormal basis (groups of nearly idle spins overlap)
        U, _, Vt2 = np.linalg.svd(N, full_matrices=False)
        N = U @ Vt2
    idle = tuple(_named(chain, q, N[:, i], max(1e-10, min(0.1, 10.0 * near)))
                 for i in range(N.shape[1]))
    N = np.column_stack([c.direction for c in idle]) if idle else N
    Q_u = null_basis(N[idx_u].T)[0] if idle else np.eye(len(idx_u))
    # the driven motions: B with N projected out; its actuated rows, rank dof - ni
    driven = dof - N.shape[1]
    SB = B[idx_a]
    if chain.na > driven and driven >= 0:
        from scipy.linalg import qr
        _, _, piv = qr(SB.T, pivoting=True, mode="economic")
        drivers = np.sort(piv[:driven])
    else:
        drivers = np.arange(chain.na)
    return IdleAnalysis(dof, rank, idle, N, Q_u, drivers, max(chain.na - driven, 0))


def _warn_nearly_idle(chain, W: np.ndarray, Vt: np.ndarray, owners: list, near: float,
                      count: int) -> None:
    """One warning: ``count`` free motions are idle spins only to ``near`` (relative)."""
    worst = W @ Vt[0]
    blocks = np.linalg.norm(worst.reshape(-1, 3), axis=1)
    k = int(np.argmax(blocks))
    j, what = owners[k]
    link = _link_names(chain.model)[j]
    warnings.warn(
        f"{count} motion(s) left free with the actuators locked are idle spins only nearly: "
        f'they move {what} of body "{link}" by up to {float(blocks[k]):.3g} m/s per rad/s '
        f"({near:.2g} of the scale; the file's joint origins may be a little off the rods' "
        "lines); they are treated as idle coordinates (no force on them, zero velocity "
        "unless given)", UserWarning, stacklevel=2)


def _named(chain, q: np.ndarray, n: np.ndarray, small: float = 1e-10) -> IdleCoordinate:
    """The idle coordinate along unit n (nv,): its bodies, joints, name; sign fixed.

    Joints and bodies that move less than ``small`` (relative) along it are not named.
    """
    model = chain.model
    k = int(np.argmax(np.abs(n)))
    n = n if n[k] > 0 else -n
    data = model.createData()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    links = _link_names(model)
    points = _connections(chain, data)
    turning = []
    for j in range(1, model.njoints):
        w = pin.getJointJacobian(model, data, j, pin.WORLD)[3:] @ n
        if float(np.linalg.norm(w)) > max(1e-8, small):
            turning.append((float(np.linalg.norm(w)), j))
    joints = tuple(model.names[j] for j in range(1, model.njoints)
                   if np.abs(n[model.joints[j].idx_v:model.joints[j].idx_v
                               + model.joints[j].nv]).max() > small)
    # the body that spins about a line: two distinct connection points; the fastest and
    # longest line first (a rod rather than a link inside its ball)
    best, score = None, 0.0
    for w, j in turning:
        pts = points[j]
        for a in range(len(pts)):
            for b in range(a + 1, len(pts)):
                length = float(np.linalg.norm(pts[a][1] - pts[b][1]))
                if length > 1e-9 and w * length > score:
                    best, score = (j, pts[a][0], pts[b][0]), w * length
    if best is None and turning:
        j = sorted(turning, reverse=True)[0][1]
        name = f"spin of {links[j]} about its point {points[j][0][0] if points[j] else ''}"
    elif best is None:
        name = "idle motion of " + ", ".join(joints)
    else:
        name = f"spin of {links[best[0]]} about its line {best[1]}--{best[2]}"
    bodies = tuple(links[j] for _, j in sorted(turning, reverse=True))
    return IdleCoordinate(name, bodies, joints, n.copy())
