"""A physically consistent standard parameter set with given base values.

A body's ten parameters are physically consistent when they are those of a positive mass
distribution: its pseudo-inertia

    J = [[Sigma, h], [h^T, m]],  Sigma = tr(I) / 2 1 - I (the second moments about the body
                                 frame's origin), h = m c,

is positive definite (Wensing, Kim, Slotine 2017): m > 0, I positive definite and the triangle
inequality of its principal moments. The log-Cholesky parameterisation (Rucker, Wensing 2022)
writes every such J as J = U U^T with

    U = e^alpha [[e^d1, s12, s13, t1], [0, e^d2, s23, t2], [0, 0, e^d3, t3], [0, 0, 0, 1]]

for any ten real numbers (alpha, d1, d2, d3, s12, s23, s13, t1, t2, t3), so an unconstrained
least-squares problem over them only visits consistent sets. Friction coefficients are the
squares of their variables (>= 0). The problem, solved by ``scipy.optimize.least_squares``
(Levenberg-Marquardt, with the exact Jacobian), is the fit in the data's own metric,

    min  e(x)^T Sigma_b^-1 e(x)  +  mu^2 |(x - x_0) / u|^2,   e(x) = R theta(x) - theta_b_hat

with Sigma_b^-1 the information matrix of the estimate (the weighted base regressor's Gram
matrix over the residual variance, :attr:`noc.Identification.information`): to second order,
the weighted least-squares residual of the data themselves. Strongly correlated base
estimates (a weak excitation) are moved together, along the directions the data leave open,
and not each within its own standard deviation, which would leave the data far behind. The
covariance gets a floor of (1e-6 of each base parameter's natural scale)^2 on its diagonal, so
that noise-free data do not make the weights infinite. An identification without the
information matrix (an older model file) uses diag(std^-2), the old metric.

The second term is the **prior** toward x_0, the log-Cholesky parameters of the nominal set
(the chain's own by default; a nominal body on the boundary of the consistent set, such as a
point mass or a planar body, is first made definite by a small sphere of 1e-3 of its mass),
with the weight mu (``prior``, default :data:`PRIOR` = 1e-2): a deviation of one unit u of a
coordinate costs as much as mu standard deviations of the data, so the prior decides only the
directions the data do not determine (a Gaussian prior of standard deviation u / mu per
coordinate). The units u are 1 for alpha and d (logarithms: a factor e) and the chain's radius
of gyration l for s and t [m]; the friction coefficients are pulled towards their nominal
values in units of max(|nominal|, estimate, 1e-3). In the pseudo-inertia's log-Cholesky
coordinates the pull is also a barrier: a body cannot collapse onto the boundary.
``prior=0`` drops the term and the barrier with it: a body the data barely see may then
drift to the boundary of the consistent set (a degenerate but physical body) and the fit
stall there, a little farther from the data than with the default weight.

The covariance of the consistent set's base values (:attr:`ConsistentEstimate.covariance`)
is that of the linearised problem at the solution (Laplace): with G = d(R theta)/dx and H the
Gauss-Newton Hessian of both terms, G H^-1 G^T. Where the data determine everything it is
Sigma_b; along the directions they leave open, the prior and the parametrisation bound it.
:meth:`ConsistentEstimate.predict` gives the forces with their standard deviations.
A base parameter's natural scale is |R_b c| with c the nominal scales of the standard
parameters (max(m, 1e-2 m_total) for a mass, times l for a first moment, l^2 for an inertia).

Bodies massless in the nominal set (all ten parameters zero: a spherical joint's intermediate
links, a collar) stay exactly massless, a degenerate but physical body; give a nominal with a
small mass on such a body to let it carry one.

When the base estimate is itself not consistent (a negative mass, say), the result is its
projection: consistent, with the base error reported (:attr:`ConsistentEstimate.mismatched`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from scipy.optimize import least_squares

from ..dynamics.friction import Friction
from ..dynamics.samples import validated
from ..errors import InvalidChain, ShapeError
from ..model.chain import ClosedChain, check_chain
from ..validation import as_float_array
from .base import BaseParameters
from .parameters import friction_of, n_inertial, parameter_names, parameters, with_parameters
from .records import check_base
from .regressor import regressor_batch
from .uncertainty import covariance_factor, prediction_std

__all__ = ["PRIOR", "ConsistentEstimate", "Identified", "consistent_estimate", "pseudo_inertia",
           "theta_of_log_cholesky"]


class Identified(Protocol):
    """What the consistent set reads of an identification (:class:`noc.Identification` is one).

    Attributes:
        base: the base parameters identified.
        estimate: their estimate, (nb,).
        std: its standard deviations, (nb,).
        information: the inverse of its covariance, (nb, nb), or None (then diag(std^-2)).
    """

    base: BaseParameters
    estimate: np.ndarray
    std: np.ndarray
    information: np.ndarray | None

#: The default weight mu of the prior toward the nominal set (see the module notes).
PRIOR = 1e-2
#: the base residuals' weights are at most 1 / (this fraction of their natural scale)
_FLOOR = 1e-6
#: base errors within 3 std plus this fraction of max(|theta_b|, 1e-3 max |theta_b|) are ok
OK_RTOL = 1e-6
# theta (m, mx, my, mz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz) as rows over the 16 entries of J
_THETA_OF_J = np.zeros((10, 16))
for _row, _terms in enumerate(([(3, 3, 1)], [(0, 3, 1)], [(1, 3, 1)], [(2, 3, 1)],
                               [(1, 1, 1), (2, 2, 1)], [(0, 1, -1)], [(0, 0, 1), (2, 2, 1)],
                               [(0, 2, -1)], [(1, 2, -1)], [(0, 0, 1), (1, 1, 1)])):
    for _i, _j, _c in _terms:
        _THETA_OF_J[_row, 4 * _i + _j] = _c


@dataclass(frozen=True)
class ConsistentEstimate:
    """A physically consistent standard parameter set and how well it matches the base values.

    Attributes:
        theta: the standard parameters, (p,) (friction last if identified).
        friction: the friction coefficients as a :class:`noc.Friction`, or None.
        base_error: regrouping @ theta - estimate, (b,).
        chain: ``noc.with_parameters(chain, theta)``.
        tolerance: the base error accepted per base parameter, (b,): 3 std plus 1e-6 of the
            base value's scale.
        mismatched: names of the base parameters whose error exceeds the tolerance (the base
            estimate is not consistent there: the set is its projection, not a match).
        distance: the Mahalanobis distance of the base error in the data's metric,
            sqrt(e^T Sigma_b^-1 e) (about sqrt(b) or less when the estimate's own noise is all
            that separates them).
        covariance: the covariance of the set's base values, (b, b) (the module notes).
        base: the base parameters (for :meth:`predict`).
    """

    theta: np.ndarray
    friction: Friction | None
    base_error: np.ndarray
    chain: ClosedChain = field(repr=False, compare=False)
    tolerance: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]
    mismatched: list[str] = field(default_factory=list)
    distance: float = math.nan
    covariance: np.ndarray | None = field(default=None, repr=False, compare=False)
    base: BaseParameters | None = field(default=None, repr=False, compare=False)

    @property
    def ok(self) -> bool:
        """Whether every base value is matched within its tolerance."""
        return not self.mismatched

    def predict(self, qa: np.ndarray, dqa: np.ndarray, ddqa: np.ndarray, *,
                q_guess: np.ndarray | None = None, return_std: bool = False
                ) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
        """The actuator forces of the consistent set, friction included, Y_b R theta.

        Equal to ``noc.inverse_dynamics(self.chain, ..., friction=self.friction)``.

        Args:
            qa, dqa, ddqa: actuated positions, velocities, accelerations, (na,) or (N, na).
            q_guess: as in :func:`noc.inverse_dynamics`.
            return_std: also return each force's standard deviation,
                sqrt(diag(Y_b C Y_b^T)) with C = :attr:`covariance`.

        Returns:
            tau_a, (na,) or (N, na) [N or N m]; with ``return_std``, (tau_a, std).

        Raises:
            InvalidChain: the estimate was made without its base parameters.
        """
        if self.base is None or self.covariance is None:
            raise InvalidChain("this ConsistentEstimate has no base parameters or covariance; "
                               "make it with noc.Identification.consistent")
        (qa_b, dqa_b, ddqa_b), single, guess = validated(
            self.chain, {"qa": qa, "dqa": dqa, "ddqa": ddqa}, q_guess)
        Yb = regressor_batch(self.chain, qa_b, dqa_b, ddqa_b, guess, single,
                             self.base.friction)[..., self.base.independent]
        tau = Yb @ (self.base.regrouping @ self.theta)
        if not return_std:
            return tau[0] if single else tau
        w, V = np.linalg.eigh(0.5 * (self.covariance + self.covariance.T))
        std = prediction_std(Yb, V * np.sqrt(np.maximum(w, 0.0)))
        return (tau[0], std[0]) if single else (tau, std)


def pseudo_inertia(theta: np.ndarray) -> np.ndarray:
    """The pseudo-inertias J (n, 4, 4) of standard parameters (n, 10)."""
    theta = np.atleast_2d(theta)
    m, h = theta[:, 0], theta[:, 1:4]
    ixx, ixy, iyy, ixz, iyz, izz = theta[:, 4:10].T
    inertia = np.stack([np.stack([ixx, ixy, ixz], -1), np.stack([ixy, iyy, iyz], -1),
                        np.stack([ixz, iyz, izz], -1)], -2)
    J = np.zeros((len(theta), 4, 4))
    J[:, :3, :3] = 0.5 * np.trace(inertia, axis1=1, axis2=2)[:, None, None] * np.eye(3) - inertia
    J[:, :3, 3] = J[:, 3, :3] = h
    J[:, 3, 3] = m
    return J


def _factor(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """U (n, 4, 4) of log-Cholesky parameters x (n, 10), and dU/dx (n, 10, 4, 4)."""
    n = len(x)
    ea = np.exp(x[:, 0])
    ed = np.exp(x[:, 1:4])
    V = np.zeros((n, 4, 4))
    V[:, [0, 1, 2], [0, 1, 2]] = ed
    V[:, 0, 1], V[:, 1, 2], V[:, 0, 2] = x[:, 4], x[:, 5], x[:, 6]
    V[:, :3, 3] = x[:, 7:10]
    V[:, 3, 3] = 1.0
    U = ea[:, None, None] * V
    dU = np.zeros((n, 10, 4, 4))
    dU[:, 0] = U
    for k in range(3):
        dU[:, 1 + k, k, k] = ea * ed[:, k]
        dU[:, 7 + k, k, 3] = ea
    dU[:, 4, 0, 1] = dU[:, 5, 1, 2] = dU[:, 6, 0, 2] = ea
    return U, dU


def theta_of_log_cholesky(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Standard parameters (n, 10) of log-Cholesky parameters x (n, 10), and d theta / dx."""
    U, dU = _factor(x)
    J = U @ U.transpose(0, 2, 1)
    dJ = dU @ U[:, None].transpose(0, 1, 3, 2)
    dJ = dJ + dJ.transpose(0, 1, 3, 2)
    theta = J.reshape(len(x), 16) @ _THETA_OF_J.T
    dtheta = dJ.reshape(len(x), 10, 16) @ _THETA_OF_J.T  # (n, k, 10): d theta / d x_k
    return theta, dtheta.transpose(0, 2, 1)


def log_cholesky_of(J: np.ndarray) -> np.ndarray:
    """Log-Cholesky parameters (n, 10) of positive-definite pseudo-inertias J (n, 4, 4)."""
    flip = np.eye(4)[::-1]
    L = np.linalg.cholesky(flip @ J @ flip)
    U = flip @ L @ flip  # upper triangular, U U^T = J
    ea = U[:, 3, 3]
    x = np.empty((len(J), 10))
    x[:, 0] = np.log(ea)
    x[:, 1:4] = np.log(U[:, [0, 1, 2], [0, 1, 2]] / ea[:, None])
    x[:, 4], x[:, 5], x[:, 6] = U[:, 0, 1] / ea, U[:, 1, 2] / ea, U[:, 0, 2] / ea
    x[:, 7:10] = U[:, :3, 3] / ea[:, None]
    return x


def _whitening(ident: Identified, floor: np.ndarray) -> np.ndarray:
    """W (b, b) with |W e|^2 = e^T (Sigma_b + diag(floor^2))^-1 e (the data's metric)."""
    info = getattr(ident, "information", None)
    if info is None:
        cov = np.diag(np.asarray(ident.std, dtype=float) ** 2)
    else:
        F = covariance_factor(info)
        cov = F @ F.T
    cov = 0.5 * (cov + cov.T) + np.diag(floor ** 2)
    d = np.sqrt(np.diag(cov))
    w, V = np.linalg.eigh(cov / np.outer(d, d))
    return (V / np.sqrt(np.maximum(w, 1e-300))).T / d


def consistent_estimate(ident: Identified, chain: ClosedChain,
                        nominal: np.ndarray | None, prior: float = PRIOR
                        ) -> ConsistentEstimate:
    """The consistent set of :meth:`noc.Identification.consistent` (see the module notes).

    Args:
        ident: the identification.
        chain: the chain whose parameters are sought (the identification's standard names).
        nominal: the standard parameters to pull towards, (p,) (or the p - 2 na inertial ones
            with friction: the friction then pulled towards 0); default the chain's own.
        prior: the prior's weight mu >= 0 (0: no prior).

    Raises:
        InvalidChain: the chain's standard parameters are not those identified.
        ShapeError: nominal of the wrong shape or not finite; prior not a number >= 0.
    """
    check_chain(chain)
    if (isinstance(prior, bool) or not isinstance(prior, (int, float, np.integer, np.floating))
            or not math.isfinite(prior) or prior < 0.0):
        raise ShapeError("prior", "a finite number >= 0 (the weight of the pull toward the "
                         "nominal set; 0 for none)", repr(prior))
    mu = float(prior)
    base = ident.base
    names = parameter_names(chain, friction=base.friction)
    check_base(base, names, base.friction)
    p, pin_ = len(names), n_inertial(chain)
    nb = pin_ // 10
    if nominal is None:
        nominal = parameters(chain, friction=Friction() if base.friction else None)
    else:
        nominal = as_float_array(nominal, "nominal")
        if base.friction and nominal.shape == (pin_,):
            nominal = np.concatenate([nominal, np.zeros(p - pin_)])
        if nominal.shape != (p,) or not np.all(np.isfinite(nominal)):
            raise ShapeError("nominal", f"finite, of shape ({p},)", nominal.shape)
    est = ident.estimate
    R = base.regrouping
    body = nominal[:pin_].reshape(nb, 10)
    free = np.flatnonzero(np.any(body != 0.0, axis=1))  # massless bodies stay massless
    nfree = len(free)
    masses = body[:, 0]
    total = float(np.sum(np.abs(masses))) or 1.0
    J_nom = pseudo_inertia(body[free])
    second = float(np.sum(np.trace(J_nom[:, :3, :3], axis1=1, axis2=2)))
    length = max(math.sqrt(max(second, 0.0) / total), 1e-3)
    c_m = np.maximum(np.abs(masses[free]), 1e-2 * total)
    # the target and the start: the nominal pseudo-inertias, those on the boundary of the
    # consistent set (not definite) made definite by a small sphere
    reg = 1e-3 * c_m[:, None, None] * np.diag([length**2, length**2, length**2, 1.0])
    eig = np.linalg.eigvalsh(J_nom)
    boundary = eig[:, 0] <= 1e-9 * eig[:, -1]  # point masses, planar bodies, inconsistent ones
    J0 = J_nom.copy()
    J0[boundary] += reg[boundary]
    bad = np.linalg.eigvalsh(J0)[:, 0] <= 0.0
    J0[bad] = reg[bad]  # an inconsistent nominal body: the small sphere alone
    x0_body = log_cholesky_of(J0)
    nf = p - pin_
    f0 = nominal[pin_:]
    c_f = np.maximum(np.abs(f0), 1e-3)
    # x = [log-Cholesky parameters of the free bodies; sqrt of the friction coefficients]
    # friction starts from its base estimate where it is a base parameter of its own
    f_start = np.maximum(f0, 0.0)
    for i, j in enumerate(base.independent):
        if j >= pin_ and np.count_nonzero(R[i]) == 1:
            f_start[j - pin_] = max(float(est[i]), 0.0)
    c_f = np.maximum(c_f, f_start)
    x0 = np.concatenate([x0_body.reshape(-1), np.sqrt(np.maximum(f_start, 1e-6 * c_f))])
    x_unit = np.concatenate([np.tile([1.0, 1.0, 1.0, 1.0] + [length] * 6, nfree), c_f])
    # each base parameter's natural scale, from the scales of the standard ones it combines
    c_all = np.ones(p)
    c_all[(10 * free[:, None] + np.arange(10)).reshape(-1)] = np.column_stack(
        [c_m, *(c_m * length,) * 3, *(c_m * length**2,) * 6]).reshape(-1)
    c_all[pin_:] = c_f
    scale_b = np.sqrt((R * R) @ (c_all * c_all))
    W = _whitening(ident, _FLOOR * scale_b)
    cols = np.concatenate([(10 * free[:, None] + np.arange(10)).reshape(-1),
                           np.arange(pin_, p)])  # the standard columns of the free entries
    Rf = R[:, cols]
    Rb = Rf[:, :10 * nfree].reshape(len(est), nfree, 10)
    nx = 10 * nfree + nf

    def theta_of(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        th, dth = theta_of_log_cholesky(x[:10 * nfree].reshape(nfree, 10))
        return np.concatenate([th.reshape(-1), x[10 * nfree:] ** 2]), dth

    def regulariser(x: np.ndarray) -> np.ndarray:
        r = (x - x0) / x_unit
        r[10 * nfree:] = (x[10 * nfree:] ** 2 - f0) / c_f
        return mu * r

    def residual(x: np.ndarray) -> np.ndarray:
        return np.concatenate([W @ (Rf @ theta_of(x)[0] - est), regulariser(x)])

    def jacobian(x: np.ndarray, whiten: bool = True) -> np.ndarray:
        dth = theta_of(x)[1]  # (nfree, 10, 10)
        y = x[10 * nfree:]
        out = np.zeros((len(est) + nx, nx))
        out[:len(est), :10 * nfree] = np.einsum("bki,kij->bkj", Rb, dth).reshape(len(est), -1)
        out[:len(est), 10 * nfree:] = Rf[:, 10 * nfree:] * (2.0 * y)
        if whiten:
            out[:len(est)] = W @ out[:len(est)]
        diag = 1.0 / x_unit
        diag[10 * nfree:] = 2.0 * y / c_f
        out[len(est) + np.arange(nx), np.arange(nx)] = mu * diag
        return out

    with np.errstate(over="ignore", under="ignore"):
        sol = least_squares(residual, x0, jac=jacobian, method="lm",
                            ftol=1e-8, xtol=1e-10, gtol=1e-10, max_nfev=20 * (nx + 1))
    theta = np.zeros(p)
    theta[cols] = theta_of(sol.x)[0]
    error = R @ theta - est
    tolerance = 3.0 * ident.std + OK_RTOL * scale_b
    mismatched = [base.names[i] for i in np.flatnonzero(np.abs(error) > tolerance)]
    friction = friction_of(chain, theta[pin_:]) if base.friction else None
    # the linearised covariance of the base values at the solution: G H^-1 G^T (Laplace)
    _, sv, Vt = np.linalg.svd(jacobian(sol.x), full_matrices=False)
    keep = sv > 1e-12 * sv[0]
    half = jacobian(sol.x, whiten=False)[:len(est)] @ (Vt[keep].T / sv[keep])
    return ConsistentEstimate(theta, friction, error, with_parameters(chain, theta), tolerance,
                              mismatched, float(np.linalg.norm(W @ error)), half @ half.T,
                              base)
