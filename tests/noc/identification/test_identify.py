"""noc.identify: noise-free recovery, spline derivatives, noise, Monte Carlo, model files."""

import json

import numpy as np
import pytest
from id_chains import CASES, rel, true_friction, true_parameters

import noc
from noc.identification._smoothing import noise_level, smoothing_spline

CHAINS = ["psp3-spherical", "psp3-platform", "psp3-floating", "fourbar", "fivebar-weld",
          "floating-rod"]


class Experiment:
    """A chain, its base parameters (with friction), a true set and its forces on a motion."""

    def __init__(self, name: str, n: int = 1500, duration: float = 4.0, seed: int = 0):
        self.case = case = CASES[name]()
        self.chain = chain = case.chain
        self.base = noc.base_parameters(chain, friction=True)
        self.friction, f = true_friction(chain)
        self.theta = np.concatenate([true_parameters(chain, seed), f])
        self.true_chain = noc.with_parameters(chain, self.theta)
        self.t = np.linspace(0.0, duration, n)
        self.qa, self.dqa, self.ddqa = case.motion(self.t)
        self.tau = noc.inverse_dynamics(self.true_chain, self.qa, self.dqa, self.ddqa,
                                        friction=self.friction, q_guess=case.guess)
        self.theta_b = self.base.base(self.theta)

    def identify(self, tau=None, **kw):
        kw.setdefault("dqa", self.dqa)
        kw.setdefault("ddqa", self.ddqa)
        return noc.identify(self.chain, self.qa, self.tau if tau is None else tau,
                            friction=True, base=self.base, q_guess=self.case.guess, **kw)


@pytest.fixture(scope="module", params=CHAINS)
def experiment(request):
    return Experiment(request.param)


@pytest.fixture(scope="module")
def psp3():
    return Experiment("psp3-spherical", n=2000)


def base_error(estimate, truth):
    """The largest error relative to the largest base value, and relative per value (of
    the values above 1e-3 of the largest)."""
    scale = np.abs(truth).max()
    big = np.abs(truth) > 1e-3 * scale
    return (float(np.abs(estimate - truth).max() / scale),
            float((np.abs(estimate - truth)[big] / np.abs(truth[big])).max()))


def test_noise_free_data_give_the_base_parameters(experiment):
    res = experiment.identify()
    overall, each = base_error(res.estimate, experiment.theta_b)
    assert overall < 1e-8 and each < 1e-8
    assert res.samples == len(experiment.t) and res.used.all()
    assert res.residual.shape == (len(experiment.t), experiment.chain.na)
    assert np.abs(res.rms).max() < 1e-9 * np.abs(experiment.tau).max()
    assert res.condition > 1.0 and np.isfinite(res.condition)
    # the identified model predicts the forces of another motion (cross-validation)
    qa, dqa, ddqa = experiment.case.motion(np.linspace(0.37, 1.9, 40) ** 1.3)
    tau = noc.inverse_dynamics(experiment.true_chain, qa, dqa, ddqa,
                               friction=experiment.friction, q_guess=experiment.case.guess)
    assert rel(res.predict(qa, dqa, ddqa, q_guess=experiment.case.guess), tau) < 1e-8
    one = res.predict(qa[3], dqa[3], ddqa[3], q_guess=None if experiment.case.guess is None
                      else noc.inverse_dynamics_result(experiment.chain, qa[:4], dqa[:4],
                                                       ddqa[:4], q_guess=experiment.case.guess
                                                       ).q[3])
    assert one.shape == (experiment.chain.na,) and rel(one, tau[3]) < 1e-8


def test_the_nominal_parameters_are_not_the_truth(experiment):
    # the check above can fail: the nominal base values are 10 % and more away
    nominal = experiment.base.base(noc.parameters(experiment.chain,
                                                  friction=experiment.friction))
    assert base_error(nominal, experiment.theta_b)[0] > 1e-2


def test_spline_derivatives_of_dense_smooth_positions(psp3):
    res = noc.identify(psp3.chain, psp3.qa, psp3.tau, t=psp3.t, friction=True, base=psp3.base,
                       reversal_window=0.0)
    overall, _ = base_error(res.estimate, psp3.theta_b)
    assert overall < 1e-4
    # the first and last 10 % of the time span are left out
    span = psp3.t[-1] - psp3.t[0]
    assert not res.used[psp3.t < 0.099 * span].any() and not res.used[psp3.t > 0.901 * span].any()
    assert res.used[(psp3.t > 0.101 * span) & (psp3.t < 0.899 * span)].all()
    assert res.samples == int(res.used.sum()) == len(res.residual)
    # a given smoothing parameter: an oversmoothed fit is visibly worse
    worse = noc.identify(psp3.chain, psp3.qa, psp3.tau, t=psp3.t, friction=True,
                         base=psp3.base, smoothing=1e-3, reversal_window=0.0)
    assert base_error(worse.estimate, psp3.theta_b)[0] > 10 * overall
    # derivatives given: smoothing is ignored
    exact = psp3.identify(smoothing=1e-3)
    assert base_error(exact.estimate, psp3.theta_b)[0] < 1e-8


def rms(r):
    return float(np.sqrt(np.mean(r ** 2)))


def planted_gcv(monkeypatch, choice):
    """The GCV choice replaced by a fixed lam, ``choice`` (a flat GCV minimum gone astray)."""
    monkeypatch.setattr("noc.identification._smoothing.gcv_lambda",
                        lambda t, y: np.array([choice]))


W = 2 * np.pi


def clean_sine():
    t = np.linspace(0.0, 4.0, 4001)
    return t, 0.5 + 0.04 * np.sin(W * t), -0.04 * W * W * np.sin(W * t)


def noisy_sine():
    t = np.linspace(0.0, 2.0, 1001)
    rng = np.random.default_rng(3)
    return t, 0.5 + 0.04 * np.sin(W * t + 0.1) + 1e-5 * rng.standard_normal(len(t))


def test_gcv_is_checked_against_the_noise_level():
    """Whatever the GCV search chooses, the fit's residual is at the noise level that
    the fourth differences give, and the derivatives are right (issue 29: what GCV chooses on
    noise-free samples changed with scipy's releases)."""
    from scipy.interpolate import make_smoothing_spline

    from noc.identification._gcv import gcv_lambda

    t, y, dd = clean_sine()
    sigma = noise_level(y)
    fit = smoothing_spline(t, y, None)
    residual = rms(fit(t) - y)
    assert sigma / 10 <= residual <= 10 * sigma
    assert np.abs(fit.derivative(2)(t) - dd)[400:-400].max() < 1e-4 * np.abs(dd).max()
    # with noise, GCV's own choice (on the samples less their line) stands, at the noise level
    t, noisy = noisy_sine()
    assert noise_level(noisy) == pytest.approx(1e-5, rel=0.1)
    fit = smoothing_spline(t, noisy, None)
    assert rms(fit(t) - noisy) == pytest.approx(1e-5, rel=0.1)
    line = np.polynomial.polynomial.polyval(t, np.polynomial.polynomial.polyfit(t, noisy, 1))
    gcv = make_smoothing_spline(t, noisy - line, lam=gcv_lambda(t, noisy - line)[0])
    assert np.abs(fit(t) - gcv(t) - line).max() < 1e-12
    assert np.abs(fit.derivative(2)(t) - gcv.derivative(2)(t)).max() < 1e-9


@pytest.mark.parametrize("data, lam", [
    ("clean", 1e3),     # nearly a straight line: far too smooth
    ("clean", 1e-6),    # too smooth still, for noise-free samples (5e-12 is their noise)
    ("noisy", 1e3),     # too smooth for 1e-5 noise
    ("noisy", 1e-25),   # interpolates the noise: too rough
])
def test_a_gcv_choice_off_the_noise_level_is_refitted_to_it(monkeypatch, data, lam):
    t, y = noisy_sine() if data == "noisy" else clean_sine()[:2]
    sigma = noise_level(y)
    planted_gcv(monkeypatch, lam)
    line = np.polynomial.polynomial.polyval(t, np.polynomial.polynomial.polyfit(t, y, 1))
    from noc.identification._gcv import smoothed

    off = rms(smoothed(t, y - line, lam)[0] - (y - line))  # the planted choice
    assert not sigma / 10 <= off <= 10 * sigma
    fit = smoothing_spline(t, y, None)
    assert rms(fit(t) - y) == pytest.approx(sigma, rel=0.01)
    # the check is what catches it: without it, the planted choice stands
    monkeypatch.setattr("noc.identification._smoothing._GCV_TRUST", np.inf)
    assert rms(smoothing_spline(t, y, None)(t) - y) == pytest.approx(off, rel=1e-6)


def test_force_noise_of_known_sigma(psp3):
    sigma = np.array([0.05, 0.1, 0.08])  # [N]
    rng = np.random.default_rng(11)
    res = psp3.identify(tau=psp3.tau + sigma * rng.standard_normal(psp3.tau.shape))
    z = (res.estimate - psp3.theta_b) / res.std
    assert np.abs(z).max() < 3.0
    assert res.sigma == pytest.approx(sigma, rel=0.05)
    assert res.rms == pytest.approx(sigma, rel=0.05)
    # the planted fault: a standard deviation 10 times too small would put estimates out
    assert np.abs(z * 10).max() > 3.0


def test_standard_deviations_match_a_monte_carlo_spread():
    ex = Experiment("fivebar-point", n=300, duration=2.0)
    sigma = np.array([0.02, 0.05])
    rng = np.random.default_rng(5)
    runs = [ex.identify(tau=ex.tau + sigma * rng.standard_normal(ex.tau.shape))
            for _ in range(60)]
    spread = np.std([r.estimate for r in runs], axis=0, ddof=1)
    reported = np.mean([r.std for r in runs], axis=0)
    assert np.abs(spread / reported - 1.0).max() < 0.2
    assert np.abs(np.mean([r.estimate for r in runs], axis=0) - ex.theta_b).max() < \
        3 * (reported / np.sqrt(len(runs))).max() * 2


def test_weights_given_or_automatic(psp3):
    sigma = np.array([0.05, 0.5, 0.08])
    tau = psp3.tau + sigma * np.random.default_rng(2).standard_normal(psp3.tau.shape)
    auto = psp3.identify(tau=tau)
    given = psp3.identify(tau=tau, weights=1.0 / sigma)
    assert rel(given.estimate, auto.estimate) < 1e-2
    per_sample = psp3.identify(tau=tau, weights=np.tile(1.0 / sigma, (len(tau), 1)))
    assert rel(per_sample.estimate, given.estimate) < 1e-12
    # ordinary least squares (equal weights) is worse with such uneven noise
    ols = psp3.identify(tau=tau, weights=np.ones(3))
    assert np.sum(((ols.estimate - psp3.theta_b) / auto.std) ** 2) > \
        np.sum(((auto.estimate - psp3.theta_b) / auto.std) ** 2)


def test_model_dict_round_trip(psp3):
    res = psp3.identify(tau=psp3.tau + 0.01 * np.random.default_rng(1).standard_normal(
        psp3.tau.shape))
    d = json.loads(json.dumps(res.to_dict()))
    back = noc.Identification.from_dict(d, psp3.chain)
    assert back.base.names == res.base.names and back.friction
    assert np.array_equal(back.estimate, res.estimate) and np.array_equal(back.std, res.std)
    assert np.array_equal(back.base.regrouping, res.base.regrouping)
    assert back.residual.shape == (0, 3) and back.samples == res.samples
    qa, dqa, ddqa = psp3.qa[:5], psp3.dqa[:5], psp3.ddqa[:5]
    assert np.array_equal(back.predict(qa, dqa, ddqa), res.predict(qa, dqa, ddqa))
    with pytest.raises(noc.InvalidChain, match="another chain"):
        noc.Identification.from_dict(d, CASES["psp3-platform"]().chain)
    for key in ("estimate", "regrouping", "format"):
        bad = dict(d)
        del bad[key]
        with pytest.raises(noc.ShapeError, match=key):
            noc.Identification.from_dict(bad, psp3.chain)
    bad = dict(d, estimate=d["estimate"][:-1])
    with pytest.raises(noc.ShapeError, match="model estimate"):
        noc.Identification.from_dict(bad, psp3.chain)
    bad = dict(d, names=["x"] * len(d["names"]))
    with pytest.raises(noc.ShapeError, match="regrouping"):
        noc.Identification.from_dict(bad, psp3.chain)
    with pytest.raises(noc.ShapeError, match="model"):
        noc.Identification.from_dict([1, 2], psp3.chain)


# ------------------------------------------------------------------------- error paths

def test_too_few_samples(psp3):
    b = psp3.base.rank
    n = -(-3 * b // 3) - 1  # one sample short of 3 equations per base parameter
    k = slice(0, 50 * (n + 1), 50)  # samples spread over the motion
    qa, tau, dqa, ddqa, t = psp3.qa[k], psp3.tau[k], psp3.dqa[k], psp3.ddqa[k], psp3.t[k]
    with pytest.raises(noc.ShapeError, match=f"at least {n + 1} samples"):
        noc.identify(psp3.chain, qa[:n], tau[:n], dqa=dqa[:n], ddqa=ddqa[:n], friction=True,
                     base=psp3.base)
    res = noc.identify(psp3.chain, qa, tau, dqa=dqa, ddqa=ddqa, friction=True, base=psp3.base)
    assert res.samples == n + 1
    with pytest.raises(noc.ShapeError, match="samples"):  # 20 % are left out with the spline
        noc.identify(psp3.chain, qa, tau, t=t, friction=True, base=psp3.base)
    with pytest.raises(noc.ShapeError, match="batch of samples"):
        noc.identify(psp3.chain, psp3.qa[0], psp3.tau[0], friction=True, base=psp3.base)


def test_rank_deficient_excitation_names_what_the_data_cannot_see(psp3):
    # static poses: gravity sees masses and first moments, nothing sees inertias or friction
    zero = np.zeros_like(psp3.qa)
    tau = noc.inverse_dynamics(psp3.true_chain, psp3.qa, zero, zero)
    with pytest.raises(noc.ExcitationError) as info:
        noc.identify(psp3.chain, psp3.qa, tau, dqa=zero, ddqa=zero, friction=True,
                     base=psp3.base)
    err = info.value
    assert "a1.fv" in err.unseen and "a3.fc" in err.unseen
    assert any(n.startswith("b1.Ixx") for n in err.unseen)
    assert "b1.m" not in err.unseen  # gravity sees the platform's mass
    assert err.rank < err.count == psp3.base.rank
    assert "rank-deficient" in str(err) and "a1.fv" in str(err) and "\n" not in str(err)
    assert f"{err.count - err.rank} combinations" in str(err)
    assert isinstance(err, noc.NocError)


def test_nan_rows_are_named(psp3):
    qa = psp3.qa.copy()
    qa[17, 1] = np.nan
    with pytest.raises(noc.ShapeError, match="qa .sample 17."):
        psp3.identify() if False else noc.identify(psp3.chain, qa, psp3.tau, dqa=psp3.dqa,
                                                    ddqa=psp3.ddqa, base=psp3.base,
                                                    friction=True)
    for name in ("tau_a", "dqa", "ddqa"):
        bad = {"tau_a": psp3.tau, "dqa": psp3.dqa, "ddqa": psp3.ddqa}
        bad[name] = bad[name].copy()
        bad[name][23, 0] = np.inf
        with pytest.raises(noc.ShapeError, match=f"{name} .sample 23.") as info:
            noc.identify(psp3.chain, psp3.qa, bad["tau_a"], dqa=bad["dqa"], ddqa=bad["ddqa"],
                         friction=True, base=psp3.base)
        assert info.value.row == 23


def test_non_monotonic_time_names_the_sample(psp3):
    t = psp3.t.copy()
    t[40] = t[39]
    with pytest.raises(noc.ShapeError, match="t .sample 40. must be strictly increasing") as info:
        noc.identify(psp3.chain, psp3.qa, psp3.tau, t=t, friction=True, base=psp3.base)
    assert info.value.row == 40
    t = psp3.t.copy()
    t[100] = np.nan
    with pytest.raises(noc.ShapeError, match="t"):
        noc.identify(psp3.chain, psp3.qa, psp3.tau, t=t, friction=True, base=psp3.base)


def test_away_from_reversals_by_hand():
    from noc.identification.identify import away_from_reversals

    t = np.arange(11) * 0.01
    v = np.array([[1, 1, 1, 1, -1, -1, -1, -1, -1, -1, -1],
                  [1, 1, 1, 1, 1, 1, 1, 1, 0, 0, 1]], dtype=float).T
    # joint 1 reverses between t = 0.03 and 0.04; joint 2 stops at 0.08 and restarts at 0.10
    keep = away_from_reversals(t, v, 0.015)
    assert keep.tolist() == [True, True, False, False, False, False,
                             False, False, False, False, False]
    assert away_from_reversals(t, v[:, :1], 0.015).tolist() == [
        True, True, False, False, False, False, True, True, True, True, True]
    assert away_from_reversals(t, v, 0.0).all()


def test_reversal_window_with_friction_and_spline_derivatives(psp3):
    from noc.identification.identify import REVERSAL_WINDOW, away_from_reversals

    kw = {"t": psp3.t, "friction": True, "base": psp3.base}
    default = noc.identify(psp3.chain, psp3.qa, psp3.tau, **kw)
    none = noc.identify(psp3.chain, psp3.qa, psp3.tau, reversal_window=0.0, **kw)
    wide = noc.identify(psp3.chain, psp3.qa, psp3.tau, reversal_window=0.1, **kw)
    assert REVERSAL_WINDOW == 0.03
    # the default leaves out 30 ms either side of the reversals of the spline's velocity
    spl = [smoothing_spline(psp3.t, psp3.qa[:, j], None).derivative(1)(psp3.t)
           for j in range(3)]
    dqa_spline = np.stack(spl, axis=1)
    expect = none.used & away_from_reversals(psp3.t, dqa_spline, REVERSAL_WINDOW)
    assert (default.used == expect).all() and default.samples < none.samples
    assert wide.samples < default.samples
    # the motion's own reversals, where its true velocity changes sign, are among those left out
    flips = np.flatnonzero(np.any(np.diff(np.sign(psp3.dqa), axis=0) != 0, axis=1))
    inner = flips[(psp3.t[flips] > 0.5) & (psp3.t[flips] < 3.5)]
    assert inner.size and not default.used[inner].any()
    # the fit stays close on smooth data (fewer samples: about 2.5e-4 here against 1.3e-5
    # with every sample; the window's benefit shows where Coulomb friction makes the
    # acceleration jump: tests/psp3_pin/identification/test_loop.py)
    assert base_error(default.estimate, psp3.theta_b)[0] < 1e-3
    # derivatives given, or no friction: nothing left out by default
    assert psp3.identify().samples == len(psp3.t)
    nofr = noc.identify(psp3.chain, psp3.qa, psp3.tau, t=psp3.t)
    assert nofr.samples == int(none.used.sum())
    # given derivatives and an explicit window: reversals of the given dqa
    given = psp3.identify(t=psp3.t, reversal_window=0.03)
    assert (given.used == away_from_reversals(psp3.t, psp3.dqa, 0.03)).all()
    with pytest.raises(noc.ShapeError, match="the sample times"):
        psp3.identify(reversal_window=0.03)
    for bad in (-0.1, np.inf, "30ms", True):
        with pytest.raises(noc.ShapeError, match="reversal_window"):
            psp3.identify(t=psp3.t, reversal_window=bad)


def test_shape_and_option_errors(psp3):
    c, qa, tau, base = psp3.chain, psp3.qa, psp3.tau, psp3.base
    with pytest.raises(noc.ShapeError, match=r"tau_a must be of shape \(2000, 3\)"):
        noc.identify(c, qa, tau[:-1], t=psp3.t, friction=True, base=base)
    with pytest.raises(noc.ShapeError, match=r"qa must be of shape \(N, 3\)"):
        noc.identify(c, qa[:, :2], tau, t=psp3.t, friction=True, base=base)
    with pytest.raises(noc.ShapeError, match=r"t must be of shape \(2000,\)"):
        noc.identify(c, qa, tau, t=psp3.t[:-1], friction=True, base=base)
    with pytest.raises(noc.ShapeError, match="both given or both omitted"):
        noc.identify(c, qa, tau, dqa=psp3.dqa, friction=True, base=base)
    with pytest.raises(noc.ShapeError, match="the sample times"):
        noc.identify(c, qa, tau, friction=True, base=base)
    for smoothing in (-1.0, "fast", np.nan, True):
        with pytest.raises(noc.ShapeError, match="smoothing"):
            noc.identify(c, qa, tau, t=psp3.t, smoothing=smoothing, friction=True, base=base)
    for weights in ("equal", np.ones(2), -np.ones(3), np.array([1.0, np.nan, 1.0])):
        with pytest.raises(noc.ShapeError, match="weights"):
            psp3.identify(weights=weights)
    with pytest.raises(noc.InvalidChain, match="friction=True"):
        noc.identify(c, qa, tau, t=psp3.t, base=base)
    with pytest.raises(noc.InvalidChain, match="noc.BaseParameters"):
        noc.identify(c, qa, tau, t=psp3.t, base="base")
    other = noc.base_parameters(CASES["psp3-platform"]().chain, friction=True)
    with pytest.raises(noc.InvalidChain, match="not a set of this chain's parameters"):
        noc.identify(c, qa, tau, t=psp3.t, friction=True, base=other)
    with pytest.raises(noc.InvalidChain):
        noc.identify("chain", qa, tau, t=psp3.t)
