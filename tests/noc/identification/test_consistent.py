"""Identification.consistent: a physically consistent standard set with the base values."""

import numpy as np
import pytest
from id_chains import CASES, rel, true_friction, true_parameters

import noc
from noc.identification.consistent import (
    log_cholesky_of,
    pseudo_inertia,
    theta_of_log_cholesky,
)

CHAINS = ["psp3-spherical", "psp3-platform", "psp3-floating", "fourbar", "fivebar-weld",
          "floating-rod"]


class Fit:
    """A noise-free (or noisy) identification of a chain with a consistent true set."""

    def __init__(self, name: str, noise: float = 0.0, n: int = 800):
        self.case = case = CASES[name]()
        self.chain = chain = case.chain
        self.friction, f = true_friction(chain)
        self.theta = np.concatenate([true_parameters(chain, 1), f])
        self.true_chain = noc.with_parameters(chain, self.theta)
        self.qa, self.dqa, self.ddqa = case.sample(n, duration=4.0)
        tau = noc.inverse_dynamics(self.true_chain, self.qa, self.dqa, self.ddqa,
                                   friction=self.friction, q_guess=case.guess)
        rng = np.random.default_rng(4)
        self.tau = tau + noise * rng.standard_normal(tau.shape)
        self.tau_true = tau
        self.result = noc.identify(chain, self.qa, self.tau, dqa=self.dqa, ddqa=self.ddqa,
                                   friction=True, q_guess=case.guess)


@pytest.fixture(scope="module", params=CHAINS)
def fit(request):
    return Fit(request.param)


def body_parameters(chain, theta):
    return theta[:10 * (chain.model.njoints - 1)].reshape(-1, 10)


def check_physical(chain, theta):
    """Masses > 0, pseudo-inertias positive definite, the triangle inequality (massive bodies);
    massless nominal bodies stay massless."""
    nominal = body_parameters(chain, noc.parameters(chain))
    bodies = body_parameters(chain, theta)
    massive = np.any(nominal != 0.0, axis=1)
    assert np.all(bodies[~massive] == 0.0)
    assert np.all(bodies[massive, 0] > 0.0)
    J = pseudo_inertia(bodies[massive])
    eig = np.linalg.eigvalsh(J)
    assert np.all(eig[:, 0] > 1e-12 * eig[:, -1])
    for th in bodies[massive]:
        # the inertia about the centre of mass: positive principal moments, triangle inequality
        m, c = th[0], th[1:4] / th[0]
        ixx, ixy, iyy, ixz, iyz, izz = th[4:]
        I_o = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        I_c = I_o - m * (c @ c * np.eye(3) - np.outer(c, c))
        p = np.linalg.eigvalsh(I_c)
        assert p[0] > 0.0
        assert p[0] + p[1] >= p[2] * (1 - 1e-12)


def test_noise_free_consistent_truth_is_matched(fit):
    ce = fit.result.consistent()
    check_physical(fit.chain, ce.theta)
    scale = np.sqrt((fit.result.base.regrouping ** 2) @ (np.abs(fit.theta) + 1e-3) ** 2)
    assert np.abs(ce.base_error).max() < 1e-8 * scale.max()
    assert np.all(np.abs(ce.base_error) <= ce.tolerance) and ce.ok and ce.mismatched == []
    assert rel(fit.result.base.base(ce.theta) - fit.result.estimate, ce.base_error) < 1e-12
    # an independent route: the consistent chain's inverse dynamics give the measured forces
    tau = noc.inverse_dynamics(ce.chain, fit.qa, fit.dqa, fit.ddqa, friction=ce.friction,
                               q_guess=fit.case.guess)
    assert rel(tau, fit.tau_true) < 1e-6
    # friction >= 0, and that of the truth (each friction coefficient is a base parameter)
    assert ce.friction is not None
    for j in fit.chain.actuated:
        assert ce.friction.viscous[j] == pytest.approx(fit.friction.viscous[j], rel=1e-6)
        assert ce.friction.coulomb[j] == pytest.approx(fit.friction.coulomb[j], rel=1e-6)
    assert rel(noc.parameters(ce.chain), ce.theta[:-2 * fit.chain.na]) < 1e-12


def test_the_pull_toward_the_nominal_set_decides_the_free_directions():
    fit = Fit("fourbar")
    own = fit.result.consistent()
    # pulled toward the truth instead: the same base values, the truth's free parameters
    towards = fit.result.consistent(nominal=fit.theta)
    assert towards.ok and own.ok
    assert rel(towards.theta, fit.theta) < 1e-3 < rel(own.theta, fit.theta)
    assert rel(fit.result.base.base(towards.theta), fit.result.base.base(own.theta)) < 1e-9
    with pytest.raises(noc.ShapeError, match="nominal"):
        fit.result.consistent(nominal=fit.theta[:5])
    # the inertial part only: friction pulled toward zero
    assert fit.result.consistent(nominal=fit.theta[:-2]).ok


def test_an_inconsistent_estimate_is_projected_and_reported():
    fit = Fit("psp3-spherical")
    res = fit.result
    k = res.base.names.index("b1.m")  # the platform's mass alone
    estimate = res.estimate.copy()
    estimate[k] = -0.5  # a negative mass: no consistent set has it
    planted = noc.Identification(res.base, estimate, res.std, res.sigma, res.residual, res.rms,
                                 res.condition, res.samples, res.chain, res.friction, res.used)
    ce = planted.consistent()
    check_physical(fit.chain, ce.theta)  # projected: still consistent
    assert not ce.ok and "b1.m" in ce.mismatched
    assert ce.base_error[k] > 0.5
    assert ce.theta[res.base.standard_names.index("b1.m")] > 0.0
    # the honest estimate is accepted
    assert res.consistent().ok


def test_noisy_estimate_is_matched_within_its_uncertainty():
    fit = Fit("psp3-floating", noise=0.05, n=1500)
    ce = fit.result.consistent()
    check_physical(fit.chain, ce.theta)
    assert ce.ok
    assert np.all(np.abs(ce.base_error) <= 3 * fit.result.std + 1e-6 * np.abs(
        fit.result.estimate).max())


def test_log_cholesky_round_trip_and_jacobian():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(4, 10)) * 0.3
    theta, dtheta = theta_of_log_cholesky(x)
    J = pseudo_inertia(theta)
    assert np.all(np.linalg.eigvalsh(J)[:, 0] > 0.0)
    assert np.abs(log_cholesky_of(J) - x).max() < 1e-12
    h = 1e-6
    for k in range(10):
        e = np.zeros(10)
        e[k] = h
        fd = (theta_of_log_cholesky(x + e)[0] - theta_of_log_cholesky(x - e)[0]) / (2 * h)
        assert np.abs(dtheta[:, :, k] - fd).max() < 1e-8 * max(1.0, np.abs(fd).max())


def test_the_prior_weight_decides_how_far_the_nominal_pulls():
    """prior=0: the data alone (consistent, maybe on the boundary); a heavy prior: pulled to
    the nominal set,
    off the data; a bad weight is refused. The distance is the base error in the data's
    metric, e^T Sigma_b^-1 e, computed here by an independent route."""
    fit = Fit("psp3-floating", noise=0.05, n=1500)
    res = fit.result
    free = res.consistent(prior=0.0)
    # without the prior's barrier a body the data barely see may reach the boundary of the
    # consistent set (a degenerate but physical body: J semidefinite)
    bodies = body_parameters(fit.chain, free.theta)
    massive = np.any(body_parameters(fit.chain, noc.parameters(fit.chain)) != 0.0, axis=1)
    eig = np.linalg.eigvalsh(pseudo_inertia(bodies[massive]))
    assert np.all(bodies[massive, 0] > 0) and np.all(eig[:, 0] >= -1e-12 * eig[:, -1])
    default, heavy = res.consistent(), res.consistent(prior=1e3)
    assert max(free.distance, default.distance) < heavy.distance
    nominal = res.base.base(noc.parameters(fit.chain, friction=noc.Friction()))
    assert np.linalg.norm(res.base.base(heavy.theta) - nominal) < \
        np.linalg.norm(res.base.base(default.theta) - nominal)
    e = res.base.base(default.theta) - res.estimate
    assert default.distance == pytest.approx(np.sqrt(e @ np.linalg.solve(res.covariance, e)),
                                             rel=1e-3)  # the covariance floor aside
    for bad in (-1.0, float("nan"), "x", True):
        with pytest.raises(noc.ShapeError, match="prior"):
            res.consistent(prior=bad)
