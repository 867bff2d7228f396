"""Computed-torque control of the 3-PSP in its actuated coordinates, and helpers for it.

:class:`ComputedTorque` is the NOC feedforward plus a PD law on the actuated heights a_i:

    v     = dda_ref + kd (da_ref - da) + kp (a_ref - a)
    tau_a = I(a) v + C(a, da) da - tau_g(a)                                   (eq. 33)

with I, C, tau_g the joint-space model (eq. 32) of a *model* chain, evaluated at the measured
state by :func:`noc.joint_space_model`. With a perfect model the closed loop is exactly linear,
e_ddot + kd e_dot + kp e = 0 for e = a_ref - a; with a wrong model (:func:`with_payload`) the
mismatch acts as a disturbance that the PD law keeps bounded.

:class:`InterpolatedMotion` (a sampled trajectory as a motion that a controller can evaluate at
any time within the samples) lives in :mod:`psp3_pin.trajectories.interpolated`; it is
re-exported here.

Units: SI (m, s, N); kp [1/s^2], kd [1/s]. All quantities along z of the base frame {B}.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

import noc

from .errors import InvalidParameter
from .robot import Psp3
from .trajectories import InterpolatedMotion, Motion

__all__ = ["ComputedTorque", "Feedforward", "InterpolatedMotion", "with_payload"]


def with_payload(robot: Psp3, extra_mass: float) -> Psp3:
    """The robot carrying a payload of ``extra_mass`` on its platform.

    The payload is a point mass at the platform centre P (the platform's centre of mass): it
    adds to ``platform_mass`` and leaves the inertia about P unchanged. A negative value models
    a lighter platform, as long as the platform's mass stays > 0. Use it for a deliberately
    wrong model, e.g. ``ComputedTorque(with_payload(robot, 0.2).chain(), motion, 400, 40,
    model_chain=robot.chain())`` (the controller does not know of 0.2 kg on the platform).

    Args:
        robot: the robot.
        extra_mass: the payload [kg].

    Returns:
        a new :class:`Psp3` with ``platform_mass + extra_mass``.

    Raises:
        InvalidParameter: ``extra_mass`` is not a finite number, or the platform's mass would
            not be > 0.
    """
    if not isinstance(robot, Psp3):
        raise InvalidParameter("robot", robot, "expected a Psp3")
    if isinstance(extra_mass, bool) or not isinstance(extra_mass, (int, float, np.integer,
                                                                   np.floating)) \
            or not np.isfinite(extra_mass):
        raise InvalidParameter("payload mass", extra_mass, "expected a finite number [kg]")
    if extra_mass == 0.0:
        return robot
    mass = robot.params.platform_mass + float(extra_mass)
    if mass <= 0.0:
        raise InvalidParameter("payload mass", extra_mass,
                               f"the platform's mass {robot.params.platform_mass:g} kg plus the "
                               "payload must be > 0 kg")
    return Psp3(robot.params.replace(platform_mass=mass))


def _gains(value: object, name: str, n: int) -> np.ndarray:
    try:
        arr = None if isinstance(value, (str, bool)) else np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        arr = None
    if arr is not None and arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr is None or arr.shape != (n,) or not np.all(np.isfinite(arr)) or np.any(arr < 0.0):
        raise InvalidParameter(name, value, f"expected a finite number >= 0 or {n} of them")
    return arr


class ComputedTorque:
    """Computed-torque control: NOC feedforward plus PD in the actuated coordinates.

    A callable ``(t, qa, dqa) -> tau_a`` for :func:`noc.simulate.simulate`.

    Args:
        chain: the closed chain of the robot controlled (gives ``na``).
        trajectory: the reference motion a_ref(t) with exact derivatives.
        kp: position gain(s), a number or one per actuated joint, >= 0 [1/s^2].
        kd: velocity gain(s), a number or one per actuated joint, >= 0 [1/s]. With
            kd = 2 sqrt(kp) each joint's error is critically damped (perfect model).
        model_chain: the chain whose joint-space model the controller uses; default ``chain``
            (a perfect model). Give another one for a wrong model, e.g. from
            :func:`with_payload`; it must have the same actuated joints.
        inverse: optional ``inverse(a, da, dda) -> tau_a`` computing the model's inverse
            dynamics instead of :func:`noc.inverse_dynamics` on ``model_chain``, e.g. the
            compiled ``psp3_pin.fast.FastDynamics(params).inverse`` (the same numbers, faster).

    Raises:
        InvalidParameter: gains that are not finite and >= 0, a trajectory that is not a
            Motion, or a model chain with other actuated joints.
    """

    def __init__(self, chain: noc.ClosedChain, trajectory: Motion, kp: object, kd: object, *,
                 model_chain: noc.ClosedChain | None = None,
                 inverse: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray] | None = None):
        if not isinstance(chain, noc.ClosedChain):
            raise InvalidParameter("chain", chain, "expected a noc.ClosedChain")
        if not isinstance(trajectory, Motion):
            raise InvalidParameter("trajectory", trajectory,
                                   "expected a Motion (evaluable at any time)")
        self.chain = chain
        self.model_chain = chain if model_chain is None else model_chain
        if not isinstance(self.model_chain, noc.ClosedChain) \
                or self.model_chain.actuated != chain.actuated:
            raise InvalidParameter("model_chain", model_chain,
                                   f"expected a noc.ClosedChain actuating {list(chain.actuated)}")
        self.trajectory = trajectory
        self.kp = _gains(kp, "kp", chain.na)
        self.kd = _gains(kd, "kd", chain.na)
        if inverse is not None and not callable(inverse):
            raise InvalidParameter("inverse", inverse, "expected a callable (a, da, dda) -> tau")
        self.inverse = inverse

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """a_ref, da_ref, dda_ref at time t [s], each (na,) [m, m/s, m/s^2]."""
        return self.trajectory.state(t)

    def command(self, t: float, qa: np.ndarray, dqa: np.ndarray) -> np.ndarray:
        """The commanded acceleration v = dda_ref + kd (da_ref - da) + kp (a_ref - a), (na,)."""
        a, da, dda = self.reference(t)
        return dda + self.kd * (da - dqa) + self.kp * (a - qa)

    def __call__(self, t: float, qa: np.ndarray, dqa: np.ndarray) -> np.ndarray:
        """tau_a = I v + C dqa - tau_g on the model chain (eq. 33), (na,) [N].

        Raises:
            ShapeError, NotConverged, SingularConfiguration, WorkspaceError: from the model's
                completion at the measured state, or from the reference at time t.
        """
        v = self.command(t, qa, dqa)
        if self.inverse is not None:
            return self.inverse(qa, dqa, v)
        # I v + C dqa - tau_g is the inverse dynamics at the commanded acceleration v (eq. 33)
        return noc.inverse_dynamics(self.model_chain, qa, dqa, v)

    def __repr__(self) -> str:
        name = getattr(self.trajectory, "name", type(self.trajectory).__name__)
        return (f"ComputedTorque(trajectory={name!r}, kp={self.kp.tolist()}, "
                f"kd={self.kd.tolist()}, perfect_model={self.model_chain is self.chain})")


class Feedforward:
    """Open-loop forces: the inverse dynamics of the reference motion at each time.

    A callable ``(t, qa, dqa) -> tau_a`` for :func:`noc.simulate.simulate` that ignores the
    state: tau_a(t) = inverse dynamics (eq. 27, 30) of (a_ref, da_ref, dda_ref)(t) on
    ``model_chain``. Started exactly on the reference, a simulation of the same chain
    reproduces the reference up to the integration error; any model error or initial error
    makes it drift (nothing corrects it).

    Args:
        model_chain: the chain whose inverse dynamics gives the forces.
        trajectory: the reference motion.
        inverse: optional ``inverse(a, da, dda) -> tau_a`` replacing
            :func:`noc.inverse_dynamics` on ``model_chain`` (see :class:`ComputedTorque`).

    Raises:
        InvalidParameter: not a chain, or a trajectory that is not a Motion.
    """

    def __init__(self, model_chain: noc.ClosedChain, trajectory: Motion, *,
                 inverse: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray] | None = None):
        if inverse is not None and not callable(inverse):
            raise InvalidParameter("inverse", inverse, "expected a callable (a, da, dda) -> tau")
        self.inverse = inverse
        if not isinstance(model_chain, noc.ClosedChain):
            raise InvalidParameter("model_chain", model_chain, "expected a noc.ClosedChain")
        if not isinstance(trajectory, Motion):
            raise InvalidParameter("trajectory", trajectory,
                                   "expected a Motion (evaluable at any time)")
        self.model_chain, self.trajectory = model_chain, trajectory

    def __call__(self, t: float, qa: np.ndarray, dqa: np.ndarray) -> np.ndarray:
        """tau_a of the reference at time t [s], (na,) [N]; qa and dqa are not used."""
        a, da, dda = self.trajectory.state(t)
        if self.inverse is not None:
            return self.inverse(a, da, dda)
        return noc.inverse_dynamics(self.model_chain, a, da, dda)
