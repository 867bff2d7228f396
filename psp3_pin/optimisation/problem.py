"""The optimisation problem: a point-to-point motion of least actuator force, with gradients.

The unknowns x are the bump coefficients c_ij of :class:`~.basis.SplineMotion` (3 m of them,
joint-major: ``x[i m + j] = c_ij``), and for the peak objective one more, sigma. The motion is
sampled at K uniform times t_k (K odd), and at each the forces F_k = tau(a_k, da_k, dda_k)
come from :class:`~psp3_pin.fast.FastDynamics`, their derivatives from
:meth:`~psp3_pin.fast.FastDynamics.inverse_derivatives`, chained with the basis:
``dF_k / dc_ij = dtau/da[:, i] B_kj + dtau/dda[:, i] dB_kj + dtau/ddda[:, i] ddB_kj``.

Objectives (dimensionless, 1 for the quintic baseline):

- ``"energy"``: the integral of sum_i F_i^2 over [0, T] by Simpson's rule, over the baseline's;
- ``"peak"``: the epigraph form of the largest |F_i(t_k)|: minimise sigma subject to
  ``sigma - F_i(t_k) / F0 >= 0`` and ``sigma + F_i(t_k) / F0 >= 0``, F0 the baseline's peak.

Constraints, all ``g(x) >= 0`` and scaled by their ranges, at every sample strictly inside
(0, T) (the ends are fixed): the actuator limits ``a_limits``, speed ``velocity_limit``, force
``force_limit``, and the workspace: every sample assembles (closed-form direct kinematics) with
the passive joints b_i within ``b_limits`` and the spherical angles within ``angle_limit``
(their gradients from the closed-form rates), each with a small ``margin``. A trial point at
which a sample does not assemble gets the cost :data:`REJECTED` and every constraint -1, so
that the line search steps back.
"""

from __future__ import annotations

import math

import numpy as np

from .. import kinematics as kin
from ..errors import InvalidParameter, SingularConfiguration, WorkspaceError
from ..fast import FastDynamics
from ..model import Psp3Params
from ..trajectories import Quintic
from ..validation import finite_number, integer
from .basis import MAX_BASIS, SplineMotion, bumps

__all__ = ["MAX_SAMPLES", "OBJECTIVES", "REJECTED", "MotionProblem"]

OBJECTIVES = ("energy", "peak")
#: The cost of a trial point at which the motion leaves the workspace.
REJECTED = 1e6
#: The most samples of the motion (each costs a few microseconds per evaluation).
MAX_SAMPLES = 2001
#: The groups of constraints, in the order of :meth:`MotionProblem.constraints`.
GROUPS = ("a_limits", "velocity_limit", "force_limit", "b_limits", "angle_limit", "peak")


def simpson_weights(count: int, duration: float) -> np.ndarray:
    """Simpson's weights for ``count`` (odd) uniform samples over [0, duration] [s]."""
    w = np.ones(count)
    w[1:-1:2], w[2:-1:2] = 4.0, 2.0
    return w * duration / (3.0 * (count - 1))


class MotionProblem:
    """Least-force rest-to-rest motion of the 3-PSP between two actuator positions.

    Args:
        start, goal: actuator heights at t = 0 and t = T, shape (3,) [m]; both must assemble
            within the joint limits.
        duration: T > 0 [s].
        params: the robot (``None``: the seed robot).
        objective: ``"energy"`` or ``"peak"`` (see the module docstring).
        basis: bumps per joint m, 1 to :data:`~.basis.MAX_BASIS`.
        samples: K, odd, 5 to :data:`MAX_SAMPLES`.
        force_limit: bound on ``|F_i|`` [N] (``None``: ``params.actuator_effort``).
        velocity_limit: bound on ``|da_i|`` [m/s] (``None``: ``params.actuator_velocity``).
        margin: every limit is narrowed by this fraction of its range (>= 0, < 0.1).

    Raises:
        InvalidParameter: an argument is out of its range.
        WorkspaceError: ``start`` or ``goal`` is outside the workspace or its limits.
    """

    def __init__(self, start: object, goal: object, duration: float, *,
                 params: Psp3Params | None = None, objective: str = "energy", basis: int = 6,
                 samples: int = 61, force_limit: float | None = None,
                 velocity_limit: float | None = None, margin: float = 1e-6):
        self.params = Psp3Params() if params is None else params
        if not isinstance(self.params, Psp3Params):
            raise InvalidParameter("params", params, "expected a Psp3Params or None")
        if objective not in OBJECTIVES:
            raise InvalidParameter("objective", objective, f"one of {', '.join(OBJECTIVES)}")
        self.objective = objective
        self.baseline = Quintic(start, goal, duration, "quintic")
        self.duration = self.baseline.duration
        self.m = integer("basis", basis, 1, MAX_BASIS)
        k = integer("samples", samples, 5, MAX_SAMPLES)
        if k % 2 == 0:
            raise InvalidParameter("samples", samples, "expected an odd number (Simpson's rule)")
        p = self.params
        self.force_limit = finite_number("force_limit", p.actuator_effort if force_limit is None
                                         else force_limit, 0.0, math.inf, low_open=True)
        self.velocity_limit = finite_number(
            "velocity_limit", p.actuator_velocity if velocity_limit is None else velocity_limit,
            0.0, math.inf, low_open=True)
        self.margin = finite_number("margin", margin, 0.0, 0.1, high_open=True)
        for name, a in (("start", self.baseline.start), ("goal", self.baseline.goal)):
            try:
                kin.direct_kinematics(p, np.array(a))
            except WorkspaceError as exc:
                raise WorkspaceError(f"{name} {list(a)}: {exc.reason}") from None
        self.t = np.linspace(0.0, self.duration, k)
        self.weights = simpson_weights(k, self.duration)
        self.B, self.dB, self.ddB = bumps(self.m, self.duration, self.t)
        base = self.baseline.evaluate(self.t)
        self._base = (base.a, base.da, base.dda)
        self.fast = FastDynamics(p)
        self._cache: tuple[bytes, dict] | None = None
        tau = self.fast.inverse(*self._base)
        self.baseline_forces = tau
        self.baseline_energy = float(self.weights @ np.sum(tau**2, axis=1))
        self.baseline_peak = float(np.abs(tau).max())

    # ------------------------------------------------------------------ the motion

    @property
    def size(self) -> int:
        """Number of unknowns: 3 m, plus sigma for the peak objective."""
        return 3 * self.m + (self.objective == "peak")

    def x0(self) -> np.ndarray:
        """The baseline as a point: zero coefficients (and sigma = 1)."""
        x = np.zeros(self.size)
        if self.objective == "peak":
            x[-1] = 1.0
        return x

    def coefficients(self, x: np.ndarray) -> np.ndarray:
        """The coefficients c, shape (3, m) [m], of a point x."""
        return np.asarray(x, dtype=float)[:3 * self.m].reshape(3, self.m)

    def motion(self, x: np.ndarray, name: str = "optimised") -> SplineMotion:
        """The motion of a point x."""
        b = self.baseline
        return SplineMotion(b.start, b.goal, b.duration, self.coefficients(x), name)

    def samples(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """a, da, dda at the sample times, each (K, 3) [m, m/s, m/s^2]."""
        c = self.coefficients(x)
        a, da, dda = self._base
        return a + self.B @ c.T, da + self.dB @ c.T, dda + self.ddB @ c.T

    def _eval(self, x: np.ndarray) -> dict:
        """Forces, their gradients and the workspace quantities at x (cached), or ok=False."""
        x = np.asarray(x, dtype=float)
        key = x.tobytes()
        if self._cache is not None and self._cache[0] == key:
            return self._cache[1]
        a, da, dda = self.samples(x)
        out: dict = {"ok": False, "a": a, "da": da}
        try:
            pose = kin.direct_kinematics(self.params, a, check_limits=False)
            out["b"], out["angles"] = pose.b, pose.angles
            unit = np.broadcast_to(np.eye(3)[:, None, :], (3, a.shape[0], 3))
            rates = [kin.rates_from_actuated(self.params, pose, u) for u in unit]
            # d(b, angles)/da, (K, 6, 3)
            out["dgeo"] = np.stack([np.concatenate([r.db, r.angle_rates], axis=1)
                                    for r in rates], axis=2)
            out["tau"] = self.fast.inverse(a, da, dda)
            d_a, d_v, d_acc = self.fast.inverse_derivatives(a, da, dda)
        except (WorkspaceError, SingularConfiguration):
            self._cache = (key, out)
            return out
        # dF/dc: (K, 3 forces, 3 joints, m) -> (K, 3, 3 m)
        grad = (d_a[..., None] * self.B[:, None, None, :]
                + d_v[..., None] * self.dB[:, None, None, :]
                + d_acc[..., None] * self.ddB[:, None, None, :])
        out["dtau"] = grad.reshape(a.shape[0], 3, 3 * self.m)
        out["ok"] = True
        self._cache = (key, out)
        return out

    def forces(self, x: np.ndarray) -> np.ndarray:
        """The actuator forces at the samples, (K, 3) [N] (raises outside the workspace)."""
        a, da, dda = self.samples(x)
        return self.fast.inverse(a, da, dda)

    # ------------------------------------------------------------------ cost

    def cost(self, x: np.ndarray) -> float:
        """The objective at x, 1 for the baseline (:data:`REJECTED` outside the workspace)."""
        if self.objective == "peak":
            return float(x[-1])
        e = self._eval(x)
        if not e["ok"]:
            return REJECTED
        return float(self.weights @ np.sum(e["tau"] ** 2, axis=1)) / self.baseline_energy

    def cost_gradient(self, x: np.ndarray) -> np.ndarray:
        """The exact gradient of :meth:`cost`, shape (:attr:`size`,)."""
        g = np.zeros(self.size)
        if self.objective == "peak":
            g[-1] = 1.0
            return g
        e = self._eval(x)
        if e["ok"]:
            g[:] = 2.0 * np.einsum("k,ki,kin->n", self.weights, e["tau"], e["dtau"]) \
                / self.baseline_energy
        return g

    # ------------------------------------------------------------------ constraints

    def _limits(self) -> list[tuple[float, float]]:
        p, mg = self.params, self.margin

        def narrow(lo: float, hi: float) -> tuple[float, float]:
            return lo + mg * (hi - lo), hi - mg * (hi - lo)
        lim = p.angle_limit
        return [narrow(*p.a_limits),
                narrow(-self.velocity_limit, self.velocity_limit),
                narrow(-self.force_limit, self.force_limit),
                narrow(*p.b_limits), narrow(-lim, lim)]

    def constraints(self, x: np.ndarray) -> np.ndarray:
        """Every constraint at x, ``>= 0`` where it holds.

        Groups :data:`GROUPS` in turn, each sample-major with the lower then the upper bound of
        each quantity. -1 everywhere if the motion leaves the workspace.
        """
        return self._constraints(x)[0]

    def constraint_groups(self) -> np.ndarray:
        """The group name of each entry of :meth:`constraints`."""
        k = len(self.t) - 2
        counts = [6 * k] * 5 + ([6 * (k + 2)] if self.objective == "peak" else [])
        return np.repeat(np.array(GROUPS[:len(counts)]), counts)

    def constraints_jacobian(self, x: np.ndarray) -> np.ndarray:
        """The exact Jacobian of :meth:`constraints`, shape (n constraints, :attr:`size`)."""
        return self._constraints(x)[1]

    def _constraints(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        x = np.asarray(x, dtype=float)
        e = self._eval(x)
        n, k, m = self.size, len(self.t), self.m
        groups = self.constraint_groups()
        if not e["ok"]:
            return -np.ones(groups.size), np.zeros((groups.size, n))
        inner = slice(1, k - 1)
        eye = np.eye(3)
        # values (K', q) and their derivatives (K', q, 3 m) for a, da, tau, b, angles
        dab = np.einsum("ij,km->kijm", eye, self.B[inner]).reshape(k - 2, 3, 3 * m)
        dvb = np.einsum("ij,km->kijm", eye, self.dB[inner]).reshape(k - 2, 3, 3 * m)
        dgeo = np.einsum("kqj,kjn->kqn", e["dgeo"][inner], dab)
        parts = [(e["a"][inner], dab), (e["da"][inner], dvb),
                 (e["tau"][inner], e["dtau"][inner]),
                 (e["b"][inner], dgeo[:, :3]), (e["angles"][inner], dgeo[:, 3:])]
        values, jacs = [], []
        for (v, dv), (lo, hi) in zip(parts, self._limits(), strict=True):
            scale = hi - lo
            g = np.stack([(v - lo) / scale, (hi - v) / scale], axis=2)  # (K', q, 2)
            dg = np.stack([dv / scale, -dv / scale], axis=2)  # (K', q, 2, 3 m)
            values.append(g.reshape(-1))
            jacs.append(dg.reshape(-1, 3 * m))
        jac = np.zeros((groups.size, n))
        jac[:sum(len(v) for v in values), :3 * m] = np.concatenate(jacs)
        if self.objective == "peak":
            f = e["tau"] / self.baseline_peak
            df = e["dtau"] / self.baseline_peak
            sigma = x[-1]
            values.append(np.stack([sigma - f, sigma + f], axis=2).reshape(-1))
            rows = np.stack([-df, df], axis=2).reshape(-1, 3 * m)
            jac[-rows.shape[0]:, :3 * m] = rows
            jac[-rows.shape[0]:, -1] = 1.0
        return np.concatenate(values), jac
