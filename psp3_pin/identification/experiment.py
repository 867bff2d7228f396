"""A simulated identification experiment: a "true" 3-PSP unlike the nominal one, measured.

The loop closed without hardware (notebook 06 and its test): :func:`true_robot` is the
nominal robot with an off-centre payload on the platform, every mass 10 % heavier and viscous
and Coulomb friction on the rails; :func:`measure` drives it along a motion by computed torque
(:class:`psp3_pin.control.ComputedTorque`, whose model is the nominal robot: it does not know
the truth) in :func:`noc.simulate`, and returns what sensors would record: the positions
quantised by an encoder and the forces with Gaussian noise, with the simulation's own
velocities and accelerations (eq. 33 at the output states, exact for the forces applied) beside
them for the noise-free check.

The rails' Coulomb friction fc sign(v) makes the equations of motion discontinuous, and
``noc.simulate`` with ``friction=`` (sign) crawled through the velocity reversals of the
closed loop: 2 s of it did not finish within 60 s (DOP853 at rtol 1e-9; DOP853, RK45 and LSODA
at rtol 1e-6), against 0.9 s without the Coulomb term. The plant therefore has
fc tanh(v / :data:`COULOMB_WIDTH`) (applied in the forces' callback; the viscous part is
``friction=``), which equals fc sign(v) to rounding for
|v| > 50 widths = 5 mm/s; :func:`exact_samples` marks those samples, where the model of the
identification (sign) is exact.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

import noc

from ..control import ComputedTorque
from ..fast import FastDynamics
from ..robot import Psp3
from ..trajectories import Motion
from .explain import roles

__all__ = ["COULOMB_WIDTH", "Measured", "TrueRobot", "away_from_reversals", "exact_samples",
           "measure", "true_robot"]

#: The velocity scale of the simulated Coulomb friction fc tanh(v / width) [m/s] (see
#: :func:`measure`); beyond 50 widths it equals fc sign(v) to rounding.
COULOMB_WIDTH = 1e-4


@dataclass(frozen=True, eq=False)
class TrueRobot:
    """The robot the data come from.

    Attributes:
        chain: the chain with the true inertias (:func:`noc.with_parameters`).
        theta: its standard parameters, (p,) [kg, kg m, kg m^2].
        friction: the rails' friction.
        nominal: the nominal chain of the same cut.
        robot: the nominal robot.
    """

    chain: noc.ClosedChain
    theta: np.ndarray
    friction: noc.Friction
    nominal: noc.ClosedChain
    robot: Psp3

    def theta_with_friction(self) -> np.ndarray:
        """The standard parameters with the friction entries, (p + 6,)."""
        return noc.parameters(self.chain, friction=self.friction)


def true_robot(robot: Psp3 | None = None, cut: str = "floating", *, payload: float = 0.2,
               offset: tuple[float, float, float] = (0.04, -0.03, 0.02), scale: float = 1.1,
               viscous: float = 3.0, coulomb: float = 0.8) -> TrueRobot:
    """The nominal robot made "true": heavier, with an off-centre payload and rail friction.

    Args:
        robot: the nominal robot (default the seed robot).
        cut: the chain's cut.
        payload: a point mass on the platform [kg] ...
        offset: ... at this point of the platform frame {T} [m].
        scale: every body's mass, first moment and inertia times this factor.
        viscous, coulomb: the friction of each rail a1..a3 [N s/m], [N].
    """
    robot = Psp3() if robot is None else robot
    nominal = robot.chain(cut)
    names = noc.parameter_names(nominal)
    theta = scale * noc.parameters(nominal)
    k = names.index(f"{roles(cut)['platform']}.m")
    theta[k:k + 10] += pin.Inertia(payload, np.array(offset), np.zeros((3, 3))
                                   ).toDynamicParameters()
    friction = noc.Friction(viscous={f"a{i}": viscous for i in (1, 2, 3)},
                            coulomb={f"a{i}": coulomb for i in (1, 2, 3)})
    return TrueRobot(noc.with_parameters(nominal, theta), theta, friction, nominal, robot)


@dataclass(frozen=True, eq=False)
class Measured:
    """What the sensors record, and the simulation's exact values beside it.

    Attributes:
        t: times, (N,) [s].
        a: measured positions (quantised), (N, 3) [m].
        tau: measured forces (with noise), (N, 3) [N].
        a_true, da_true, dda_true: the simulated motion, (N, 3) [m, m/s, m/s^2].
        tau_true: the forces applied, (N, 3) [N].
        run: the simulation.
    """

    t: np.ndarray
    a: np.ndarray
    tau: np.ndarray
    a_true: np.ndarray
    da_true: np.ndarray
    dda_true: np.ndarray
    tau_true: np.ndarray
    run: noc.SimulationResult

    def columns(self) -> dict[str, np.ndarray]:
        """The measured data as the CSV columns of ``psp3 identify``: t, a1..3, tau1..3."""
        cols = {"t": self.t}
        cols.update({f"a{i + 1}": self.a[:, i] for i in range(3)})
        cols.update({f"tau{i + 1}": self.tau[:, i] for i in range(3)})
        return cols


def measure(truth: TrueRobot, motion: Motion, duration: float, rate: float, *,
            quantum: float = 1e-6, force_noise: float = 0.1, seed: int = 0,
            kp: float = 400.0, kd: float = 40.0, rtol: float = 1e-9) -> Measured:
    """Drive the true robot along ``motion`` by computed torque and record it.

    Args:
        truth: the robot (:func:`true_robot`).
        motion: the reference (e.g. an optimised excitation); the simulation starts on it.
        duration: the length of the record [s].
        rate: the sampling rate [Hz].
        quantum: the encoder step [m] (positions rounded to it; 0 for none).
        force_noise: the standard deviation of the Gaussian force noise [N] (0 for none).
        seed: the noise's seed.
        kp, kd: the controller's gains [1/s^2], [1/s].
        rtol: the integrator's relative tolerance.
    """
    controller = ComputedTorque(truth.chain, motion, kp, kd, model_chain=truth.nominal,
                                inverse=FastDynamics(truth.robot.params).inverse)
    fc = np.array([truth.friction.coulomb.get(f"a{i}", 0.0) for i in (1, 2, 3)])
    viscous = noc.Friction(viscous=dict(truth.friction.viscous))

    def coulomb(dqa: np.ndarray) -> np.ndarray:
        return fc * np.tanh(dqa / COULOMB_WIDTH)

    def plant(t: float, qa: np.ndarray, dqa: np.ndarray) -> np.ndarray:
        return controller(t, qa, dqa) - coulomb(dqa)

    t = np.linspace(0.0, duration, int(round(duration * rate)) + 1)
    a0, da0, _ = motion.state(0.0)
    run = noc.simulate(truth.chain, a0, da0, (0.0, duration), plant, t_eval=t,
                       friction=viscous, rtol=rtol, atol=1e-12)
    applied = run.tau_a + coulomb(run.dqa)  # the motor forces, what the sensors measure
    rng = np.random.default_rng(seed)
    a = run.qa if quantum == 0 else np.round(run.qa / quantum) * quantum
    tau = applied + (rng.normal(0.0, force_noise, applied.shape) if force_noise else 0.0)
    return Measured(run.t, a, tau, run.qa, run.dqa, run.ddqa, applied, run)



def exact_samples(measured: Measured, width: float = 50 * COULOMB_WIDTH) -> np.ndarray:
    """The samples at which every rail moves faster than ``width`` [m/s], (N,) bool."""
    return np.all(np.abs(measured.da_true) > width, axis=1)


def away_from_reversals(t: np.ndarray, a: np.ndarray, window: float = 0.03) -> np.ndarray:
    """The samples farther than ``window`` [s] from every velocity reversal of a rail, (N,) bool.

    Coulomb friction makes the acceleration jump (by 2 fc / m) where a rail reverses, and a
    smoothing spline of the positions cannot follow a jump: its accelerations are biased
    around each reversal (0.2-0.4 m/s^2 RMS within 30 ms of one in the test of notebook 06,
    0.02-0.03 m/s^2 elsewhere). The reversals are found from the measured positions alone
    (the sign changes of a GCV smoothing spline's velocity,
    ``scipy.interpolate.make_smoothing_spline``).

    Args:
        t: times, (N,) [s].
        a: measured positions, (N, 3) [m].
        window: the half-width left out around each reversal [s].
    """
    from scipy.interpolate import make_smoothing_spline

    keep = np.ones(len(t), dtype=bool)
    for j in range(a.shape[1]):
        v = make_smoothing_spline(t, a[:, j]).derivative(1)(t)
        for k in np.flatnonzero(np.diff(np.sign(v)) != 0):
            keep &= np.abs(t - t[k]) >= window
    return keep
