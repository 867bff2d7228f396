"""What the robot tests share: motions, MuJoCo as an independent engine, lcaba.

* :class:`Sinusoids`: a joint-space motion qa(t) = qa0 + A sin(w t + phi), with its exact
  derivatives.
* :class:`Engine`: a MuJoCo model of a robot whose joints are all one-dof and carry the names of
  the joints of the noc chain of its URDF, so that q, dq, ddq map to qpos, qvel, qacc by name.
  :meth:`Engine.inverse` resolves MuJoCo's rigid-body terms (``mj_fullM``, ``qfrc_bias``) with
  its equality-constraint Jacobian (the ``efc_J`` rows of the connects):
  M ddq + bias = S^T tau_a + J^T lambda, by least squares, as ``tests/psp3_pin/test_mujoco.py``.
  :meth:`Engine.track` runs ``mj_step`` open loop under given forces.
* :func:`lcaba`: Pinocchio's loop-constrained ABA on a chain's tree and closures.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin

import noc
from noc.verify import rigid_constraints

#: The robots' folder.
ROBOTS = Path(__file__).resolve().parents[2] / "robots"


@dataclass(frozen=True)
class Sinusoids:
    """qa(t) = qa0 + amplitude sin(omega t + phase), per actuated joint [rad, rad/s]."""

    qa0: np.ndarray
    amplitude: np.ndarray
    omega: np.ndarray
    phase: np.ndarray

    def __call__(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """qa, dqa, ddqa at the times t (N,), each (N, na)."""
        t = np.asarray(t, dtype=float)[:, None]
        s, c = np.sin(self.omega * t + self.phase), np.cos(self.omega * t + self.phase)
        return (self.qa0 + self.amplitude * s, self.amplitude * self.omega * c,
                -self.amplitude * self.omega**2 * s)


class Engine:
    """A MuJoCo model with the index maps to a noc chain whose joints are all one-dof."""

    def __init__(self, xml: str | Path, chain: noc.ClosedChain):
        path = Path(xml)
        self.m = mujoco.MjModel.from_xml_path(str(path))
        self.d = mujoco.MjData(self.m)
        self.chain = chain
        pm = chain.model
        names = [pm.names[j] for j in range(1, pm.njoints)]
        assert all(pm.joints[pm.getJointId(n)].nq == 1 for n in names)
        assert self.m.nq == self.m.nv == pm.nv == len(names)
        self.pin_idx = np.array([pm.joints[pm.getJointId(n)].idx_q for n in names])
        self.mj_idx = np.array([self.m.jnt_qposadr[self.m.joint(n).id] for n in names])
        assert np.array_equal(self.mj_idx, [self.m.jnt_dofadr[self.m.joint(n).id]
                                            for n in names])
        self.act = np.array([self.m.jnt_dofadr[self.m.joint(n).id] for n in chain.actuated])
        # the actuators drive the chain's actuated joints, in its order, with gear 1
        assert [self.m.joint(int(self.m.actuator_trnid[k, 0])).name
                for k in range(self.m.nu)] == list(chain.actuated)
        assert np.all(self.m.actuator_gear[:, 0] == 1.0)
        self.sites = [(int(self.m.eq_obj1id[k]), int(self.m.eq_obj2id[k]))
                      for k in range(self.m.neq)]
        assert np.all(self.m.eq_objtype == mujoco.mjtObj.mjOBJ_SITE)

    def set_state(self, q: np.ndarray, dq: np.ndarray) -> None:
        """The chain's q, dq (nv,) into MuJoCo's qpos, qvel, by joint name."""
        self.d.qpos[self.mj_idx] = q[self.pin_idx]
        self.d.qvel[self.mj_idx] = dq[self.pin_idx]

    def inverse(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray
                ) -> tuple[np.ndarray, float, np.ndarray]:
        """Actuator forces (na,), the least-squares residual, and the system matrix A.

        M ddq + qfrc_bias = S^T tau_a + J_eq^T lambda at a state that closes the loops, with
        J_eq the ``efc_J`` rows of the equality constraints after ``mj_forward``. A redundant
        closure row (a zero row of J_eq) makes lambda non-unique but not tau_a, as long as the
        columns of S^T are independent of the range of J_eq^T (see :func:`forces_determined`).
        """
        m, d = self.m, self.d
        self.set_state(q, dq)
        mujoco.mj_forward(m, d)
        qacc = np.zeros(m.nv)
        qacc[self.mj_idx] = ddq[self.pin_idx]
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        eq = d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        J = d.efc_J.reshape(d.nefc, m.nv)[eq]
        S = np.zeros((len(self.act), m.nv))
        S[np.arange(len(self.act)), self.act] = 1.0
        A = np.hstack([S.T, J.T])
        rhs = M @ qacc + d.qfrc_bias
        x = np.linalg.lstsq(A, rhs, rcond=None)[0]
        return x[:len(self.act)], float(np.abs(A @ x - rhs).max()), A

    def forces(self, res: noc.InverseDynamicsResult) -> tuple[np.ndarray, float]:
        """MuJoCo's actuator forces (N, na) at the states of a noc result, and the residual."""
        out = [self.inverse(res.q[k], res.dq[k], res.ddq[k]) for k in range(len(res.q))]
        return np.array([o[0] for o in out]), max(o[1] for o in out)

    def gap(self) -> float:
        """The largest distance between the two sites of a connect [m], at the current data."""
        return max(float(np.linalg.norm(self.d.site_xpos[a] - self.d.site_xpos[b]))
                   for a, b in self.sites)

    def track(self, motion: Sinusoids, tau_mid: np.ndarray, duration: float
              ) -> tuple[float, float]:
        """Open-loop ``mj_step`` from the motion's exact state under forces held over steps.

        Args:
            motion: the reference motion.
            tau_mid: the force of step k (n, na), e.g. the inverse dynamics at t_k + dt/2.
            duration: the simulated time [s]; n = duration / timestep steps.

        Returns:
            the largest |qa - qa_ref| over steps and joints [rad], and the largest connect gap
            [m].
        """
        m, d = self.m, self.d
        dt = m.opt.timestep
        n = int(round(duration / dt))
        assert tau_mid.shape == (n, len(self.act))
        ref = motion(np.arange(1, n + 1) * dt)[0]
        qa0, dqa0, _ = motion(np.zeros(1))
        s = noc.State.from_actuated(self.chain, qa0[0], dqa0[0],
                                    q_guess=self.chain.q_reference)
        mujoco.mj_resetData(m, d)
        self.set_state(s.q, s.dq)
        err = gap = 0.0
        for k in range(n):
            d.ctrl[:] = tau_mid[k]
            mujoco.mj_step(m, d)
            err = max(err, float(np.abs(d.qpos[self.act] - ref[k]).max()))
            gap = max(gap, self.gap())
        assert abs(d.time - duration) < 1e-9
        return err, gap


def forces_determined(A: np.ndarray, na: int) -> bool:
    """Whether M ddq + bias = A [tau_a; lambda] fixes tau_a: no null vector of A moves it."""
    _, s, vt = np.linalg.svd(A)
    null = vt[np.count_nonzero(s > 1e-10 * s[0]):]
    return bool(np.abs(null[:, :na]).max(initial=0.0) < 1e-12)


def lcaba(chain: noc.ClosedChain, q: np.ndarray, dq: np.ndarray, tau_a: np.ndarray,
          mu: float) -> np.ndarray:
    """Pinocchio's lcaba on the chain's tree and closures: ddq (N, nv) for tau = S^T tau_a.

    ``computeJointMinimalOrdering`` once, a fresh ``ProximalSettings(1e-12, mu, 100)`` per call
    (lcaba changes its settings).
    """
    model = chain.model
    data = model.createData()
    cms, cds = rigid_constraints(chain)
    pin.computeJointMinimalOrdering(model, data, cms)
    out = []
    for qk, dqk, tk in zip(q, dq, tau_a, strict=True):
        tau = np.zeros(model.nv)
        tau[chain.idx_a] = tk
        out.append(pin.lcaba(model, data, qk, dqk, tau, cms, cds,
                             pin.ProximalSettings(1e-12, mu, 100)).copy())
    return np.array(out)


def total_mass(chain: noc.ClosedChain) -> float:
    """The sum of the bodies' masses of the chain's model [kg]."""
    return float(sum(chain.model.inertias[j].mass for j in range(chain.model.njoints)))
