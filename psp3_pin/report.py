"""An inverse-dynamics run over a trajectory, with its independent checks.

:func:`run_inverse_dynamics` computes the actuator forces of a trajectory on one cut and
checks them by independent routes, so that every number a user sees comes with its evidence:

- ``constraint_dynamics``: the forces applied through Pinocchio's ``constraintDynamics``
  reproduce the prescribed accelerations (largest relative error over checked samples);
- ``cut_agreement``: the other cut gives the same forces (largest relative difference);
- ``noc_form``: the paper's literal form T^T (M t_dot + Omega M t - w_g) gives the same forces;
- ``power_balance``: the actuators' cumulative work (Simpson's rule) equals the change of
  kinetic plus potential energy since the start, at every sample (largest difference relative
  to the largest power times the duration). Its precision is that of the quadrature: about
  1e-13 with the demo's 1 ms sampling, coarser for coarse samplings. It is evaluated at every
  sample, not only at the end, because over whole periods of a periodic motion both the total
  work and the energy change vanish.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import cumulative_simpson

import noc

from .actuators import BallScrew, SizingReport, sizing
from .robot import Psp3
from .trajectories import Trajectory

__all__ = ["Checks", "InverseDynamicsRun", "run_inverse_dynamics"]

Progress = Callable[[int], None]


@dataclass(frozen=True)
class Checks:
    """Residuals of the independent checks (dimensionless, relative); NaN if not run."""

    constraint_dynamics: float
    cut_agreement: float
    noc_form: float
    power_balance: float
    checked_samples: int

    def worst(self) -> float:
        """The largest residual of the checks that ran."""
        vals = [v for v in (self.constraint_dynamics, self.cut_agreement, self.noc_form,
                            self.power_balance) if np.isfinite(v)]
        return max(vals) if vals else float("nan")

    def rows(self) -> list[tuple[str, float]]:
        """(description, residual) rows for a table."""
        return [("constraintDynamics reproduces the motion", self.constraint_dynamics),
                ("other cut gives the same forces", self.cut_agreement),
                ("literal NOC form (eq. 30) = fast form", self.noc_form),
                ("work = change of energy", self.power_balance)]


@dataclass(frozen=True)
class InverseDynamicsRun:
    """Forces over a trajectory with the pose, motor torques, sizing figures and checks.

    Attributes:
        trajectory: the input motion.
        cut: the cut used.
        tau: slider forces along +z, (N, 3) [N].
        parasitic: (x, y, lambda) of the platform, (N, 3) [m, m, rad].
        position: P in {B}, (N, 3) [m].
        angles: (theta, phi, lambda), (N, 3) [rad].
        energy: kinetic plus potential energy, (N,) [J].
        screw: the ball screw used for motor torques, or None.
        motor_torque: (N, 3) [N m] or None.
        sizing: peak and RMS figures per leg.
        checks: the independent checks.
    """

    trajectory: Trajectory
    cut: str
    tau: np.ndarray
    parasitic: np.ndarray
    position: np.ndarray
    angles: np.ndarray
    energy: np.ndarray
    screw: BallScrew | None
    motor_torque: np.ndarray | None
    sizing: SizingReport
    checks: Checks

    def columns(self) -> dict[str, np.ndarray]:
        """CSV columns: t, a1..3, da1..3, dda1..3, tau1..3 [N], motor_torque1..3 [N m]."""
        cols = self.trajectory.as_columns()
        for i in range(3):
            cols[f"tau{i + 1}"] = self.tau[:, i]
        if self.motor_torque is not None:
            for i in range(3):
                cols[f"motor_torque{i + 1}"] = self.motor_torque[:, i]
        return cols


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a - b).max() / max(float(np.abs(b).max()), 1.0))


def run_inverse_dynamics(robot: Psp3, trajectory: Trajectory, *, cut: str = "spherical",
                         method: noc.dynamics.Method = "fast", screw: BallScrew | None = None,
                         check: bool = True, max_checked: int = 101,
                         progress: Progress | None = None) -> InverseDynamicsRun:
    """Inverse dynamics of a trajectory with its checks.

    Args:
        robot: the robot.
        trajectory: the motion (positions, velocities, accelerations of a) over time.
        cut: ``"spherical"``, ``"platform"`` or ``"floating"`` (the agreement check compares
            with the platform cut for the spherical cut, else with the spherical cut).
        method: ``"fast"`` or ``"noc"`` for the forces reported.
        screw: optional ball screw for motor torques.
        check: run the independent checks (the constraintDynamics and literal-form checks use
            at most ``max_checked`` evenly spaced samples; the other checks use all).
        progress: optional callback receiving the number of samples done after each chunk.

    Raises:
        WorkspaceError: the trajectory leaves the workspace (names the sample).
        SingularConfiguration, ShapeError: as :func:`noc.inverse_dynamics`.
    """
    traj = trajectory
    pose = robot.direct_kinematics(traj.a)  # raises WorkspaceError naming the sample
    chain = robot.chain(cut)
    n = len(traj.t)
    tau = np.empty((n, 3))
    energy = np.empty(n)
    chunk = 200
    for start in range(0, n, chunk):
        sl = slice(start, min(start + chunk, n))
        res = noc.inverse_dynamics_result(chain, traj.a[sl], traj.da[sl], traj.dda[sl],
                                          method=method)
        tau[sl] = res.tau_a
        energy[sl] = [sum(noc.energy(chain, q, dq)) for q, dq in zip(res.q, res.dq,
                                                                     strict=True)]
        if progress is not None:
            progress(sl.stop - sl.start)
    checks = Checks(float("nan"), float("nan"), float("nan"), float("nan"), 0)
    if check:
        pick = np.unique(np.linspace(0, n - 1, min(max_checked, n)).round().astype(int))
        cd = noc.check_constraint_dynamics(chain, traj.a[pick], traj.da[pick], traj.dda[pick])
        other = "platform" if cut == "spherical" else "spherical"
        tau_other = noc.inverse_dynamics(robot.chain(other), traj.a, traj.da, traj.dda)
        other_method = "noc" if method == "fast" else "fast"
        tau_form = noc.inverse_dynamics(chain, traj.a[pick], traj.da[pick], traj.dda[pick],
                                        method=other_method)
        power = np.einsum("ij,ij->i", tau, traj.da)
        # the work scale, plus a floor at 1e-6 of the energy so that a robot held still (no
        # work at all) reports the round-off of its energies, not 0 / 0
        scale = (float(np.abs(power).max()) * float(traj.t[-1] - traj.t[0])
                 + float(np.abs(energy - energy[0]).max()) + 1e-6 * float(np.abs(energy).max())
                 + 1e-300)
        if n >= 3:
            work = cumulative_simpson(power, x=traj.t, initial=0.0)
            balance = float(np.abs(work - (energy - energy[0])).max()) / scale
        else:
            balance = float("nan")
        checks = Checks(float(max(cd.acceleration_error.max(), cd.force_error.max())),
                        _rel(tau_other, tau), _rel(tau_form, tau[pick]), balance, len(pick))
    torque = None if screw is None else screw.motor_torque(tau, traj.dda)
    report = sizing(traj.t, tau, traj.da, traj.dda, screw=screw)
    return InverseDynamicsRun(traj, cut, tau, pose.parasitic, pose.position, pose.angles, energy,
                              screw, torque, report, checks)
