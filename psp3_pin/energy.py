"""Kinetic and potential energy of the 3-PSP in closed form, for long trajectories.

The energy of the robot follows from its pose and rates alone (MODEL.md's mass model, restated
in ``urdf/README.md``): each slider is a point mass m_s at its spherical-joint centre S_i moving
along z; the platform has mass m_p at P and inertia I_p about P in {T}; every other body is
massless. So

    T = 1/2 m_s sum_i da_i^2 + 1/2 m_p ``|dP|^2`` + 1/2 omega . (R I_p R^T) omega,
    V = -g . (m_s sum_i S_i + m_p P),

with omega the platform's angular velocity in {B}. The rates come from the closed-form rate
solve (:func:`psp3_pin.kinematics.rates_from_actuated`), not from the NOC, so this is an
independent route for the work-energy check of :mod:`psp3_pin.report`; the tests compare it
with Pinocchio's energies (:func:`noc.energy`) on every cut to 1e-12.

Its time derivative (:func:`energy_rate`) needs the accelerations too,

    dT/dt = m_s sum_i da_i dda_i + m_p dP . ddP + omega . (R I_p R^T) domega,
    dV/dt = -g . (m_s sum_i dS_i + m_p dP),  dS_i = da_i z,

(the rotating inertia adds nothing: omega . (omega x I omega) = 0), so that the power balance
sum_i F_i da_i = dE/dt can be checked at each sample exactly, without a quadrature.

The batch is processed in chunks, so that the memory stays at the size of the output.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

import numpy as np

from . import kinematics as kin
from .errors import WorkspaceError
from .model import Psp3Params

__all__ = ["CHUNK", "chunk_pose", "energy", "energy_rate"]

#: Samples per chunk of the closed-form kinematics.
CHUNK = 10_000


def chunk_pose(params: Psp3Params, a: np.ndarray, sl: slice) -> kin.Pose:
    """The closed-form pose of the samples ``a[sl]`` of a batch (N, 3) [m].

    Raises:
        WorkspaceError: a sample is outside the workspace; ``sample`` is its index in the
            whole batch, not in the chunk.
    """
    try:
        return kin.direct_kinematics(params, a[sl])
    except WorkspaceError as exc:
        row = None if exc.sample is None else exc.sample + (sl.start or 0)
        raise WorkspaceError(exc.reason, row, exc.value) from None


def _chunks(params: Psp3Params, a: np.ndarray, chunk: int
            ) -> Iterator[tuple[slice, kin.Pose]]:
    """Slices of at most ``chunk`` samples of a (N, 3), each with its pose (:func:`chunk_pose`)."""
    n = a.shape[0]
    for start in range(0, n, chunk):
        sl = slice(start, min(start + chunk, n))
        yield sl, chunk_pose(params, a, sl)


def energy(params: Psp3Params, a: np.ndarray, da: np.ndarray, *, chunk: int = CHUNK,
           progress: Callable[[int], None] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Kinetic and potential energy of the robot at each sample.

    Args:
        params: the robot.
        a: actuated positions, (N, 3) [m].
        da: actuated velocities, (N, 3) [m/s].
        chunk: samples per chunk.
        progress: optional callback with the number of samples done after each chunk.

    Returns:
        (kinetic, potential), each (N,) [J]; the potential is zero at the origin of {B}.

    Raises:
        WorkspaceError: a sample is outside the workspace (the batch index is named).
        ShapeError, SingularConfiguration: as :func:`psp3_pin.kinematics.rates_from_actuated`.
    """
    a = np.asarray(a, dtype=float)
    da = np.asarray(da, dtype=float)
    n = a.shape[0]
    kinetic, potential = np.empty(n), np.empty(n)
    g, inertia = params.gravity_vector, params.inertia_matrix
    ms, mp = params.slider_mass, params.platform_mass
    for sl, pose in _chunks(params, a, chunk):
        rates = kin.rates_from_actuated(params, pose, da[sl], np.zeros_like(da[sl]))
        w = rates.angular_velocity
        iw = np.einsum("nij,jk,nlk,nl->ni", pose.rotation, inertia, pose.rotation, w)
        kinetic[sl] = 0.5 * (ms * np.einsum("ni,ni->n", da[sl], da[sl])
                             + mp * np.einsum("ni,ni->n", rates.velocity, rates.velocity)
                             + np.einsum("ni,ni->n", w, iw))
        mass_moment = ms * pose.spheres.sum(axis=1) + mp * pose.position
        potential[sl] = -mass_moment @ g
        if progress is not None:
            progress(sl.stop - sl.start)
    return kinetic, potential


def energy_rate(params: Psp3Params, a: np.ndarray, da: np.ndarray, dda: np.ndarray, *,
                chunk: int = CHUNK) -> tuple[np.ndarray, np.ndarray]:
    """The rate of change of the robot's energy at each sample, and its scale.

    Args:
        params: the robot.
        a, da, dda: actuated positions, velocities and accelerations, each (N, 3)
            [m, m/s, m/s^2].
        chunk: samples per chunk.

    Returns:
        (dE/dt, scale), each (N,) [W]: the rate of kinetic plus potential energy, and the sum
        of the magnitudes of its terms (the size against which round-off is measured).

    Raises:
        WorkspaceError, ShapeError, SingularConfiguration: as :func:`energy`.
    """
    a, da, dda = (np.asarray(x, dtype=float) for x in (a, da, dda))
    n = a.shape[0]
    rate, scale = np.empty(n), np.empty(n)
    g, inertia = params.gravity_vector, params.inertia_matrix
    ms, mp = params.slider_mass, params.platform_mass
    for sl, pose in _chunks(params, a, chunk):
        r = kin.rates_from_actuated(params, pose, da[sl], dda[sl])
        w, dw = r.angular_velocity, r.angular_acceleration
        idw = np.einsum("nij,jk,nlk,nl->ni", pose.rotation, inertia, pose.rotation, dw)
        terms = [ms * np.einsum("ni,ni->n", da[sl], dda[sl]),
                 mp * np.einsum("ni,ni->n", r.velocity, r.acceleration),
                 np.einsum("ni,ni->n", w, idw),
                 -ms * g[2] * da[sl].sum(axis=1),
                 -mp * (r.velocity @ g)]
        rate[sl] = sum(terms)
        scale[sl] = sum(np.abs(t) for t in terms)
    return rate, scale
