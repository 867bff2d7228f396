"""Identification that predicts (issue 25): a true 3-PSP unlike the nominal one (masses, a full
platform inertia, rail friction), a small multi-sine of our own, force noise and encoder steps,
positions only. The consistent model fitted in the data's metric must beat the nominal model
and the unconstrained base estimate on motions that were not used; the data are weak and say
so; held-out validation ranks the models; the command line writes and reads it all."""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest
from common import one_line_error, read_csv

import noc
from psp3_pin import Psp3
from psp3_pin.cli import main
from psp3_pin.identification.explain import roles
from psp3_pin.trajectories import aggressive

NOISE, QUANTUM, RATE = 0.02, 1e-6, 1000.0


def true_robot():
    """The nominal floating-cut chain, and a truth: each body's parameters scaled by its own
    factor in [0.85, 1.15], a payload with a full inertia tensor on the platform, friction."""
    nominal = Psp3().chain("floating")
    theta = noc.parameters(nominal).copy()
    rng = np.random.default_rng(3)
    for b in range(len(theta) // 10):
        if theta[10 * b] != 0.0:
            theta[10 * b:10 * b + 10] *= 1 + 0.15 * rng.uniform(-1, 1)
    k = noc.parameter_names(nominal).index(f"{roles('floating')['platform']}.m")
    inertia = np.array([[0.004, 0.0008, -0.0005], [0.0008, 0.003, 0.0004],
                        [-0.0005, 0.0004, 0.006]])
    theta[k:k + 10] += pin.Inertia(0.3, np.array([0.03, -0.02, 0.015]),
                                   inertia).toDynamicParameters()
    friction = noc.Friction(viscous={"a1": 1.5, "a2": 1.2, "a3": 1.8},
                            coulomb={"a1": 0.3, "a2": 0.25, "a3": 0.35})
    return nominal, noc.with_parameters(nominal, theta), friction


def multisine(t, amplitude=0.004, seed=0):
    """Four sines per rail about the home height, 0.7-3.2 Hz, random phases; exact derivatives."""
    rng = np.random.default_rng(seed)
    a = np.full((len(t), 3), 0.5)
    da, dda = np.zeros_like(a), np.zeros_like(a)
    for j in range(3):
        for f in (0.7, 1.3, 2.1, 2.9):
            w = 2 * np.pi * f * (1 + 0.1 * j)
            amp, phase = amplitude * rng.uniform(0.5, 1.0), rng.uniform(0, 2 * np.pi)
            a[:, j] += amp * np.sin(w * t + phase)
            da[:, j] += amp * w * np.cos(w * t + phase)
            dda[:, j] -= amp * w * w * np.sin(w * t + phase)
    return a, da, dda


class Experiment:
    def __init__(self, n=10_000):
        self.nominal, self.true, self.friction = true_robot()
        self.t = np.arange(n) / RATE
        a, da, dda = multisine(self.t)
        tau = noc.inverse_dynamics(self.true, a, da, dda, friction=self.friction)
        rng = np.random.default_rng(100)
        self.a = np.round(a / QUANTUM) * QUANTUM
        self.tau = tau + NOISE * rng.standard_normal(tau.shape)
        self.ident = noc.identify(self.nominal, self.a, self.tau, t=self.t, friction=True)
        self.consistent = self.ident.consistent()

    def truth(self, a, da, dda):
        return noc.inverse_dynamics(self.true, a, da, dda, friction=self.friction)

    def errors(self, a, da, dda):
        """RMS errors [N] of the base, consistent and nominal models against the truth."""
        truth = self.truth(a, da, dda)
        preds = (self.ident.predict(a, da, dda), self.consistent.predict(a, da, dda),
                 noc.inverse_dynamics(self.nominal, a, da, dda))
        return [float(np.sqrt(np.mean((p - truth) ** 2))) for p in preds]


@pytest.fixture(scope="module")
def experiment():
    return Experiment()


def new_motions():
    same = multisine(np.arange(5000) / RATE, seed=7)  # another motion of the same kind
    harsh = aggressive().sample(2001)  # far outside: extrapolation
    return {"same kind": same, "harsh": (harsh.a, harsh.da, harsh.dda)}


def test_the_truth_differs_from_the_nominal_robot(experiment):
    base = experiment.ident.base
    truth = base.base(noc.parameters(experiment.true, friction=experiment.friction))
    nominal = base.base(noc.parameters(experiment.nominal, friction=noc.Friction()))
    assert np.abs(truth - nominal).max() > 0.1
    assert experiment.ident.rms.max() < 1.5 * NOISE  # the fit reaches the noise


@pytest.mark.parametrize("motion", ["same kind", "harsh"])
def test_the_consistent_model_beats_the_nominal_model_and_the_base_estimate(experiment,
                                                                             motion):
    base, consistent, nominal = experiment.errors(*new_motions()[motion])
    assert consistent < base and consistent < nominal, (base, consistent, nominal)
    assert consistent < 0.2 * nominal
    # the consistent set's forces are those of its chain (an independent route)
    a, da, dda = new_motions()[motion]
    ref = noc.inverse_dynamics(experiment.consistent.chain, a[:50], da[:50], dda[:50],
                               friction=experiment.consistent.friction)
    assert np.abs(experiment.consistent.predict(a[:50], da[:50], dda[:50]) - ref).max() \
        < 1e-9 * np.abs(ref).max()


def test_the_old_diagonal_metric_does_not_predict(experiment):
    """Planted fault: the consistency fit in the diagonal metric sum ((R theta - theta_b) /
    s_b)^2, what an identification without its information matrix falls back to, misses the
    harsh motion by far more than the fit in the data's metric."""
    import dataclasses

    diagonal = dataclasses.replace(experiment.ident, information=None).consistent()
    a, da, dda = new_motions()["harsh"]
    truth = experiment.truth(a, da, dda)
    old = np.sqrt(np.mean((diagonal.predict(a, da, dda) - truth) ** 2))
    _, new, _ = experiment.errors(a, da, dda)
    assert old > 5 * new


def test_the_weak_data_say_so_and_the_harsh_motion_is_an_extrapolation(experiment):
    text = experiment.ident.weak_excitation()
    assert experiment.ident.condition > 1000 and text.startswith("weak excitation")
    a, da, dda = new_motions()["harsh"]
    beyond = experiment.ident.extrapolation(a, da, dda)
    assert len(beyond) == 9  # positions, velocities and accelerations of all three rails
    a, da, dda = inside(experiment, slice(2000, 3000))
    assert experiment.ident.extrapolation(a, da, dda) == []
    # planted: the same motion 1.5 times larger leaves the range
    assert len(experiment.ident.extrapolation(0.5 + 3 * (a - 0.5), 3 * da, 3 * dda)) == 9


def inside(experiment, rows):
    """The recorded motion at half its amplitude (inside the identified ranges)."""
    a, da, dda = multisine(experiment.t[rows])
    return 0.5 + 0.5 * (a - 0.5), 0.5 * da, 0.5 * dda


def test_held_out_validation_ranks_the_models(experiment):
    cv = noc.identification.cross_validate(experiment.nominal, experiment.a, experiment.tau,
                                           t=experiment.t, friction=True, folds=4)
    base, consistent, nominal = cv.rms
    assert np.all(consistent < 0.1 * nominal) and np.all(base < 0.1 * nominal)
    assert np.all(base < 2 * NOISE) and np.all(consistent < 2 * NOISE)
    # the identification of all the samples comes with it
    assert np.array_equal(cv.identification.estimate, experiment.ident.estimate)
    assert cv.samples == experiment.ident.samples and cv.folds == 4
    # planted fault: forces of another robot are not predicted by the nominal model either
    with pytest.raises(noc.ShapeError, match="folds"):
        noc.identification.cross_validate(experiment.nominal, experiment.a, experiment.tau,
                                          t=experiment.t, friction=True, folds=1)


# ------------------------------------------------------------------ the command line

@pytest.fixture(scope="module")
def files(experiment, tmp_path_factory):
    folder = tmp_path_factory.mktemp("predicts")
    data = folder / "weak.csv"
    np.savetxt(data, np.column_stack([experiment.t, experiment.a, experiment.tau]),
               delimiter=",", header="t,a1,a2,a3,tau1,tau2,tau3", comments="", fmt="%.12g")
    model = folder / "model.json"
    return folder, data, model


def test_identify_warns_validates_and_inverse_dynamics_gives_std_and_extrapolation(
        experiment, files, capsys):
    folder, data, model = files
    assert main(["identify", "--data", str(data), "--friction", "--folds", "3",
                 "-o", str(model)]) == 0
    captured = capsys.readouterr()
    assert "psp3 identify: warning: weak excitation: the condition number of the " \
           "column-scaled base regressor is" in captured.err
    assert "psp3 excite" in captured.err and len(captured.err.strip().splitlines()) == 1
    assert "held-out validation (3 time blocks" in captured.out
    for row in ("base model", "consistent model", "nominal model"):
        assert row in captured.out
    saved = json.loads(model.read_text())
    b = len(saved["identification"]["names"])
    assert np.array(saved["identification"]["information"]).shape == (b, b)
    assert np.array(saved["consistent"]["covariance"]).shape == (b, b)
    assert set(saved["identification"]["ranges"]) == {"position", "velocity", "acceleration"}
    # the forces of a harsh motion: extrapolation, with the std of each force
    out = folder / "f.csv"
    assert main(["inverse-dynamics", "-t", "aggressive", "--samples", "201", "--model",
                 str(model), "-o", str(out), "--quiet"]) == 0
    captured = capsys.readouterr()
    warning = [line for line in captured.err.splitlines() if "warning: extrapolation" in line]
    assert len(warning) == 1 and "a1 velocity up to" in warning[0] and "above" in warning[0]
    header, table = read_csv(out)
    assert header[header.index("tau3") + 1:header.index("tau3") + 4] == [
        "tau1_std", "tau2_std", "tau3_std"]
    std = table[:, header.index("tau1_std"):header.index("tau3_std") + 1]
    # an independent route: Y_b C Y_b^T with the file's covariance
    traj = aggressive().sample(201)
    chain = Psp3().chain("floating")
    base = noc.Identification.from_dict(saved["identification"], chain).base
    Y = base.regressor(noc.regressor(chain, traj.a, traj.da, traj.dda, friction=True))
    cov = np.array(saved["consistent"]["covariance"])
    ref = np.sqrt(np.einsum("nib,bc,nic->ni", Y, cov, Y))
    assert np.abs(std - ref).max() < 1e-9 * ref.max()
    # inside the identified range: no warning
    path = folder / "inside.csv"
    a, da, dda = inside(experiment, slice(2000, 2400))
    np.savetxt(path, np.column_stack([experiment.t[2000:2400], a, da, dda]), delimiter=",",
               header="t,a1,a2,a3,da1,da2,da3,dda1,dda2,dda3", comments="", fmt="%.12g")
    assert main(["inverse-dynamics", "-t", str(path), "--model", str(model),
                 "-o", str(folder / "g.csv"), "--quiet"]) == 0
    assert "extrapolation" not in capsys.readouterr().err


def test_an_older_model_file_loads_with_notes(files, capsys):
    folder, data, model = files
    if not model.exists():
        assert main(["identify", "--data", str(data), "--friction", "--folds", "0",
                     "-o", str(model)]) == 0
    saved = json.loads(model.read_text())
    for key in ("information", "ranges"):
        del saved["identification"][key]
    del saved["consistent"]["covariance"]
    old = folder / "old.json"
    old.write_text(json.dumps(saved))
    assert main(["inverse-dynamics", "-t", "aggressive", "--samples", "51", "--model",
                 str(old), "-o", str(folder / "h.csv"), "--quiet", "--force"]) == 0
    err = capsys.readouterr().err
    assert "no information matrix" in err and "no identified ranges" in err
    assert "warning: extrapolation" not in err
    header, table = read_csv(folder / "h.csv")
    assert np.all(table[:, header.index("tau1_std")] > 0)
    # a malformed covariance is refused in one line
    saved["consistent"]["covariance"] = [[1.0]]
    old.write_text(json.dumps(saved))
    assert main(["inverse-dynamics", "-t", "aggressive", "--samples", "51", "--model",
                 str(old), "-o", str(folder / "k.csv"), "--quiet"]) == 2
    assert "consistent.covariance" in one_line_error(capsys)
    assert main(["identify", "--data", str(data), "--folds", "1", "-o",
                 str(folder / "x.json")]) == 2
    assert "--folds" in one_line_error(capsys)
