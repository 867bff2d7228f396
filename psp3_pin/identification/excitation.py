"""Exciting trajectories: a Fourier motion that minimises the condition number of the regressor.

The unknowns are the sine and cosine coefficients of a :class:`~psp3_pin.trajectories.FourierMotion`
(harmonics 1..K of ``period``, the mean height a0 fixed at ``params.home_a``). The cost is the
condition number of the base regressor (:func:`noc.regressor` restricted to the independent
columns of :func:`noc.base_parameters`) stacked over ``samples`` times of one period, each column
scaled to unit norm so that the number measures how well the data separate the base
parameters, not their units (Gautier and Khalil; Swevers et al., 1997). scipy's SLSQP minimises
its logarithm (the gradient by finite differences) subject to, at every time of a check grid
``check`` times finer than the samples:

- the actuated heights within ``a_limits`` and the speeds within ``actuator_velocity``
  (:class:`psp3_pin.Psp3Params`; the robot has no acceleration limit);
- the platform within the workspace: the closed-form direct kinematics succeeds (the loops
  close) with the passive joints b_i within ``b_limits`` and the spherical angles (the tilts
  theta, phi and the parasitic lambda) within ``angle_limit``;

each narrowed by ``margin`` of its range. :func:`optimise_excitation` then re-checks the
result on a grid ten times finer than the check grid (:meth:`Excitation.violation`).
Everything is deterministic for a given ``seed`` (the random start).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

import noc

from .. import kinematics as kin
from ..errors import InvalidParameter, WorkspaceError
from ..model import Psp3Params
from ..trajectories import FourierMotion
from ..validation import finite_number, integer

__all__ = ["Excitation", "condition_number", "limit_violation", "optimise_excitation",
           "plain_sinusoid"]

#: The amplitude of each joint's sine in :func:`plain_sinusoid` [m].
SINUSOID_AMPLITUDE = 0.03


def condition_number(chain: noc.ClosedChain, base: noc.BaseParameters, a: np.ndarray,
                     da: np.ndarray, dda: np.ndarray, *, friction: bool = False) -> float:
    """The condition number of the column-scaled base regressor stacked over samples.

    Args:
        chain: the closed chain.
        base: its base parameters (:func:`noc.base_parameters`, same ``friction``).
        a, da, dda: actuated positions, velocities, accelerations, each (N, 3) [m, m/s,
            m/s^2].
        friction: include the friction columns.

    Returns:
        sigma_max / sigma_min of Y_b (3 N, b) with unit-norm columns (inf if a column is
        zero or the matrix is rank deficient).
    """
    Y = noc.regressor(chain, a, da, dda, friction=friction)
    W = base.regressor(Y).reshape(-1, base.rank)
    norms = np.linalg.norm(W, axis=0)
    if not np.all(norms > 0.0):
        return math.inf
    s = np.linalg.svd(W / norms, compute_uv=False)
    return math.inf if not s[-1] > 0.0 else float(s[0] / s[-1])


def plain_sinusoid(params: Psp3Params, period: float, harmonics: int = 3,
                   name: str = "sinusoid") -> FourierMotion:
    """The baseline: one sine per joint, joint j at harmonic j of the period.

    ``a_j = home_a_j + A sin(j w t)``, A = :data:`SINUSOID_AMPLITUDE`, w = 2 pi / period: three
    distinct frequencies, a usual first excitation. Returned with ``harmonics`` (>= 3) columns
    so that it is a point of the optimiser's space.
    """
    sine = np.zeros((3, max(harmonics, 3)))
    sine[np.arange(3), np.arange(3)] = SINUSOID_AMPLITUDE
    return FourierMotion(params.home_a, sine, np.zeros_like(sine), period, name=name)


@dataclass(frozen=True, eq=False)
class Excitation:
    """An optimised exciting trajectory against the plain sinusoid.

    Attributes:
        motion: the optimised Fourier motion (exact derivatives at any t; periodic).
        params: the robot.
        cut: the chain's cut.
        friction: whether the friction columns were part of the regressor.
        t: the optimiser's sample times over one period, (N,) [s].
        condition: the condition number of the column-scaled base regressor at ``t``.
        baseline_condition: the same for :func:`plain_sinusoid`.
        success: whether SLSQP reports convergence.
        message: SLSQP's message.
        iterations: SLSQP's iterations.
        check: the check grid's refinement (constraints held at ``check`` (N - 1) + 1 times).
    """

    motion: FourierMotion
    params: Psp3Params
    cut: str
    friction: bool
    t: np.ndarray
    condition: float
    baseline_condition: float
    success: bool
    message: str
    iterations: int
    check: int

    def violation(self, refine: int = 10) -> dict[str, float]:
        """How far beyond each (un-narrowed) limit the motion goes on a fine grid.

        The grid has ``refine`` times as many intervals as the check grid over one period.
        Keys ``a_limits`` [m], ``velocity_limit`` [m/s], ``b_limits`` [m], ``angle_limit``
        [rad] (0 if within), and ``workspace``: 1 if a time does not assemble, else 0.
        """
        refine = integer("refine", refine, 1, 1000)
        n = (len(self.t) - 1) * self.check * refine + 1
        return limit_violation(self.params, self.motion, n)

    def summary(self) -> str:
        """Two lines: the condition numbers and SLSQP's verdict."""
        return (f"condition number of the base regressor: {self.condition:.4g} (plain "
                f"sinusoid {self.baseline_condition:.4g}), {len(self.t)} samples, "
                f"{self.motion.harmonics} harmonics of {self.motion.period:g} s, {self.cut} cut"
                f"{', friction' if self.friction else ''}\n"
                f"SLSQP: {self.message} ({self.iterations} iterations)")


def _beyond(v: np.ndarray, lo: float, hi: float) -> float:
    return float(max(0.0, np.max(lo - v), np.max(v - hi)))


def limit_violation(params: Psp3Params, motion: FourierMotion, samples: int) -> dict[str, float]:
    """The violation of every limit by ``motion`` at ``samples`` times over one period.

    See :meth:`Excitation.violation` for the keys.
    """
    tr = motion.evaluate(np.linspace(0.0, motion.period, samples))
    out = dict.fromkeys(("a_limits", "velocity_limit", "b_limits", "angle_limit",
                         "workspace"), 0.0)
    out["a_limits"] = _beyond(tr.a, *params.a_limits)
    v = params.actuator_velocity
    out["velocity_limit"] = _beyond(tr.da, -v, v)
    try:
        pose = kin.direct_kinematics(params, tr.a, check_limits=False)
    except WorkspaceError:
        out["workspace"] = 1.0
        return out
    out["b_limits"] = _beyond(pose.b, *params.b_limits)
    out["angle_limit"] = _beyond(pose.angles, -params.angle_limit, params.angle_limit)
    return out


class _Problem:
    """The cost and constraints of :func:`optimise_excitation` for a coefficient vector."""

    def __init__(self, params: Psp3Params, chain: noc.ClosedChain, base: noc.BaseParameters,
                 harmonics: int, period: float, samples: int, check: int, friction: bool,
                 margin: float):
        self.params, self.chain, self.base = params, chain, base
        self.harmonics, self.period, self.friction = harmonics, period, friction
        self.t = np.linspace(0.0, period, samples)
        self.t_check = np.linspace(0.0, period, (samples - 1) * check + 1)
        p = params

        def narrow(lo: float, hi: float) -> tuple[float, float]:
            return lo + margin * (hi - lo), hi - margin * (hi - lo)
        v, lim = p.actuator_velocity, p.angle_limit
        self.limits = [narrow(*p.a_limits), narrow(-v, v), narrow(*p.b_limits),
                       narrow(-lim, lim)]

    def motion(self, x: np.ndarray, name: str = "excitation") -> FourierMotion:
        return FourierMotion.from_vector(self.params.home_a, x, self.harmonics, self.period,
                                         name=name)

    def cost(self, x: np.ndarray) -> float:
        tr = self.motion(x).evaluate(self.t)
        try:
            cond = condition_number(self.chain, self.base, tr.a, tr.da, tr.dda,
                                    friction=self.friction)
        except noc.NocError:  # outside the chain's range: the constraints reject it too
            return 50.0
        return math.log(cond) if math.isfinite(cond) else 50.0

    def constraints(self, x: np.ndarray) -> np.ndarray:
        tr = self.motion(x).evaluate(self.t_check)
        count = 4 * 6 * len(self.t_check)
        try:
            pose = kin.direct_kinematics(self.params, tr.a, check_limits=False)
        except WorkspaceError:
            return -np.ones(count)
        values = []
        for v, (lo, hi) in zip((tr.a, tr.da, pose.b, pose.angles), self.limits, strict=True):
            scale = hi - lo
            values.append(np.stack([(v - lo) / scale, (hi - v) / scale], axis=2).ravel())
        return np.concatenate(values)


def optimise_excitation(params: Psp3Params | None = None, *, harmonics: int = 3,
                        period: float = 2.0, samples: int = 61, friction: bool = False,
                        seed: int = 0, cut: str = "floating", check: int = 4,
                        margin: float = 0.02, maxiter: int = 200, amplitude: float = 0.01,
                        progress: Callable[[int], None] | None = None) -> Excitation:
    """An exciting trajectory of least regressor condition number within the limits (SLSQP).

    Args:
        params: the robot (``None``: the seed robot).
        harmonics: K, harmonics per joint (1 to 10).
        period: the fundamental period [s], in [0.1, 100].
        samples: times over one period at which the regressor is stacked (N), 11 to 2001;
            3 N equations for the b base parameters.
        friction: include the viscous and Coulomb columns of the three actuators.
        seed: the random start's seed (coefficients ~ normal(0, amplitude / k)).
        cut: the chain whose base parameters are excited (:data:`psp3_pin.model.CUTS`).
        check: the constraints hold at ``check`` (N - 1) + 1 times (1 to 20).
        margin: every limit is narrowed by this fraction of its range, in [0, 0.2).
        maxiter: SLSQP's iteration limit (1 to 10000).
        amplitude: the random start's scale [m], in (0, 0.1].
        progress: called with 1 after each SLSQP iteration (e.g. a progress bar).

    Returns:
        the optimised motion with its condition number and the plain sinusoid's. If SLSQP
        ends outside the constraints the random start is kept only if it is within them,
        else the sinusoid; ``success`` is then False and ``message`` says so.

    Raises:
        InvalidParameter: an argument is out of its range.
        WorkspaceError: the plain sinusoid of ``period`` leaves the workspace (impossible for
            the seed robot) so there is nothing feasible to start from.
    """
    from ..model import CUTS
    from ..robot import Psp3

    params = Psp3Params() if params is None else params
    if not isinstance(params, Psp3Params):
        raise InvalidParameter("params", params, "expected a Psp3Params or None")
    if cut not in CUTS:
        raise InvalidParameter("cut", cut, f"one of {', '.join(CUTS)}")
    harmonics = integer("harmonics", harmonics, 1, 10)
    period = finite_number("period", period, 0.1, 100.0)
    samples = integer("samples", samples, 11, 2001)
    check = integer("check", check, 1, 20)
    margin = finite_number("margin", margin, 0.0, 0.2, high_open=True)
    maxiter = integer("maxiter", maxiter, 1, 10000)
    amplitude = finite_number("amplitude", amplitude, 0.0, 0.1, low_open=True)
    seed = integer("seed", seed, 0, 2**32 - 1)
    friction = bool(friction)
    chain = Psp3(params).chain(cut)
    base = noc.base_parameters(chain, friction=friction)
    problem = _Problem(params, chain, base, harmonics, period, samples, check, friction, margin)
    sinusoid = plain_sinusoid(params, period)
    if max(limit_violation(params, sinusoid, len(problem.t_check)).values()) > 0.0:
        raise WorkspaceError(f"the plain sinusoid of {period:g} s leaves the limits; give a "
                             "longer period")
    tr = sinusoid.evaluate(problem.t)
    baseline = condition_number(chain, base, tr.a, tr.da, tr.dda, friction=friction)
    rng = np.random.default_rng(seed)
    scale = amplitude / np.tile(np.arange(1, harmonics + 1), 6)
    x0 = rng.normal(0.0, 1.0, 6 * harmonics) * scale
    while min(problem.constraints(x0)) < 0.0:  # ends: 0 is the feasible home pose
        x0 = x0 * 0.5
    cons = [{"type": "ineq", "fun": problem.constraints}]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res = minimize(problem.cost, x0, method="SLSQP", constraints=cons,
                       options={"maxiter": maxiter, "ftol": 1e-6, "eps": 1e-7},
                       callback=None if progress is None else (lambda _x: progress(1)))
    x, success, message = res.x, bool(res.success), str(res.message)
    fine = (samples - 1) * check * 10 + 1  # SLSQP may end a hair inside the margin
    if max(limit_violation(params, problem.motion(x), fine).values()) > 0.0:
        x, success = x0, False
        message = f"{message}; the last point breaks a limit, the random start is returned"
    motion = problem.motion(x)
    tr = motion.evaluate(problem.t)
    cond = condition_number(chain, base, tr.a, tr.da, tr.dda, friction=friction)
    return Excitation(motion, params, cut, friction, problem.t.copy(), cond, baseline,
                      success, message, int(res.get("nit", 0)), check)
