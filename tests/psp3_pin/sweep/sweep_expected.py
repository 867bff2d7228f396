"""The numbers of a sweep row computed independently (not by psp3_pin.sweep.metrics): the
compiled forces with numpy, the reference kinematics sample by sample."""

import itertools
import math

import numpy as np

from psp3_pin import kinematics as kin
from psp3_pin.errors import WorkspaceError
from psp3_pin.fast import FastDynamics


def expected_row(params, traj, lead=None, efficiency=None):
    tau = FastDynamics(params).inverse(traj.a, traj.da, traj.dda)
    t = traj.t
    dt = np.diff(t)
    row = {}
    for i in range(3):
        f = tau[:, i]
        row[f"peak_force_{i + 1}"] = max(abs(v) for v in f)
        integral = sum(0.5 * (f[k] ** 2 + f[k + 1] ** 2) * dt[k] for k in range(len(dt)))
        row[f"rms_force_{i + 1}"] = math.sqrt(integral / (t[-1] - t[0]))
    row["peak_power"] = max(abs(tau[k, i] * traj.da[k, i]) for k in range(len(t))
                            for i in range(3))
    row["peak_motor_torque"] = (max(abs(v) * lead / (2 * math.pi * efficiency)
                                    for v in tau.ravel()) if lead else math.nan)
    pose = kin.direct_kinematics(params, traj.a)
    row["max_parasitic_x"] = np.abs(pose.position[:, 0]).max()
    row["max_parasitic_y"] = np.abs(pose.position[:, 1]).max()
    row["max_parasitic_lambda"] = np.abs(pose.angles[:, 2]).max()
    radius = np.mean(params.rail_radii)
    worst = 0.0
    for k in range(len(t)):  # sample by sample, the velocity map column by column
        one = kin.direct_kinematics(params, traj.a[k])
        jac = np.empty((3, 3))
        for j in range(3):
            r = kin.rates_from_actuated(params, one, np.eye(3)[j])
            jac[:, j] = [r.velocity[2], radius * r.angle_rates[0], radius * r.angle_rates[1]]
        s = np.linalg.svd(jac, compute_uv=False)
        worst = max(worst, s[0] / s[-1])
    row["worst_condition"] = worst
    return row


def expected_coverage(params, resolution, tilt):
    """The reachable share of the (z, theta, phi) grid, one inverse kinematics per point."""
    zs = np.linspace(*params.a_limits, resolution)
    tilts = np.linspace(-tilt, tilt, resolution)
    hits = 0
    for z, th, ph in itertools.product(zs, tilts, tilts):
        try:
            kin.inverse_kinematics(params, z, th, ph)
        except WorkspaceError:
            continue
        hits += 1
    return hits / resolution**3


def check_row(row, params, traj, lead=None, efficiency=None, tol=1e-12):
    want = expected_row(params, traj, lead, efficiency)
    for key, value in want.items():
        got = row[key]
        if math.isnan(value):
            assert math.isnan(got), key
        else:
            assert abs(got - value) <= tol * max(abs(value), 1e-300) + 1e-300, \
                (key, got, value)
