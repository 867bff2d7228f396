"""The loop closed: a "true" 3-PSP (payload off centre, masses +10 %, rail friction) simulated
under computed torque along the optimised excitation, measured with encoder quantisation and
force noise, identified, and cross-validated on another trajectory (issue 15, item 6)."""

from __future__ import annotations

import numpy as np
import pytest

import noc
from psp3_pin.identification import optimise_excitation
from psp3_pin.identification.experiment import (
    away_from_reversals,
    exact_samples,
    measure,
    true_robot,
)
from psp3_pin.trajectories import aggressive

NOISE = 0.1  # force noise [N]
QUANTUM = 1e-6  # encoder step [m]


@pytest.fixture(scope="module")
def experiment():
    ex = optimise_excitation(harmonics=2, samples=21, maxiter=40, seed=1, friction=True)
    plant = true_robot(cut="spherical")  # simulated on one cut, identified on another
    data = measure(plant, ex.motion, 4.0, 200.0, quantum=QUANTUM, force_noise=NOISE)
    cv = measure(plant, aggressive(), 2.0, 200.0, quantum=QUANTUM, force_noise=NOISE, seed=5)
    model = true_robot(cut="floating")
    base = noc.base_parameters(model.nominal, friction=True)
    return ex, data, cv, model, base, base.base(model.theta_with_friction())


def test_the_true_robot_differs_from_the_nominal_one(experiment):
    ex, data, cv, model, base, truth = experiment
    nominal = base.base(noc.parameters(model.nominal, friction=noc.Friction()))
    assert np.abs(truth - nominal).max() > 0.05
    assert data.run.status == 0 and data.run.max_closure_residual < 1e-12
    assert np.abs(data.a - data.a_true).max() <= QUANTUM / 2 + 1e-15
    assert 0.09 < np.std(data.tau - data.tau_true) < 0.11


def test_noise_free_base_parameters_recovered_to_1e_8(experiment):
    ex, data, cv, model, base, truth = experiment
    ok = exact_samples(data)  # where tanh(v / width) = sign(v) to rounding (see measure)
    assert ok.mean() > 0.9
    ident = noc.identify(model.nominal, data.a_true[ok], data.tau_true[ok],
                         dqa=data.da_true[ok], ddqa=data.dda_true[ok], friction=True)
    assert np.abs(ident.estimate - truth).max() < 1e-8 * np.abs(truth).max()
    # planted fault: the nominal robot's forces instead of the true ones are not recovered
    tau_nominal = noc.inverse_dynamics(model.nominal, data.a_true[ok], data.da_true[ok],
                                       data.dda_true[ok])
    wrong = noc.identify(model.nominal, data.a_true[ok], tau_nominal, dqa=data.da_true[ok],
                         ddqa=data.dda_true[ok], friction=True)
    assert np.abs(wrong.estimate - truth).max() > 1e-2 * np.abs(truth).max()


def test_noisy_every_base_parameter_within_3_std_and_cross_validation(experiment):
    ex, data, cv, model, base, truth = experiment
    # noc.identify's default with friction and spline derivatives: 30 ms either side of
    # each velocity reversal left out (noc.identification.identify.REVERSAL_WINDOW)
    ident = noc.identify(model.nominal, data.a, data.tau, t=data.t, friction=True)
    z = (ident.estimate - truth) / ident.std
    assert np.abs(z).max() < 3.0, dict(zip(base.names, np.round(z, 2), strict=True))
    # about the samples that the reversals found by a plain GCV spline of the measured
    # positions leave (an independent finding of the reversals; the splines differ slightly)
    keep = away_from_reversals(data.t, data.a)
    edges = (data.t >= 0.1 * data.t[-1]) & (data.t <= 0.9 * data.t[-1])
    assert abs(int(np.count_nonzero(keep & edges)) - ident.samples) <= 0.06 * ident.samples
    assert ident.samples < 0.8 * np.count_nonzero(edges)  # the window did leave samples out
    # without leaving out the reversals the spline's acceleration bias shows (measured)
    biased = noc.identify(model.nominal, data.a, data.tau, t=data.t, friction=True,
                          reversal_window=0.0)
    assert np.abs((biased.estimate - truth) / biased.std).max() > 3.0
    # cross-validation on the aggressive motion: derivatives from the same spline, samples
    # away from the ends and the reversals
    from scipy.interpolate import make_smoothing_spline

    splines = [make_smoothing_spline(cv.t, cv.a[:, j]) for j in range(3)]
    a = np.stack([s(cv.t) for s in splines], axis=1)
    da = np.stack([s.derivative(1)(cv.t) for s in splines], axis=1)
    dda = np.stack([s.derivative(2)(cv.t) for s in splines], axis=1)
    use = away_from_reversals(cv.t, cv.a) & (cv.t > 0.2) & (cv.t < 1.8)
    rms = np.sqrt(np.mean((ident.predict(a[use], da[use], dda[use]) - cv.tau[use]) ** 2,
                          axis=0))
    assert np.all(rms < 1.2 * NOISE), rms
    # planted fault: the nominal model misses the payload, the masses and the friction
    nominal = noc.inverse_dynamics(model.nominal, a[use], da[use], dda[use])
    assert np.sqrt(np.mean((nominal - cv.tau[use]) ** 2)) > 5 * NOISE
