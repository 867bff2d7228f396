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
import scipy.linalg

from ..dynamics.samples import validated
from ..errors import ShapeError
from ..model.chain import ClosedChain, check_chain
from ..validation import as_float_array, as_vector, check_finite
from ._smoothing import EDGE, check_smoothing, spline_derivatives
from .base import BaseParameters, base_parameters
from .consistent import ConsistentEstimate, consistent_estimate
from .errors import ExcitationError
from .parameters import parameter_names
from .records import base_from_dict, base_to_dict, check_base
from .regressor import regressor_batch

__all__ = ["REVERSAL_WINDOW", "Identification", "away_from_reversals", "identify"]

#: The data's base regressor is rank-deficient when its smallest singular value (columns
#: scaled to unit norm) is below this fraction of its largest.
RANK_TOL = 1e-10

#: At least this many equations per base parameter.
EQUATIONS_PER_PARAMETER = 3

#: The half-width [s] left out around each velocity reversal of an actuated joint by default,
#: when friction is identified and the derivatives come from the smoothing spline: Coulomb
#: friction makes the acceleration jump there (by 2 f_c / m), which a spline cannot follow, so
#: its accelerations are biased within some tens of milliseconds of the reversal (measured on
#: the 3-PSP: 0.2-0.4 m/s^2 RMS within 30 ms of a reversal, 0.02-0.035 elsewhere).
REVERSAL_WINDOW = 0.03


def away_from_reversals(t: np.ndarray, dqa: np.ndarray, window: float) -> np.ndarray:
    """The samples farther than ``window`` [s] from every velocity reversal, (N,) bool.

    A reversal of joint j is a sign change of dqa_j between two samples (or a sample where it
    is exactly zero between nonzero ones); both samples around it count as the reversal.

    Args:
        t: strictly increasing times, (N,) [s].
        dqa: actuated velocities, (N, na).
        window: the half-width left out around each reversal [s], >= 0 (0: keep every sample).
    """
    keep = np.ones(len(t), dtype=bool)
    if window <= 0.0 or len(t) < 2:
        return keep
    sign = np.sign(dqa)
    changes = np.flatnonzero(np.any(sign[1:] != sign[:-1], axis=1))
    for k in changes:
        keep &= (t < t[k] - window) | (t > t[k + 1] + window)
    return keep


def _check_window(value: object) -> float | None:
    if value is None:
        return None
    if (isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating))
            or not math.isfinite(value) or value < 0.0):
        raise ShapeError("reversal_window", "None or a finite number of seconds >= 0",
                         repr(value))
    return float(value)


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

    def predict(self, qa: np.ndarray, dqa: np.ndarray, ddqa: np.ndarray, *,
                q_guess: np.ndarray | None = None) -> np.ndarray:
        """The actuator forces of the identified model, Y_b(qa, dqa, ddqa) estimate.

        Args:
            qa, dqa, ddqa: actuated positions, velocities, accelerations, (na,) or (N, na).
            q_guess: as in :func:`noc.inverse_dynamics`.

        Returns:
            tau_a, (na,) or (N, na) [N or N m], friction included if identified.
        """
        (qa_b, dqa_b, ddqa_b), single, guess = validated(
            self.chain, {"qa": qa, "dqa": dqa, "ddqa": ddqa}, q_guess)
        Y = regressor_batch(self.chain, qa_b, dqa_b, ddqa_b, guess, single, self.friction)
        tau = Y[..., self.base.independent] @ self.estimate
        return tau[0] if single else tau

    def consistent(self, chain: ClosedChain | None = None, *,
                   nominal: np.ndarray | None = None) -> ConsistentEstimate:
        """A physically consistent standard set with these base values (:mod:`.consistent`)."""
        return consistent_estimate(self, self.chain if chain is None else chain, nominal)

    def to_dict(self) -> dict:
        """A JSON-able dict: the base parameters' names, regrouping, estimate, std and fit."""
        return {**base_to_dict(self.base), "estimate": self.estimate.tolist(),
                "std": self.std.tolist(), "sigma": self.sigma.tolist(),
                "rms": self.rms.tolist(), "condition": float(self.condition),
                "samples": int(self.samples)}

    @classmethod
    def from_dict(cls, d: dict, chain: ClosedChain) -> Identification:
        """The identification of :meth:`to_dict`, on ``chain`` (of the same standard names).

        Raises:
            ShapeError: a key is missing or of the wrong shape or type.
            InvalidChain: the chain's standard parameters are not those of the dict.
        """
        check_chain(chain)
        base = base_from_dict(d, chain)
        b, na = base.rank, chain.na
        values = {}
        for key, size in (("estimate", b), ("std", b), ("sigma", na), ("rms", na)):
            values[key] = as_vector(_field(d, key), size, f"model {key}")
        condition = _field(d, "condition")
        samples = _field(d, "samples")
        if not isinstance(condition, (int, float)) or isinstance(condition, bool):
            raise ShapeError("model condition", "a number", repr(condition))
        if not isinstance(samples, int) or isinstance(samples, bool) or samples < 0:
            raise ShapeError("model samples", "an integer >= 0", repr(samples))
        return cls(base, values["estimate"], values["std"], values["sigma"],
                   np.zeros((0, na)), values["rms"], float(condition), samples, chain,
                   base.friction, np.zeros(0, dtype=bool))


def _field(d: dict, key: str) -> object:
    if not isinstance(d, dict) or key not in d:
        raise ShapeError("model", f'a dict with the key "{key}"', type(d).__name__
                         if not isinstance(d, dict) else f"keys {sorted(d)}")
    return d[key]


def _samples(x: object, na: int, name: str, n: int | None = None) -> np.ndarray:
    """A batch (N, na) of finite samples (a NaN or inf names its row)."""
    arr = as_float_array(x, name)
    expected = f"of shape (N, {na})" if n is None else f"of shape ({n}, {na})"
    if arr.ndim != 2 or arr.shape[1] != na or (n is not None and arr.shape[0] != n):
        raise ShapeError(name, expected + " (a batch of samples)", arr.shape)
    check_finite(arr, name, expected)
    return arr


def _times(t: object, n: int) -> np.ndarray:
    """Finite, strictly increasing times (n,) [s] (the first offending sample named)."""
    arr = as_float_array(t, "t")
    if arr.shape != (n,):
        raise ShapeError("t", f"of shape ({n},) (one time per sample)", arr.shape)
    check_finite(arr[:, None], "t", f"of shape ({n},)")
    steps = np.diff(arr)
    if np.any(~(steps > 0)):
        k = int(np.argmax(~(steps > 0))) + 1
        raise ShapeError("t", "strictly increasing", f"t = {arr[k]!r} after {arr[k - 1]!r}",
                         row=k)
    return arr


def _weights(weights: object, n: int, na: int) -> np.ndarray | None:
    """None for "auto", else the weights broadcast to (n, na) (positive, finite)."""
    if isinstance(weights, str) and weights == "auto":
        return None
    if isinstance(weights, str):
        raise ShapeError("weights", '"auto" or an array of shape (na,) or (N, na)', weights)
    w = as_float_array(weights, "weights")
    if w.shape not in ((na,), (n, na)):
        raise ShapeError("weights", f'"auto" or of shape ({na},) or ({n}, {na})', w.shape)
    if not np.all(np.isfinite(w)) or not np.all(w > 0):
        raise ShapeError("weights", "positive and finite (1 / sigma per equation)",
                         "a value <= 0, NaN or inf")
    return np.broadcast_to(w, (n, na))


def _solve(A: np.ndarray, y: np.ndarray, w: np.ndarray, names: list[str]):
    """The weighted least-squares x of A x = y: x, and (s, Vt, D) of the scaled SVD."""
    Aw = A * w[:, None]
    D = np.linalg.norm(Aw, axis=0)
    D[D == 0.0] = 1.0
    # the SVD of the small triangular factor: that of the tall matrix costs 10 times more
    Q, R = scipy.linalg.qr(Aw / D, mode="economic", check_finite=False)
    U, s, Vt = scipy.linalg.svd(R, check_finite=False)
    small = s <= RANK_TOL * s[0]
    if small.any():
        null = Vt[small]
        weight = np.sqrt(np.sum(null * null, axis=0))  # |projection of e_i on the null space|
        unseen = [names[i] for i in np.flatnonzero(weight > 1e-3)]
        raise ExcitationError(unseen, int(np.count_nonzero(~small)), len(names))
    x = (Vt.T @ ((U.T @ (Q.T @ (w * y))) / s)) / D
    return x, s, Vt, D


def fit(Yb: np.ndarray, tau: np.ndarray, weights: np.ndarray | None, names: list[str]):
    """Weighted least squares of tau (n, na) = Yb (n, na, b) x (see the module notes).

    Returns:
        estimate (b,), std (b,), sigma (na,), residual (n, na), rms (na,), condition.
    """
    n, na, b = Yb.shape
    A, y = Yb.reshape(n * na, b), tau.reshape(-1)
    dof_joint = n - b / na

    def sigmas(r: np.ndarray) -> np.ndarray:
        return np.sqrt(np.sum(r * r, axis=0) / dof_joint)

    if weights is None:  # Gautier's two passes: an ordinary fit gives each joint's sigma
        x, *_ = _solve(A, y, np.ones(n * na), names)
        sig = sigmas(tau - Yb @ x)
        scale = float(np.sqrt(np.mean(tau * tau, axis=0)).max())
        weights = np.broadcast_to(1.0 / np.maximum(sig, 1e-12 * scale + 1e-300), (n, na))
    w = np.ascontiguousarray(weights).reshape(-1)
    x, s, Vt, D = _solve(A, y, w, names)
    r = tau - Yb @ x
    wr = w * r.reshape(-1)
    s2 = float(wr @ wr) / (n * na - b)
    cov_diag = np.sum((Vt / s[:, None]) ** 2, axis=0) / (D * D) * s2
    return (x, np.sqrt(cov_diag), sigmas(r), r, np.sqrt(np.mean(r * r, axis=0)),
            float(s[0] / s[-1]))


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
    check_chain(chain)
    na = chain.na
    qa = _samples(qa, na, "qa")
    n = qa.shape[0]
    tau = _samples(tau_a, na, "tau_a", n)
    times = None if t is None else _times(t, n)
    if (dqa is None) != (ddqa is None):
        raise ShapeError("dqa, ddqa", "both given or both omitted",
                         "only " + ("dqa" if ddqa is None else "ddqa"))
    lam = check_smoothing(smoothing)
    window = _check_window(reversal_window)
    base = base_parameters(chain, friction=friction) if base is None else \
        check_base(base, parameter_names(chain, friction=friction), friction)
    b = base.rank
    weights_b = _weights(weights, n, na)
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
        dqa_v, ddqa_v = _samples(dqa, na, "dqa", n), _samples(ddqa, na, "ddqa", n)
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
    Yb = Y[..., base.independent]
    estimate, std, sigma, residual, rms, condition = fit(
        Yb, tau[used], None if weights_b is None else weights_b[used], base.names)
    return Identification(base, estimate, std, sigma, residual, rms, condition, m, chain,
                          bool(friction), used)
