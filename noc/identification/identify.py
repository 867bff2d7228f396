"""Identification of the base parameters from measured motions and actuator forces.

The measured forces of N samples stack into one linear system in the base parameters,

    tau_a(k) = Y_b(k) theta_b + e(k),   Y_b = Y_a[:, independent]   (N na equations, b unknowns)

solved by weighted least squares (Gautier's two-pass method): a first ordinary fit gives each
joint's residual standard deviation sigma_j, and the second fit weighs joint j's equations by
1 / sigma_j, so that joints measured in different units or with different noise count alike.
The covariance of the estimate is s^2 (A^T A)^-1 with A the weighted base regressor and s^2 the
weighted residual's variance (N na - b degrees of freedom), whose diagonal gives the standard
deviations. Each joint's sigma_j is sqrt(|r_j|^2 / (N - b / na)): the lost degrees of freedom
shared among the joints.

Velocities and accelerations come from the data when given; otherwise from a smoothing spline
of the positions over t (:mod:`._smoothing`), in which case the samples of the first and last
10 % of the time span are left out of the fit (the natural spline's end accelerations are
biased).

:meth:`Identification.consistent` gives a physically consistent standard set with the same base
values (:mod:`.consistent`); :meth:`Identification.to_dict` / :meth:`Identification.from_dict`
a JSON-able form for model files.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..dynamics.samples import validated
from ..errors import ShapeError
from ..model.chain import ClosedChain, check_chain
from ..validation import as_float_array, as_vector
from ._inputs import (
    away_from_reversals,
    check_window,
    field_of,
    samples_of,
    times_of,
    weights_of,
)
from ._smoothing import EDGE, check_smoothing, spline_derivatives
from ._wls import RANK_TOL, fit  # noqa: F401 (RANK_TOL: its old import path)
from .base import BaseParameters, base_parameters
from .consistent import PRIOR, ConsistentEstimate, consistent_estimate
from .parameters import parameter_names
from .records import base_from_dict, base_to_dict, check_base
from .regressor import regressor_batch
from .uncertainty import (
    QUANTITIES,
    WEAK_CONDITION,
    covariance_factor,
    extrapolation,
    prediction_std,
    ranges_of,
    weak_excitation,
)

__all__ = ["REVERSAL_WINDOW", "Identification", "away_from_reversals", "identify"]

#: At least this many equations per base parameter.
EQUATIONS_PER_PARAMETER = 3

#: The half-width [s] left out around each velocity reversal of an actuated joint by default,
#: when friction is identified and the derivatives come from the smoothing spline: Coulomb
#: friction makes the acceleration jump there (by 2 f_c / m), which a spline cannot follow, so
#: its accelerations are biased within some tens of milliseconds of the reversal (measured on
#: the 3-PSP: 0.2-0.4 m/s^2 RMS within 30 ms of a reversal, 0.02-0.035 elsewhere).
REVERSAL_WINDOW = 0.03


@dataclass(frozen=True)
class Identification:
    """The identified base parameters with their uncertainty and the fit's residual.

    Attributes:
        base: the :class:`BaseParameters` (names, regrouping).
        estimate: the base parameters theta_b, (b,) [their standard units].
        std: their standard deviations, (b,).
        sigma: each actuated joint's residual standard deviation, (na,) [N or N m].
        residual: tau_a - Y_b estimate at the samples used, (N_used, na) [N or N m] (empty
            for an identification read back by :meth:`from_dict`).
        rms: the residual's root mean square per joint, (na,) [N or N m].
        condition: the condition number of the weighted base regressor (columns scaled to unit
            norm).
        samples: the number of samples used in the fit.
        chain: the chain identified.
        friction: whether the parameters include friction.
        used: which of the samples given were used, (N,) bool (all, unless the derivatives
            came from the spline).
        information: the information matrix of the estimate, (b, b): A^T A / s^2 with A the
            weighted base regressor (columns of the base parameters) and s^2 the weighted
            residual's variance; the inverse of :attr:`covariance`. None when read from an
            older model dict.
        ranges: the least and largest actuated position, velocity and acceleration of the
            samples used, (3, 2, na) [m or rad, /s, /s^2]; None when read from an older dict.
    """

    base: BaseParameters
    estimate: np.ndarray
    std: np.ndarray
    sigma: np.ndarray
    residual: np.ndarray
    rms: np.ndarray
    condition: float
    samples: int
    chain: ClosedChain = field(repr=False, compare=False)
    friction: bool = False
    used: np.ndarray = field(default=None, repr=False, compare=False)  # type: ignore
    information: np.ndarray | None = field(default=None, repr=False, compare=False)
    ranges: np.ndarray | None = field(default=None, repr=False, compare=False)

    @property
    def covariance(self) -> np.ndarray:
        """The covariance Sigma_b of the estimate, (b, b): the inverse of ``information``.

        Without an information matrix (a model file of an older release), diag(std^2): the
        correlations are then unknown (:attr:`full_covariance` is False).
        """
        if self.information is None:
            return np.diag(self.std ** 2)
        F = covariance_factor(self.information)
        return F @ F.T

    @property
    def full_covariance(self) -> bool:
        """Whether the full covariance is known (the information matrix is kept)."""
        return self.information is not None

    def predict(self, qa: np.ndarray, dqa: np.ndarray, ddqa: np.ndarray, *,
                q_guess: np.ndarray | None = None, return_std: bool = False
                ) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
        """The actuator forces of the identified model, Y_b(qa, dqa, ddqa) estimate.

        Args:
            qa, dqa, ddqa: actuated positions, velocities, accelerations, (na,) or (N, na).
            q_guess: as in :func:`noc.inverse_dynamics`.
            return_std: also return each force's standard deviation from the parameters'
                covariance, sqrt(diag(Y_b Sigma_b Y_b^T)) (``noc.identification.uncertainty``; a new
                measurement adds its noise ``sigma``).

        Returns:
            tau_a, (na,) or (N, na) [N or N m], friction included if identified; with
            ``return_std``, (tau_a, std) of the same shapes.
        """
        (qa_b, dqa_b, ddqa_b), single, guess = validated(
            self.chain, {"qa": qa, "dqa": dqa, "ddqa": ddqa}, q_guess)
        Yb = regressor_batch(self.chain, qa_b, dqa_b, ddqa_b, guess, single,
                             self.friction)[..., self.base.independent]
        tau = Yb @ self.estimate
        if not return_std:
            return tau[0] if single else tau
        std = prediction_std(Yb, covariance_factor(self.information) if self.information
                             is not None else np.diag(self.std))
        return (tau[0], std[0]) if single else (tau, std)

    def weak_excitation(self, threshold: float = WEAK_CONDITION) -> str | None:
        """A sentence naming the least-determined combinations when the data are weak.

        Weak: the condition number of the column-scaled base regressor is above ``threshold``
        (:data:`noc.identification.WEAK_CONDITION`, 1000). None otherwise, or
        without an information matrix.
        """
        if self.information is None:
            return None
        return weak_excitation(self.information, self.base.names, threshold)

    def extrapolation(self, qa: np.ndarray, dqa: np.ndarray, ddqa: np.ndarray,
                      units: list[str] | None = None) -> list[str]:
        """Where a motion (N, na) leaves the identified ranges, one sentence each.

        E.g. ``"a1 velocity up to 0.31 m/s, 0.12 m/s above the identified range [-0.19,
        0.19] m/s (32% of its span), at 350 of 2001 samples"`` (``units``: each joint's
        position unit, ``"m"`` or ``"rad"``, for the text).

        Empty when it stays inside, or when the ranges are not known (an older model file).
        """
        if self.ranges is None:
            return []
        arrays = [samples_of(x, self.chain.na, name) for x, name in
                  ((qa, "qa"), (dqa, "dqa"), (ddqa, "ddqa"))]
        return extrapolation(self.ranges, list(self.chain.actuated), *arrays, units=units)

    def consistent(self, chain: ClosedChain | None = None, *,
                   nominal: np.ndarray | None = None, prior: float = PRIOR
                   ) -> ConsistentEstimate:
        """A physically consistent standard set fitted in the data's metric (:mod:`.consistent`).

        Args:
            chain: the chain whose parameters are sought (default the one identified).
            nominal: the standard parameters of the prior, (p,) (default the chain's own).
            prior: the prior's weight mu >= 0 (:data:`noc.identification.consistent.PRIOR`);
                0 for none.
        """
        return consistent_estimate(self, self.chain if chain is None else chain, nominal,
                                   prior)

    def to_dict(self) -> dict:
        """A JSON-able dict: the base parameters, estimate, std, fit, information and ranges."""
        out = {**base_to_dict(self.base), "estimate": self.estimate.tolist(),
               "std": self.std.tolist(), "sigma": self.sigma.tolist(),
               "rms": self.rms.tolist(), "condition": float(self.condition),
               "samples": int(self.samples)}
        if self.information is not None:
            out["information"] = self.information.tolist()
        if self.ranges is not None:
            out["ranges"] = {q: self.ranges[k].tolist() for k, q in enumerate(QUANTITIES)}
        return out

    @classmethod
    def from_dict(cls, d: dict, chain: ClosedChain) -> Identification:
        """The identification of :meth:`to_dict`, on ``chain`` (of the same standard names).

        A dict without ``information`` or ``ranges`` (of an older release) is read with them
        None: :attr:`covariance` is then diagonal and :meth:`extrapolation` says nothing.

        Raises:
            ShapeError: a key is missing or of the wrong shape or type.
            InvalidChain: the chain's standard parameters are not those of the dict.
        """
        check_chain(chain)
        base = base_from_dict(d, chain)
        b, na = base.rank, chain.na
        values = {}
        for key, size in (("estimate", b), ("std", b), ("sigma", na), ("rms", na)):
            values[key] = as_vector(field_of(d, key), size, f"model {key}")
        condition = field_of(d, "condition")
        samples = field_of(d, "samples")
        if not isinstance(condition, (int, float)) or isinstance(condition, bool):
            raise ShapeError("model condition", "a number", repr(condition))
        if not isinstance(samples, int) or isinstance(samples, bool) or samples < 0:
            raise ShapeError("model samples", "an integer >= 0", repr(samples))
        information = ranges = None
        if d.get("information") is not None:
            information = as_float_array(d["information"], "model information")
            if information.shape != (b, b) or not np.allclose(information, information.T,
                                                              rtol=1e-12, atol=0.0):
                raise ShapeError("model information", f"a symmetric matrix ({b}, {b})",
                                 information.shape)
            covariance_factor(information)  # finite, positive definite
        if d.get("ranges") is not None:
            r = d["ranges"]
            if not isinstance(r, dict) or set(r) != set(QUANTITIES):
                raise ShapeError("model ranges", f"a dict with the keys {', '.join(QUANTITIES)}",
                                 repr(r)[:60])
            ranges = np.stack([as_float_array(r[q], f"model ranges {q}") for q in QUANTITIES]) \
                if all(np.shape(r[q]) == (2, na) for q in QUANTITIES) else None
            if ranges is None or not np.all(np.isfinite(ranges)) or np.any(ranges[:, 0] >
                                                                         ranges[:, 1]):
                raise ShapeError("model ranges", f"finite [least, largest] pairs (2, {na})",
                                 "another shape or order")
        return cls(base, values["estimate"], values["std"], values["sigma"],
                   np.zeros((0, na)), values["rms"], float(condition), samples, chain,
                   base.friction, np.zeros(0, dtype=bool), information, ranges)


def identify(chain: ClosedChain, qa: np.ndarray, tau_a: np.ndarray, *,
             t: np.ndarray | None = None, dqa: np.ndarray | None = None,
             ddqa: np.ndarray | None = None, friction: bool = False,
             smoothing: float | str | None = None, base: BaseParameters | None = None,
             weights: str | np.ndarray = "auto",
             q_guess: np.ndarray | None = None,
             reversal_window: float | None = None) -> Identification:
    """Identify the base parameters from measured positions and actuator forces (WLS).

    Args:
        chain: the closed chain (its kinematics; its inertias are not used).
        qa: measured actuated positions, (N, na) [m or rad].
        tau_a: measured actuator forces, (N, na) [N or N m].
        t: sample times, (N,) [s], strictly increasing; needed when dqa, ddqa are not given.
        dqa, ddqa: actuated velocities and accelerations, (N, na), both or neither. Without
            them, a cubic smoothing spline of qa over t gives them (and replaces qa), and the
            first and last 10 % of the time span are left out of the fit.
        friction: identify viscous and Coulomb friction of the actuated joints too.
        smoothing: the spline's lam >= 0, or ``"gcv"``/None for generalized cross-validation
            (ignored when dqa, ddqa are given).
        base: the base parameters to identify (default :func:`noc.base_parameters` of the
            chain, with ``friction``).
        weights: ``"auto"`` (1 / sigma_j per joint from a first ordinary fit) or the weights
            1 / sigma of the equations, (na,) or (N, na), positive.
        q_guess: full configuration (nq,) to start the completion from (picks the assembly
            mode; default the chain's closed form, or continuation from ``q_reference``).
        reversal_window: the half-width [s] of the time left out of the fit around each
            velocity reversal of an actuated joint (a sign change of its velocity: the
            spline's, or dqa as given); needs t. Default (None): :data:`REVERSAL_WINDOW`
            (30 ms) when friction is identified with spline derivatives, where the Coulomb
            jump of the acceleration biases the spline's accelerations; otherwise 0.

    Returns:
        the :class:`Identification`.

    Raises:
        InvalidChain: ``chain`` is not a :class:`noc.ClosedChain`, or ``base`` is not one of
            its base parameter sets (other standard names or friction flag).
        ShapeError: wrong shapes; a NaN or inf (naming the sample); t not strictly increasing
            (naming the sample); too few samples (fewer than 3 equations per base parameter);
            bad smoothing or weights.
        ExcitationError: the data's base regressor is rank-deficient (naming the base
            parameters the data cannot see).
        NotConverged, SingularConfiguration: a sample's state (naming it).
    """
    prep = prepare(chain, qa, tau_a, t=t, dqa=dqa, ddqa=ddqa, friction=friction,
                   smoothing=smoothing, base=base, weights=weights, q_guess=q_guess,
                   reversal_window=reversal_window)
    return fitted(prep, np.ones(int(prep.used.sum()), dtype=bool))


@dataclass(frozen=True)
class Prepared:
    """What :func:`identify` fits (for the package's own use).

    The base regressor of the samples used, (m, na, b), their forces (m, na) and weights
    (m, na) or None, their states, and which of the N samples they are.
    """

    chain: ClosedChain
    base: BaseParameters
    Yb: np.ndarray
    tau: np.ndarray
    weights: np.ndarray | None
    states: tuple[np.ndarray, np.ndarray, np.ndarray]
    used: np.ndarray
    friction: bool


def fitted(prep: Prepared, keep: np.ndarray) -> Identification:
    """The identification of the used samples ``keep`` (m,) bool of a :class:`Prepared`."""
    estimate, std, sigma, residual, rms, condition, information = fit(
        prep.Yb[keep], prep.tau[keep], None if prep.weights is None else prep.weights[keep],
        prep.base.names)
    used = prep.used.copy()
    used[np.flatnonzero(prep.used)[~keep]] = False
    ranges = ranges_of(*(x[keep] for x in prep.states))
    return Identification(prep.base, estimate, std, sigma, residual, rms, condition,
                          int(keep.sum()), prep.chain, prep.friction, used, information, ranges)


def prepare(chain: ClosedChain, qa: np.ndarray, tau_a: np.ndarray, *, t, dqa, ddqa, friction,
            smoothing, base, weights, q_guess, reversal_window) -> Prepared:
    """The checks, derivatives and regressor of :func:`identify` (its arguments)."""
    check_chain(chain)
    na = chain.na
    qa = samples_of(qa, na, "qa")
    n = qa.shape[0]
    tau = samples_of(tau_a, na, "tau_a", n)
    times = None if t is None else times_of(t, n)
    if (dqa is None) != (ddqa is None):
        raise ShapeError("dqa, ddqa", "both given or both omitted",
                         "only " + ("dqa" if ddqa is None else "ddqa"))
    lam = check_smoothing(smoothing)
    window = check_window(reversal_window)
    base = base_parameters(chain, friction=friction) if base is None else \
        check_base(base, parameter_names(chain, friction=friction), friction)
    b = base.rank
    weights_b = weights_of(weights, n, na)
    need = math.ceil(EQUATIONS_PER_PARAMETER * b / na)
    if dqa is None:
        if times is None:
            raise ShapeError("t", "the sample times (N,) [s] when dqa and ddqa are not given "
                             "(the derivatives come from a smoothing spline over t)", None)
        if n < 5 or n * (1 - 2 * EDGE) < need:
            raise ShapeError("qa", f"at least {math.ceil(need / (1 - 2 * EDGE)) + 1} samples "
                             f"({EQUATIONS_PER_PARAMETER} equations per base parameter: {b} base"
                             f" parameters, {na} equations per sample, {EDGE:.0%} of the time "
                             "span left out at each end with spline derivatives)", f"{n} samples")
        qa, dqa_v, ddqa_v, used = spline_derivatives(times, qa, lam)
    else:
        dqa_v, ddqa_v = samples_of(dqa, na, "dqa", n), samples_of(ddqa, na, "ddqa", n)
        used = np.ones(n, dtype=bool)
    if window is None:
        window = REVERSAL_WINDOW if friction and dqa is None else 0.0
    if window > 0.0:
        if times is None:
            raise ShapeError("t", "the sample times (N,) [s] with reversal_window > 0", None)
        used = used & away_from_reversals(times, dqa_v, window)
    m = int(np.count_nonzero(used))
    if m < need:
        raise ShapeError("qa", f"at least {need} samples ({EQUATIONS_PER_PARAMETER} equations "
                         f"per base parameter: {b} base parameters, {na} equations per sample)",
                         f"{m} samples used" + (f" ({window:g} s around the velocity "
                         "reversals left out: reversal_window)" if window > 0.0 else ""))
    guess = None if q_guess is None else as_vector(q_guess, chain.nq, "q_guess")
    if guess is None and chain.completion is None:
        guess = chain.q_reference
    Y = regressor_batch(chain, qa, dqa_v, ddqa_v, guess, False, friction)[used]
    return Prepared(chain, base, np.ascontiguousarray(Y[..., base.independent]), tau[used],
                    None if weights_b is None else weights_b[used],
                    (qa[used], dqa_v[used], ddqa_v[used]), used, bool(friction))
