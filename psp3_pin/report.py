"""An inverse-dynamics run over a trajectory, with independent checks and verdicts.

:func:`run_inverse_dynamics` computes the actuator forces of a trajectory and checks them by
independent routes, so that every number a user sees comes with its evidence. By default the
forces come from the compiled 3-PSP dynamics (:class:`psp3_pin.fast.FastDynamics`, exact, about
0.3-2 us a sample); ``method="rnea"`` or ``"noc"`` computes every sample with the generic
:func:`noc.inverse_dynamics` instead (100-800 us a sample). The checks, each with a threshold
and a verdict (:class:`Check`):

- ``constraint_dynamics``: Pinocchio's ``constraintDynamics``, driven by the reported forces,
  reproduces the prescribed accelerations and the closure forces (largest relative error over
  the checked samples; see :func:`noc.check_constraint_dynamics` with ``tau_a``);
- ``cut_agreement``: the generic NOC layer on the other cut gives the same forces;
- ``noc_form``: the generic NOC layer in the paper's literal form T^T (M t_dot + Omega M t -
  w_g) (eq. 30) gives the same forces (or the L^T rnea form when the run used ``"noc"``);
- ``power_rate``: at up to ``energy_points`` evenly spaced samples, the actuators' power
  sum_i F_i da_i equals the rate of change of the energy dE/dt, computed in closed form from
  the accelerations (:func:`psp3_pin.energy.energy_rate`): an exact identity, judged against
  :data:`ROUTE_THRESHOLD` relative to the size of the energy-rate terms;
- ``power_balance``: the actuators' cumulative work (Simpson's rule over every sample) equals
  the change of kinetic plus potential energy, compared at up to ``energy_points`` evenly
  spaced samples (not only at the end: over whole periods of a periodic motion both the total
  work and the energy change vanish). The energy comes from the closed-form kinematics
  (:mod:`psp3_pin.energy`), not from the NOC.

The first three use at most ``max_checked`` evenly spaced samples and the threshold
:data:`ROUTE_THRESHOLD` (a wrong term shows far above it; the routes agree to about 1e-13).
The power balance is limited by the quadrature, whose error depends on the sampling: its
threshold is :data:`POWER_SAFETY` times a Richardson estimate of that error (Simpson's rule on
every sample against every other sample, whose difference is 15 times the error of the finer
one for a smooth motion), and at least :data:`ROUTE_THRESHOLD`. With fewer than
:data:`MIN_POWER_SAMPLES` samples there is no estimate, and above
:data:`MAX_POWER_THRESHOLD` the sampling is too coarse to judge: the check is then not run
(its verdict is ``n/a``, with the reason).

The run also marks the samples where a force or a speed exceeds the actuator limits of the
robot's parameters (``actuator_effort`` [N], ``actuator_velocity`` [m/s]).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import cumulative_simpson

import noc

from .actuators import BallScrew, SizingReport, sizing
from .checks import ROUTE_THRESHOLD, Check, Checks
from .energy import chunk_pose, energy_rate
from .energy import energy as closed_form_energy
from .errors import InvalidParameter
from .fast import FastDynamics
from .robot import Psp3
from .trajectories import Trajectory

__all__ = ["MAX_POWER_THRESHOLD", "METHODS", "MIN_POWER_SAMPLES", "POWER_SAFETY",
           "ROUTE_THRESHOLD", "Check", "Checks", "InverseDynamicsRun", "planned_work",
           "run_inverse_dynamics"]

Progress = Callable[[int], None]

#: How the forces of a run are computed: ``compiled`` (:class:`~psp3_pin.fast.FastDynamics`),
#: ``rnea`` (the generic NOC layer, L^T rnea) or ``noc`` (the generic layer, the paper's
#: eq. 30). ``fast`` is an older name of ``rnea``.
METHODS = ("compiled", "rnea", "noc")
#: Factor between the estimated quadrature error and the threshold of the power balance.
POWER_SAFETY = 10.0
#: The fewest samples for which the power balance can be judged.
MIN_POWER_SAMPLES = 5
#: The largest power-balance threshold that still judges anything: a coarser sampling is
#: reported as "not judged" rather than passed.
MAX_POWER_THRESHOLD = 1e-4
#: Samples per chunk of the compiled forces and of the kinematics.
CHUNK = 10_000


@dataclass(frozen=True)
class InverseDynamicsRun:
    """Forces over a trajectory with the pose, motor torques, sizing figures and checks.

    Attributes:
        trajectory: the input motion.
        cut: the cut of the generic checks (the compiled forces are the same on every cut).
        method: how the forces were computed (:data:`METHODS`).
        tau: slider forces along +z, (N, 3) [N].
        parasitic: (x, y, lambda) of the platform, (N, 3) [m, m, rad].
        position: P in {B}, (N, 3) [m].
        angles: (theta, phi, lambda), (N, 3) [rad].
        energy_index: the samples at which the energy was evaluated, (M,).
        energy: kinetic plus potential energy at those samples, (M,) [J].
        screw: the ball screw used for motor torques, or None.
        motor_torque: (N, 3) [N m] or None.
        sizing: peak and RMS figures per leg.
        checks: the independent checks.
        over_force: per sample, whether some ``|force|`` exceeds ``actuator_effort``, (N,).
        over_speed: per sample, whether some ``|speed|`` exceeds ``actuator_velocity``, (N,).
        force_limit: the robot's ``actuator_effort`` [N].
        speed_limit: the robot's ``actuator_velocity`` [m/s].
    """

    trajectory: Trajectory
    cut: str
    method: str
    tau: np.ndarray
    parasitic: np.ndarray
    position: np.ndarray
    angles: np.ndarray
    energy_index: np.ndarray
    energy: np.ndarray
    screw: BallScrew | None
    motor_torque: np.ndarray | None
    sizing: SizingReport
    checks: Checks
    over_force: np.ndarray
    over_speed: np.ndarray
    force_limit: float
    speed_limit: float

    def columns(self) -> dict[str, np.ndarray]:
        """The CSV columns, each (N,).

        t [s], a1..3 [m], da1..3 [m/s], dda1..3 [m/s^2], tau1..3 (slider forces [N]),
        motor_torque1..3 [N m] with a screw, over_force and over_speed (1 where a leg exceeds
        the actuator's force or speed limit, else 0).
        """
        cols = self.trajectory.as_columns()
        for i in range(3):
            cols[f"tau{i + 1}"] = self.tau[:, i]
        if self.motor_torque is not None:
            for i in range(3):
                cols[f"motor_torque{i + 1}"] = self.motor_torque[:, i]
        cols["over_force"] = self.over_force.astype(float)
        cols["over_speed"] = self.over_speed.astype(float)
        return cols

    def limit_warning(self) -> str | None:
        """One line on the samples past the actuator limits, or ``None`` if there are none."""
        n_force, n_speed = int(self.over_force.sum()), int(self.over_speed.sum())
        if not (n_force or n_speed):
            return None
        t, n = self.trajectory.t, len(self.trajectory.t)
        parts = []
        if n_force:
            peak = np.abs(self.tau).max(axis=1)
            k = int(np.argmax(peak))
            parts.append(f"force on {n_force} of {n} samples (peak {peak[k]:.4g} N at t = "
                         f"{t[k]:.4g} s; limit {self.force_limit:g} N)")
        if n_speed:
            peak = np.abs(self.trajectory.da).max(axis=1)
            k = int(np.argmax(peak))
            parts.append(f"speed on {n_speed} of {n} samples (peak {peak[k]:.4g} m/s at t = "
                         f"{t[k]:.4g} s; limit {self.speed_limit:g} m/s)")
        return ("the motion exceeds the actuator limits: " + "; ".join(parts)
                + " (marked in the over_force and over_speed columns)")


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a - b).max() / max(float(np.abs(b).max()), 1.0))


def _method(method: str) -> str:
    if method == "fast":  # the older name of the generic L^T rnea route
        return "rnea"
    if method not in METHODS:
        raise InvalidParameter("method", method, "expected one of " + ", ".join(METHODS))
    return method


def evenly_spaced(n: int, count: int) -> np.ndarray:
    """``min(count, n)`` sample indices spread evenly over ``range(n)``, first and last included."""
    return np.unique(np.linspace(0, n - 1, min(count, n)).round().astype(int))


def _energy_index(n: int, points: int) -> np.ndarray:
    """Evenly spaced even sample indices (so the coarse Simpson grid has them), 0 included."""
    half = np.unique(np.linspace(0, (n - 1) // 2, min(points, (n - 1) // 2 + 1)).round())
    return (2 * half).astype(int)


def planned_work(n: int, *, method: str = "compiled", check: bool = True,
                 max_checked: int = 101, energy_points: int = 2001) -> int:
    """The total that the ``progress`` calls of :func:`run_inverse_dynamics` add up to."""
    m = min(max_checked, n)
    total = 2 * n  # the forces and the pose
    if check:
        total += len(_energy_index(n, energy_points)) + len(evenly_spaced(n, energy_points)) + 3 * m
    del method  # the same units for every method
    return total


def _forces(robot: Psp3, chain: noc.ClosedChain, traj: Trajectory, method: str,
            progress: Progress | None) -> np.ndarray:
    n = len(traj.t)
    tau = np.empty((n, 3))
    fast = FastDynamics(robot.params) if method == "compiled" else None
    chunk = CHUNK if fast is not None else 200
    for start in range(0, n, chunk):
        sl = slice(start, min(start + chunk, n))
        try:
            if fast is not None:
                tau[sl] = fast.inverse(traj.a[sl], traj.da[sl], traj.dda[sl])
            else:
                tau[sl] = noc.inverse_dynamics(chain, traj.a[sl], traj.da[sl], traj.dda[sl],
                                               method="fast" if method == "rnea" else "noc")
        except (noc.ShapeError, noc.SingularConfiguration) as exc:
            row = getattr(exc, "row", None)
            if row is not None and start:
                raise type(exc)(exc.name, exc.expected, exc.got, row + start) from None
            raise
        if progress is not None:
            progress(sl.stop - sl.start)
    return tau


def _power_balance(robot: Psp3, traj: Trajectory, tau: np.ndarray, points: int,
                   progress: Progress | None) -> tuple[float, float, str, np.ndarray, np.ndarray]:
    """(residual, threshold, note, energy index, energy) of the work-energy check."""
    n = len(traj.t)
    if n < MIN_POWER_SAMPLES:
        return (float("nan"), float("nan"), f"needs at least {MIN_POWER_SAMPLES} samples",
                np.zeros(0, dtype=int), np.zeros(0))
    idx = _energy_index(n, points)
    kin, pot = closed_form_energy(robot.params, traj.a[idx], traj.da[idx])
    if progress is not None:
        progress(len(idx))
    e = kin + pot
    power = np.einsum("ij,ij->i", tau, traj.da)
    work = cumulative_simpson(power, x=traj.t, initial=0.0)
    coarse = cumulative_simpson(power[::2], x=traj.t[::2], initial=0.0)
    # the work scale, plus a floor at 1e-6 of the energy so that a robot held still (no work
    # at all) reports the round-off of its energies, not 0 / 0
    scale = (float(np.abs(power).max()) * float(traj.t[-1] - traj.t[0])
             + float(np.abs(e - e[0]).max()) + 1e-6 * float(np.abs(e).max()) + 1e-300)
    residual = float(np.abs(work[idx] - (e - e[0])).max()) / scale
    estimate = float(np.abs(work[::2] - coarse).max()) / 15.0 / scale
    threshold = max(POWER_SAFETY * estimate, ROUTE_THRESHOLD)
    if threshold > MAX_POWER_THRESHOLD:
        return (float("nan"), threshold, f"the sampling ({n} samples) is too coarse to judge "
                f"it (quadrature error about {estimate:.1e}): use more samples", idx, e)
    return residual, threshold, f"threshold from the sampling ({n} samples)", idx, e


def _power_rate(robot: Psp3, traj: Trajectory, tau: np.ndarray, idx: np.ndarray,
                progress: Progress | None) -> float:
    """Largest |sum F da - dE/dt| over the samples ``idx``, relative to the terms' size."""
    rate, scale = energy_rate(robot.params, traj.a[idx], traj.da[idx], traj.dda[idx])
    power = np.einsum("ij,ij->i", tau[idx], traj.da[idx])
    size = np.abs(tau[idx] * traj.da[idx]).sum(axis=1) + scale
    if progress is not None:
        progress(len(idx))
    return float(np.abs(power - rate).max() / max(float(size.max()), 1e-300))


def run_inverse_dynamics(robot: Psp3, trajectory: Trajectory, *, cut: str = "spherical",
                         method: str = "compiled", screw: BallScrew | None = None,
                         check: bool = True, max_checked: int = 101, energy_points: int = 2001,
                         progress: Progress | None = None) -> InverseDynamicsRun:
    """Inverse dynamics of a trajectory with its checks.

    Args:
        robot: the robot.
        trajectory: the motion (positions, velocities, accelerations of a) over time.
        cut: ``"spherical"``, ``"platform"`` or ``"floating"``: the chain of the generic route
            (the agreement check compares with the platform cut for the spherical cut, else
            with the spherical cut).
        method: ``"compiled"`` (default), ``"rnea"`` or ``"noc"`` (:data:`METHODS`).
        screw: optional ball screw for motor torques.
        check: run the independent checks (see the module notes).
        max_checked: samples used by the constraintDynamics, other-cut and literal-form checks.
        energy_points: samples at which the power balance compares work and energy.
        progress: optional callback receiving the number of work units done after each
            chunk; they add up to :func:`planned_work`.

    Raises:
        WorkspaceError: the trajectory leaves the workspace (names the sample).
        SingularConfiguration, ShapeError: as :func:`noc.inverse_dynamics`.
        InvalidParameter: an unknown ``method``.
    """
    method = _method(method)
    traj = trajectory
    chain = robot.chain(cut)
    n = len(traj.t)
    position, angles, parasitic = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
    for start in range(0, n, CHUNK):  # the pose; raises WorkspaceError naming the sample
        sl = slice(start, min(start + CHUNK, n))
        pose = chunk_pose(robot.params, traj.a, sl)
        position[sl], angles[sl], parasitic[sl] = pose.position, pose.angles, pose.parasitic
        if progress is not None:
            progress(sl.stop - sl.start)
    tau = _forces(robot, chain, traj, method, progress)
    checks = Checks.skipped("--no-check" if not check else "not run")
    idx, energy = np.zeros(0, dtype=int), np.zeros(0)
    if check:
        pick = evenly_spaced(n, max_checked)
        a, da, dda = traj.a[pick], traj.da[pick], traj.dda[pick]
        cd = noc.check_constraint_dynamics(chain, a, da, dda, tau_a=tau[pick])
        if progress is not None:
            progress(len(pick))
        other = "platform" if cut == "spherical" else "spherical"
        tau_other = noc.inverse_dynamics(robot.chain(other), a, da, dda)
        if progress is not None:
            progress(len(pick))
        tau_form = noc.inverse_dynamics(chain, a, da, dda,
                                        method="fast" if method == "noc" else "noc")
        if progress is not None:
            progress(len(pick))
        balance, threshold, note, idx, energy = _power_balance(robot, traj, tau, energy_points,
                                                               progress)
        checks = Checks(float(max(cd.acceleration_error.max(), cd.force_error.max())),
                        _rel(tau_other, tau[pick]), _rel(tau_form, tau[pick]), balance,
                        len(pick), threshold, note,
                        _power_rate(robot, traj, tau, evenly_spaced(n, energy_points), progress),
                        len(evenly_spaced(n, energy_points)))
    torque = None if screw is None else screw.motor_torque(tau, traj.dda)
    report = sizing(traj.t, tau, traj.da, traj.dda, screw=screw)
    par = robot.params
    over_force = np.abs(tau).max(axis=1) > par.actuator_effort
    over_speed = np.abs(traj.da).max(axis=1) > par.actuator_velocity
    return InverseDynamicsRun(traj, cut, method, tau, parasitic, position, angles, idx, energy,
                              screw, torque, report, checks, over_force, over_speed,
                              par.actuator_effort, par.actuator_velocity)
