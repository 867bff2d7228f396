"""The numbers of one design on one trajectory: one row of a sweep's table.

For the robot of a design (:class:`~psp3_pin.model.params.Psp3Params`) and a trajectory of the
actuated joints sampled at times t (N samples):

- ``peak_force_i`` = max_t |F_i| and ``rms_force_i`` = sqrt(int F_i^2 dt / T) (trapezoidal
  rule, as :func:`psp3_pin.actuators.sizing`), with F the slider forces along +z [N] of the
  compiled exact dynamics (:class:`psp3_pin.fast.FastDynamics`);
- ``peak_power`` = max over t and legs of |F_i da_i| [W], the largest motor's peak
  mechanical power;
- ``peak_motor_torque`` = max over t and legs of |tau_m,i| [N m] with the ball screw
  (:meth:`psp3_pin.actuators.BallScrew.motor_torque`, forces and accelerations), NaN without
  one;
- ``worst_condition``: the largest condition number along the motion of the velocity map da ->
  (dz, r dtheta, r dphi) (r the mean rail radius; the map of :mod:`psp3_pin.workspace`, the
  closed-form rates of :func:`psp3_pin.kinematics.rates_from_actuated` at unit velocities);
- ``max_parasitic_x``, ``max_parasitic_y`` [m], ``max_parasitic_lambda`` [rad]: the largest
  |x|, |y| and |lambda| of the platform (:attr:`psp3_pin.kinematics.Pose.parasitic`);
- ``workspace_coverage``: the reachable fraction of a coarse (z, theta, phi) grid
  (:func:`psp3_pin.workspace.task_space_map`), a property of the design alone (NaN when off).

A design that cannot be evaluated gives a row with every metric NaN and a ``status`` saying
why: ``invalid parameters: ...``, ``unreachable pose: ...``, ``singular: ...`` or
``failed: ...``; otherwise the status is ``ok``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from noc.errors import NocError

from .. import kinematics as kin
from ..actuators import BallScrew
from ..errors import InvalidParameter, SingularConfiguration, WorkspaceError
from ..fast import FastDynamics
from ..model import Psp3Params
from ..trajectories import Trajectory, named
from ..workspace import task_space_map, velocity_map_conditions

__all__ = ["KINEMATIC_FIELDS", "METRICS", "MetricOptions", "design_rows", "kinematic_metrics",
           "metrics", "status_of"]

#: The metric columns of a row, in order (every one a float; NaN when not computed).
METRICS = (*(f"peak_force_{i}" for i in (1, 2, 3)), *(f"rms_force_{i}" for i in (1, 2, 3)),
           "peak_power", "peak_motor_torque", "worst_condition", "max_parasitic_x",
           "max_parasitic_y", "max_parasitic_lambda", "workspace_coverage")

#: The parameters the kinematics, the named trajectories and the coverage depend on (not the
#: masses, inertia, gravity or actuator limits).
KINEMATIC_FIELDS = ("rail_radii", "rail_angles", "arm_angles", "home_a", "a_limits",
                    "angle_limit", "b_limits")

#: The longest status text kept in the table.
MAX_STATUS = 240


@dataclass(frozen=True)
class MetricOptions:
    """How the metrics are computed.

    Attributes:
        samples: time samples of a named trajectory (a sampled one is used as it is).
        screw: the ball screw for ``peak_motor_torque`` (``None``: NaN).
        coverage_resolution: points per axis of the coverage grid; 0: no coverage (NaN).
        coverage_tilt: tilt range of that grid, [-tilt, tilt] for theta and phi [rad].
    """

    samples: int = 201
    screw: BallScrew | None = None
    coverage_resolution: int = 5
    coverage_tilt: float = math.radians(30.0)


def status_of(exc: Exception) -> str:
    """The status text of a design that failed with ``exc``."""
    if isinstance(exc, InvalidParameter):
        kind = "invalid parameters"
    elif isinstance(exc, WorkspaceError):
        kind = "unreachable pose"
    elif isinstance(exc, SingularConfiguration):
        kind = "singular"
    else:
        kind = "failed"
    text = f"{kind}: {exc}"
    return text if len(text) <= MAX_STATUS else text[:MAX_STATUS - 5] + "[...]"


def worst_condition(params: Psp3Params, pose: kin.Pose) -> float:
    """The largest condition number of the velocity map over a batch of poses (N,).

    The map of :mod:`psp3_pin.workspace` (its batched closed form), so that a sweep and a
    workspace map agree; tested against :func:`psp3_pin.kinematics.rates_from_actuated`.

    Raises:
        SingularConfiguration: the rate system is singular at a pose.
    """
    cond = velocity_map_conditions(params, pose)
    bad = np.flatnonzero(~np.isfinite(cond))
    if bad.size:
        raise SingularConfiguration(np.asarray(pose.a)[bad[0]], math.inf,
                                    kin.CONDITION_THRESHOLD, what="the velocity map")
    return float(np.max(cond))


def kinematic_metrics(params: Psp3Params, traj: Trajectory) -> dict[str, float]:
    """The metrics that depend on the kinematics only: conditioning and parasitic motion.

    Raises:
        WorkspaceError, SingularConfiguration: as :func:`metrics`.
    """
    pose = kin.direct_kinematics(params, traj.a)
    parasitic = np.max(np.abs(np.asarray(pose.parasitic)), axis=0)
    return {"worst_condition": worst_condition(params, pose),
            "max_parasitic_x": float(parasitic[0]), "max_parasitic_y": float(parasitic[1]),
            "max_parasitic_lambda": float(parasitic[2])}


def metrics(params: Psp3Params, traj: Trajectory, screw: BallScrew | None = None,
            fast: FastDynamics | None = None, kinematic: dict[str, float] | None = None
            ) -> dict[str, float]:
    """The metrics of one design on one trajectory (all but ``workspace_coverage``).

    Args:
        params: the robot.
        traj: the trajectory, at least 2 samples.
        screw: the ball screw, or ``None`` (``peak_motor_torque`` NaN).
        fast: a :class:`FastDynamics` of ``params`` to reuse (default: a new one).
        kinematic: :func:`kinematic_metrics` of the same geometry and trajectory, to reuse.

    Returns:
        metric name -> value (see the module docstring for the units).

    Raises:
        WorkspaceError: a sample is outside the workspace or its joint limits.
        SingularConfiguration: a sample is singular.
    """
    fast = fast or FastDynamics(params)
    force = fast.inverse(traj.a, traj.da, traj.dda)
    t = np.asarray(traj.t)
    rms = np.sqrt(np.trapezoid(force**2, t, axis=0) / (t[-1] - t[0]))
    peak = np.max(np.abs(force), axis=0)
    out = {f"peak_force_{i + 1}": float(peak[i]) for i in range(3)}
    out.update({f"rms_force_{i + 1}": float(rms[i]) for i in range(3)})
    out["peak_power"] = float(np.max(np.abs(force * traj.da)))
    out["peak_motor_torque"] = (float(np.max(np.abs(screw.motor_torque(force, traj.dda))))
                                if screw is not None else math.nan)
    out.update(kinematic if kinematic is not None else kinematic_metrics(params, traj))
    return out


def coverage(params: Psp3Params, options: MetricOptions) -> float:
    """The reachable fraction of the coarse task-space grid (NaN when switched off)."""
    if options.coverage_resolution == 0:
        return math.nan
    grid = task_space_map(params, resolution=options.coverage_resolution,
                          tilt_max=options.coverage_tilt)
    return float(grid.fraction_reachable)


def _failed(reason: str) -> dict[str, object]:
    return {**dict.fromkeys(METRICS, math.nan), "status": reason}


def _cached(cache: dict | None, key: tuple, compute):
    if cache is None:
        return compute()
    if key not in cache:
        cache[key] = compute()
    return cache[key]


def design_rows(changes: dict[str, object], sources: tuple[str | Trajectory, ...],
                options: MetricOptions, cache: dict | None = None
                ) -> list[dict[str, object]]:
    """The rows of one design, one per trajectory; a failure is a row, never an exception.

    Args:
        changes: ``Psp3Params`` keyword arguments of the design.
        sources: the trajectories: names (sampled for this design, since a named motion
            depends on the robot) or sampled trajectories.
        options: how to compute.
        cache: a dict kept over the designs of one chunk (with the same ``sources`` and
            ``options``): designs of the same geometry (:data:`KINEMATIC_FIELDS`) share the
            trajectories, the coverage and :func:`kinematic_metrics` (the same numbers).

    Returns:
        one dict per source: the :data:`METRICS` and ``status``.
    """
    try:
        params = Psp3Params(**changes)
    except InvalidParameter as exc:
        return [_failed(status_of(exc)) for _ in sources]
    geometry = tuple(getattr(params, name) for name in KINEMATIC_FIELDS)
    try:
        cover = _cached(cache, ("coverage", geometry), lambda: coverage(params, options))
        fast = FastDynamics(params)
    except NocError as exc:
        return [_failed(status_of(exc)) for _ in sources]
    rows = []
    for j, source in enumerate(sources):
        try:
            traj = source if isinstance(source, Trajectory) else _cached(
                cache, ("trajectory", j, geometry),
                lambda s=source: named(s, params).sample(options.samples))
            row: dict[str, object] = {**metrics(params, traj, options.screw, fast, _cached(
                cache, ("kinematics", j, geometry),
                lambda t=traj: kinematic_metrics(params, t))),
                "workspace_coverage": cover, "status": "ok"}
        except NocError as exc:
            row = _failed(status_of(exc))
        rows.append(row)
    return rows
