"""The identification's information matrix, prediction standard deviations (their coverage),
the weak-excitation and extrapolation reports, and the model dict that keeps them (issue 25)."""

import json

import numpy as np
import pytest
from id_chains import CASES, rel, true_friction, true_parameters

import noc
from noc.identification.uncertainty import WEAK_CONDITION, extrapolation, ranges_of


class Problem:
    """The four-bar with a true set, exact derivatives and Gaussian force noise of known sigma."""

    def __init__(self, n=160, amplitude=0.8, rich=True):
        self.case = case = CASES["fourbar"]()
        self.chain = case.chain
        self.friction, f = true_friction(self.chain)
        self.theta = np.concatenate([true_parameters(self.chain, 2), f])
        self.true_chain = noc.with_parameters(self.chain, self.theta)
        t = np.linspace(0.0, 2.0, n)
        self.qa, self.dqa, self.ddqa = self.motion(t, amplitude, rich)
        self.tau = self.forces(self.qa, self.dqa, self.ddqa)
        self.base = noc.base_parameters(self.chain, friction=True)

    @staticmethod
    def motion(t, amplitude=0.8, rich=True):
        """The crank at 0.3 rad + A sin(w t) (+ 0.5 sin(3.1 w t + 1) if rich), (N, 1) each."""
        w = 2 * np.pi * 1.5
        parts = [(amplitude, w, 0.0)] + ([(0.5, 3.1 * w, 1.0)] if rich else [])
        qa = 0.3 + sum(a * np.sin(f * t + p) for a, f, p in parts)
        dqa = sum(a * f * np.cos(f * t + p) for a, f, p in parts)
        ddqa = sum(-a * f * f * np.sin(f * t + p) for a, f, p in parts)
        return qa[:, None], dqa[:, None], ddqa[:, None]

    def forces(self, qa, dqa, ddqa):
        return noc.inverse_dynamics(self.true_chain, qa, dqa, ddqa, friction=self.friction,
                                    q_guess=self.case.guess)

    def identify(self, tau, **kw):
        return noc.identify(self.chain, self.qa, tau, dqa=self.dqa, ddqa=self.ddqa,
                            friction=True, base=self.base, q_guess=self.case.guess, **kw)


@pytest.fixture(scope="module")
def problem():
    return Problem()


def test_information_is_the_weighted_gram_matrix_over_the_residual_variance(problem):
    rng = np.random.default_rng(1)
    sigma = 0.05
    w = np.full(problem.chain.na, 1 / sigma)
    res = problem.identify(problem.tau + sigma * rng.standard_normal(problem.tau.shape),
                           weights=w)
    # an independent route: the regressor, its base columns, weighted, and the residual
    Y = noc.regressor(problem.chain, problem.qa, problem.dqa, problem.ddqa, friction=True,
                      q_guess=problem.case.guess)
    A = (problem.base.regressor(Y) * w[None, :, None]).reshape(-1, problem.base.rank)
    r = (res.residual * w).reshape(-1)
    s2 = r @ r / (A.shape[0] - A.shape[1])
    info = A.T @ A / s2
    assert rel(res.information, info) < 1e-9
    assert rel(res.covariance, np.linalg.inv(info)) < 1e-8
    assert rel(np.sqrt(np.diag(res.covariance)), res.std) < 1e-9
    # the scaled condition number is the weighted regressor's (columns of unit norm)
    from noc.identification.uncertainty import scaled_condition

    assert scaled_condition(res.information) == pytest.approx(res.condition, rel=1e-7)
    # planted fault: a covariance from the unweighted regressor is not it
    assert rel(res.covariance, np.linalg.inv(A.T @ A / (w[0] ** 2) / s2)) > 1e-3


def test_prediction_std_covers_the_true_error_at_its_nominal_rate(problem):
    """200 repetitions of the experiment (new noise each): the 1-sigma and 2-sigma intervals
    of a prediction at a new state contain the true force at 68.3 % and 95.4 %, within a
    3-sigma binomial tolerance; a planted std of half the size fails."""
    rng = np.random.default_rng(7)
    new = problem.motion(np.array([0.37, 1.13]))  # states not among those fitted
    true = problem.forces(*new)
    z, z_consistent = [], []
    reps = 200
    for k in range(reps):
        tau = problem.tau + 0.05 * rng.standard_normal(problem.tau.shape)
        res = problem.identify(tau)
        pred, std = res.predict(*new, q_guess=problem.case.guess, return_std=True)
        assert pred.shape == std.shape == true.shape
        z.append(((pred - true) / std).reshape(-1))
        if k < 60:  # the consistent model's (linearised) std, on fewer repetitions
            ce = res.consistent()
            p2, s2 = ce.predict(*new, q_guess=problem.case.guess, return_std=True)
            z_consistent.append(((p2 - true) / s2).reshape(-1))
    z = np.abs(np.concatenate(z))
    for level, rate in ((1.0, 0.6827), (2.0, 0.9545)):
        tol = 3 * np.sqrt(rate * (1 - rate) / len(z))
        assert abs(np.mean(z < level) - rate) < tol, (level, np.mean(z < level))
    assert abs(np.mean(z < 0.5) - 0.6827) > 0.15  # planted: half the std
    zc = np.abs(np.concatenate(z_consistent))
    tol = 3 * np.sqrt(0.6827 * 0.3173 / len(zc))
    assert abs(np.mean(zc < 1.0) - 0.6827) < tol, np.mean(zc < 1.0)


def test_single_sample_prediction_and_its_std(problem):
    res = problem.identify(problem.tau + 0.01)
    tau, std = res.predict(problem.qa[5], problem.dqa[5], problem.ddqa[5],
                           q_guess=problem.case.guess, return_std=True)
    batch, bstd = res.predict(problem.qa[:6], problem.dqa[:6], problem.ddqa[:6],
                              q_guess=problem.case.guess, return_std=True)
    assert tau.shape == std.shape == (problem.chain.na,)
    assert rel(tau, batch[5]) < 1e-12 and rel(std, bstd[5]) < 1e-12
    # the std is that of the explicit Y_b Sigma Y_b^T
    Y = problem.base.regressor(noc.regressor(problem.chain, problem.qa[5], problem.dqa[5],
                                             problem.ddqa[5], friction=True,
                                             q_guess=problem.case.guess))
    assert rel(std, np.sqrt(np.diag(Y @ res.covariance @ Y.T))) < 1e-9


def test_weak_excitation_is_reported_on_weak_data_only():
    weak = Problem(amplitude=0.4, rich=False)  # one small sinusoid
    res = weak.identify(weak.tau + 1e-2 * np.random.default_rng(0).standard_normal(
        weak.tau.shape))
    assert res.condition > WEAK_CONDITION
    text = res.weak_excitation()
    assert text.startswith("weak excitation: the condition number of the column-scaled base "
                           f"regressor is {res.condition:.3g} (above 1000)")
    assert "least-determined combinations are [" in text
    assert any(name in text for name in weak.base.names)
    strong = Problem()
    good = strong.identify(strong.tau + 1e-2 * np.random.default_rng(0).standard_normal(
        strong.tau.shape))
    assert good.condition < WEAK_CONDITION and good.weak_excitation() is None
    # the threshold decides: planted, a threshold below the good data's condition warns
    assert good.weak_excitation(threshold=good.condition / 2) is not None


def test_extrapolation_says_where_and_by_how_much():
    ranges = ranges_of(np.array([[0.0], [1.0]]), np.array([[-2.0], [2.0]]),
                       np.array([[-5.0], [5.0]]))
    assert ranges.shape == (3, 2, 1)
    inside = extrapolation(ranges, ["j"], np.array([[0.5]]), np.array([[1.0]]),
                           np.array([[0.0]]))
    assert inside == []
    out = extrapolation(ranges, ["j"], np.array([[0.5], [1.5]]), np.array([[0.0], [-3.0]]),
                        np.array([[0.0], [0.0]]), units=["m"])
    assert out == ["j position up to 1.5 m, 0.5 m above the identified range [0, 1] m (50% "
                   "of its span), at 1 of 2 samples",
                   "j velocity down to -3 m/s, 1 m/s below the identified range [-2, 2] m/s "
                   "(25% of its span), at 1 of 2 samples"]


def test_identification_keeps_its_ranges_and_checks_a_new_motion(problem):
    res = problem.identify(problem.tau)
    assert rel(res.ranges[0], np.stack([problem.qa.min(0), problem.qa.max(0)])) == 0.0
    assert res.extrapolation(problem.qa, problem.dqa, problem.ddqa) == []
    far = res.extrapolation(problem.qa, 2 * problem.dqa, problem.ddqa)
    assert len(far) == 1 and far[0].startswith("crank velocity up to")


def test_model_dict_keeps_the_information_and_the_ranges_and_reads_old_ones(problem):
    res = problem.identify(problem.tau + 0.02 * np.random.default_rng(3).standard_normal(
        problem.tau.shape))
    d = json.loads(json.dumps(res.to_dict()))
    back = noc.Identification.from_dict(d, problem.chain)
    assert back.full_covariance and rel(back.information, res.information) < 1e-15
    assert rel(back.covariance, res.covariance) < 1e-12
    assert rel(back.ranges, res.ranges) == 0.0
    assert back.weak_excitation() == res.weak_excitation()
    # an old dict (no information, no ranges) still reads, with what it lacks
    old = {k: v for k, v in d.items() if k not in ("information", "ranges")}
    legacy = noc.Identification.from_dict(old, problem.chain)
    assert not legacy.full_covariance and legacy.ranges is None
    assert rel(legacy.covariance, np.diag(res.std ** 2)) < 1e-15
    assert legacy.extrapolation(problem.qa, 3 * problem.dqa, problem.ddqa) == []
    _, std = legacy.predict(problem.qa[:3], problem.dqa[:3], problem.ddqa[:3],
                            q_guess=problem.case.guess, return_std=True)
    assert np.all(std > 0)
    # bad entries are refused, naming the field
    for key, value, match in (("information", [[1.0]], "model information"),
                              ("ranges", {"position": [[0.0], [1.0]]}, "model ranges")):
        with pytest.raises(noc.ShapeError, match=match):
            noc.Identification.from_dict({**d, key: value}, problem.chain)
    bad = np.array(d["information"])
    bad[0, 0] = -abs(bad[0, 0])
    with pytest.raises(noc.ShapeError, match="positive definite"):
        noc.Identification.from_dict({**d, "information": bad.tolist()}, problem.chain)
