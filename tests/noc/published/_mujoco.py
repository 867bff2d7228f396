"""MuJoCo as a second, independent judge of an MJCF mechanism: states mapped by joint name
between Pinocchio and MuJoCo, MuJoCo's mass matrix, bias and equality Jacobian, and the actuator
forces that MuJoCo's equations of motion need for a given acceleration."""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np
import pinocchio as pin


def _joints(model: pin.Model, mj: mujoco.MjModel) -> list[tuple[object, int, int]]:
    """(Pinocchio joint, MuJoCo qpos address, dof address) for every joint, by name."""
    out = []
    for j in range(1, model.njoints):
        jid = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_JOINT, model.names[j])
        if jid < 0:
            raise LookupError(f"joint {model.names[j]!r} is not in the MuJoCo model")
        out.append((model.joints[j], int(mj.jnt_qposadr[jid]), int(mj.jnt_dofadr[jid])))
    if sum(jm.nv for jm, _, _ in out) != mj.nv:
        raise LookupError("the two models have different velocity coordinates")
    return out


def to_mujoco(model: pin.Model, mj: mujoco.MjModel, q: np.ndarray, dq: np.ndarray,
              ddq: np.ndarray | None = None) -> tuple[np.ndarray, ...]:
    """qpos, qvel (and qacc) of MuJoCo for Pinocchio's q, dq (and ddq). A hinge's qpos is
    Pinocchio's q (Pinocchio's MJCF model places its bodies so); a ball's quaternion is
    (w, x, y, z) in MuJoCo, (x, y, z, w) in Pinocchio; both take the ball's angular velocity
    in the child body's frame."""
    qpos, qvel, qacc = np.zeros(mj.nq), np.zeros(mj.nv), np.zeros(mj.nv)
    for jm, a, b in _joints(model, mj):
        if jm.nq == 4:
            x, y, z, w = q[jm.idx_q:jm.idx_q + 4]
            qpos[a:a + 4] = (w, x, y, z)
        elif jm.nq == 1:
            qpos[a] = q[jm.idx_q]
        else:
            raise LookupError(f"joint {jm.shortname()} is not mapped")
        qvel[b:b + jm.nv] = dq[jm.idx_v:jm.idx_v + jm.nv]
        if ddq is not None:
            qacc[b:b + jm.nv] = ddq[jm.idx_v:jm.idx_v + jm.nv]
    return (qpos, qvel) if ddq is None else (qpos, qvel, qacc)


def from_mujoco(model: pin.Model, mj: mujoco.MjModel, qpos: np.ndarray, qvel: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
    """Pinocchio's q, dq for MuJoCo's qpos, qvel (the inverse of :func:`to_mujoco`)."""
    q, dq = np.zeros(model.nq), np.zeros(model.nv)
    for jm, a, b in _joints(model, mj):
        if jm.nq == 4:
            w, x, y, z = qpos[a:a + 4]
            q[jm.idx_q:jm.idx_q + 4] = (x, y, z, w)
        else:
            q[jm.idx_q] = qpos[a]
        dq[jm.idx_v:jm.idx_v + jm.nv] = qvel[b:b + jm.nv]
    return q, dq


def mujoco_terms(mj: mujoco.MjModel, qpos: np.ndarray, qvel: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """MuJoCo's mass matrix (armature included, ``mj_fullM``), bias ``qfrc_bias`` and the
    Jacobian of its constraint rows ``efc_J`` (dense), at (qpos, qvel), in MuJoCo's dof order."""
    mj.opt.jacobian = mujoco.mjtJacobian.mjJAC_DENSE
    data = mujoco.MjData(mj)
    data.qpos[:], data.qvel[:] = qpos, qvel
    mujoco.mj_forward(mj, data)
    M = np.zeros((mj.nv, mj.nv))
    mujoco.mj_fullM(mj, data, M)
    J = np.array(data.efc_J[: data.nefc * mj.nv]).reshape(data.nefc, mj.nv)
    return M, np.array(data.qfrc_bias), J


def mujoco_actuator_forces(model: pin.Model, mj: mujoco.MjModel, motors: Sequence[str],
                           q: np.ndarray, dq: np.ndarray, ddq: np.ndarray
                           ) -> tuple[np.ndarray, float]:
    """The actuator forces that MuJoCo's equations of motion need for ddq at (q, dq):
    M ddq + qfrc_bias = S^T tau_a + efc_J^T lambda solved by least squares for (tau_a, lambda).

    Returns:
        tau_a (na,) in the order of ``motors``, and the relative residual of the equations
        (about 1e-15 when ddq is a motion the mechanism can make with forces on the motors
        only).
    """
    qpos, qvel, qacc = to_mujoco(model, mj, q, dq, ddq)
    M, bias, J = mujoco_terms(mj, qpos, qvel)
    S = np.zeros((len(motors), mj.nv))
    for r, name in enumerate(motors):
        S[r, mj.jnt_dofadr[mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_JOINT, name)]] = 1.0
    rhs = M @ qacc + bias
    A = np.hstack([S.T, J.T])
    x = np.linalg.lstsq(A, rhs, rcond=None)[0]
    residual = float(np.linalg.norm(A @ x - rhs) / max(np.linalg.norm(rhs), 1.0))
    return x[: len(motors)], residual
