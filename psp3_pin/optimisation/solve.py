"""Solving :class:`~.problem.MotionProblem` with SLSQP, and the result that checks itself.

:func:`optimise` starts from the quintic (zero coefficients), runs scipy's SLSQP with the
exact gradients of the cost and of every constraint, and returns an :class:`OptimisedMotion`:
the motion, its forces at the samples, the baseline's, the saving, which constraints are
active, and :meth:`OptimisedMotion.violation`, a re-check of every limit with the reference
kinematics (:mod:`psp3_pin.kinematics`) on a grid finer than the optimiser's.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from .. import kinematics as kin
from ..errors import WorkspaceError
from ..model import Psp3Params
from ..validation import finite_number, integer
from .basis import SplineMotion
from .problem import MotionProblem

__all__ = ["ACTIVE_TOL", "OptimisedMotion", "actuators_at", "optimise"]

#: A constraint within this (scaled, dimensionless) distance of its bound counts as active.
ACTIVE_TOL = 1e-6


@dataclass(frozen=True)
class OptimisedMotion:
    """An optimised point-to-point motion against its quintic baseline.

    Attributes:
        motion: the optimised motion (quintic plus bumps), exact derivatives at any t.
        problem: the problem it solves (samples, limits, the robot).
        t: the optimiser's sample times, (K,) [s].
        tau: forces of the optimised motion at ``t``, (K, 3) [N] (slider force along +z).
        tau_baseline: forces of the quintic at ``t``, (K, 3) [N].
        cost, baseline_cost: the objective of both motions: the integral of sum F_i^2
            [N^2 s] (``"energy"``) or the peak ``|F_i|`` over the samples [N] (``"peak"``).
        success: whether SLSQP reports convergence.
        message: SLSQP's message.
        iterations: SLSQP's iterations.
        active: the groups of constraints active at the optimum (within :data:`ACTIVE_TOL`).
    """

    motion: SplineMotion
    problem: MotionProblem
    t: np.ndarray
    tau: np.ndarray
    tau_baseline: np.ndarray
    cost: float
    baseline_cost: float
    success: bool
    message: str
    iterations: int
    active: tuple[str, ...]

    @property
    def saving(self) -> float:
        """The reduction of the objective from the baseline [%]."""
        return 100.0 * (1.0 - self.cost / self.baseline_cost)

    def violation(self, refine: int = 4) -> dict[str, float]:
        """The largest violation of each limit on a grid ``refine`` times finer than ``t``.

        Recomputed with the reference closed-form kinematics and the compiled forces: for each
        of ``a_limits`` [m], ``velocity_limit`` [m/s], ``force_limit`` [N], ``b_limits`` [m],
        ``angle_limit`` [rad], how far beyond the (un-narrowed) limit the motion goes (0 if it
        stays within); ``workspace`` is 1 if a sample does not assemble, else 0.
        """
        refine = integer("refine", refine, 1, 100)
        p = self.problem
        prm = p.params
        tr = self.motion.sample((len(p.t) - 1) * refine + 1)
        out = dict.fromkeys(("a_limits", "velocity_limit", "force_limit", "b_limits",
                             "angle_limit", "workspace"), 0.0)
        try:
            pose = kin.direct_kinematics(prm, tr.a, check_limits=False)
        except WorkspaceError:
            out["workspace"] = 1.0
            return out

        def beyond(v: np.ndarray, lo: float, hi: float) -> float:
            return float(max(0.0, np.max(lo - v), np.max(v - hi)))
        out["a_limits"] = beyond(tr.a, *prm.a_limits)
        out["velocity_limit"] = beyond(tr.da, -p.velocity_limit, p.velocity_limit)
        out["b_limits"] = beyond(pose.b, *prm.b_limits)
        out["angle_limit"] = beyond(pose.angles, -prm.angle_limit, prm.angle_limit)
        try:
            tau = p.fast.inverse(tr.a, tr.da, tr.dda)
        except WorkspaceError:
            out["workspace"] = 1.0
            return out
        out["force_limit"] = beyond(tau, -p.force_limit, p.force_limit)
        return out

    def summary(self) -> str:
        """A few lines: the objective of both motions, the saving, the active constraints."""
        unit = "N^2 s" if self.problem.objective == "energy" else "N"
        name = ("integral of sum F_i^2" if self.problem.objective == "energy"
                else "peak |F_i|")
        return (f"{name}: quintic {self.baseline_cost:.6g} {unit}, optimised "
                f"{self.cost:.6g} {unit}, saving {self.saving:.2f} %\n"
                f"active constraints: {', '.join(self.active) or 'none'}; "
                f"SLSQP: {self.message} ({self.iterations} iterations)")


def actuators_at(params: Psp3Params, z: float, theta: float, phi: float) -> np.ndarray:
    """The actuator heights of a task pose by the closed-form inverse kinematics, (3,) [m].

    Args:
        params: the robot.
        z: height of the platform centre [m]; theta, phi: tilts [rad].

    Raises:
        WorkspaceError: the pose is outside the workspace or its joint limits.
    """
    return np.array(kin.inverse_kinematics(params, z, theta, phi).a, dtype=float)


def optimise(start: object, goal: object, duration: float, *, params: Psp3Params | None = None,
             objective: str = "energy", basis: int = 6, samples: int = 61,
             force_limit: float | None = None, velocity_limit: float | None = None,
             margin: float = 1e-6, maxiter: int = 200, tol: float = 1e-10,
             progress: Callable[[int], None] | None = None) -> OptimisedMotion:
    """The least-force motion from ``start`` to ``goal`` in ``duration`` (SLSQP).

    Args:
        start, goal: actuator heights, shape (3,) [m] (from task poses: :func:`actuators_at`).
        duration: [s].
        params, objective, basis, samples, force_limit, velocity_limit, margin: as
            :class:`~.problem.MotionProblem`.
        maxiter: SLSQP's iteration limit (1 to 10000).
        tol: SLSQP's ``ftol`` on the (dimensionless) objective, in (0, 1).
        progress: called with 1 after each SLSQP iteration (e.g. a progress bar).

    Returns:
        the result; if SLSQP did not converge it says so in ``success`` and ``message``, and
        if it ended worse than the baseline or outside the constraints, the baseline is not
        replaced silently: check :meth:`OptimisedMotion.violation` and ``saving``.

    Raises:
        InvalidParameter, WorkspaceError: as :class:`~.problem.MotionProblem`.
    """
    problem = MotionProblem(start, goal, duration, params=params, objective=objective,
                            basis=basis, samples=samples, force_limit=force_limit,
                            velocity_limit=velocity_limit, margin=margin)
    maxiter = integer("maxiter", maxiter, 1, 10000)
    tol = finite_number("tol", tol, 0.0, 1.0, low_open=True, high_open=True)
    cons = [{"type": "ineq", "fun": problem.constraints, "jac": problem.constraints_jacobian}]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res = minimize(problem.cost, problem.x0(), jac=problem.cost_gradient, method="SLSQP",
                       constraints=cons, options={"maxiter": maxiter, "ftol": tol},
                       callback=None if progress is None else (lambda _x: progress(1)))
    x, success, message = res.x, bool(res.success), str(res.message)
    if not problem._eval(x)["ok"]:  # SLSQP ended on a rejected point: keep the baseline
        x, success = problem.x0(), False
        message = f"{message}; the last point left the workspace, the quintic is returned"
    tau = problem.forces(x)
    g = problem.constraints(x)
    groups = problem.constraint_groups()
    active = tuple(dict.fromkeys(str(n) for n in groups[g < ACTIVE_TOL] if n != "peak"))
    if problem.objective == "energy":
        cost = float(problem.weights @ np.sum(tau**2, axis=1))
        base = problem.baseline_energy
    else:
        cost, base = float(np.abs(tau).max()), problem.baseline_peak
    return OptimisedMotion(problem.motion(x), problem, problem.t.copy(), tau,
                           problem.baseline_forces.copy(), cost, base, success, message,
                           int(res.get("nit", 0)), active)

