"""psp3 excite, psp3 identify and psp3 inverse-dynamics --model: outputs, numbers, errors."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from common import one_line_error, read_csv

import noc
from psp3_pin import Psp3
from psp3_pin.cli import main
from psp3_pin.identification import read_measurements
from psp3_pin.trajectories import from_csv

EXCITE = ["excite", "--harmonics", "2", "--samples", "21", "--maxiter", "40", "--seed", "1",
          "--quiet", "--rate", "200"]




def write(path, cols):
    names = list(cols)
    data = np.column_stack([cols[n] for n in names])
    with open(path, "w") as fh:
        fh.write(",".join(names) + "\n")
        for row in data:
            fh.write(",".join(repr(float(v)) for v in row) + "\n")
    return path



@pytest.fixture(scope="module")
def excite_csv(tmp_path_factory):
    path = tmp_path_factory.mktemp("excite") / "excite.csv"
    assert main([*EXCITE, "-o", str(path)]) == 0
    return path


def test_excite_writes_a_trajectory_that_inverse_dynamics_reads(excite_csv, tmp_path, capsys):
    header, data = read_csv(excite_csv)
    assert header == ["t", "a1", "a2", "a3", "da1", "da2", "da3", "dda1", "dda2", "dda3"]
    assert data.shape == (401, 10) and data[-1, 0] == 2.0
    np.testing.assert_allclose(data[-1, 1:], data[0, 1:], atol=1e-12)  # one whole period
    out = tmp_path / "f.csv"
    assert main(["inverse-dynamics", "-t", str(excite_csv), "-o", str(out), "--quiet"]) == 0
    _, forces = read_csv(out)
    traj = from_csv(excite_csv)
    ref = noc.inverse_dynamics(Psp3().chain(), traj.a, traj.da, traj.dda)
    assert np.abs(forces[:, 10:13] - ref).max() < 1e-10 * np.abs(ref).max()


def test_excite_prints_the_condition_numbers_and_ranges(tmp_path, capsys):
    from psp3_pin.identification import optimise_excitation

    out = tmp_path / "e.csv"
    assert main([*EXCITE, "-o", str(out)]) == 0
    text = capsys.readouterr().out
    ref = optimise_excitation(harmonics=2, samples=21, maxiter=40, seed=1)
    assert f"condition number of the base regressor: {ref.condition:.4g} (plain sinusoid " \
           f"{ref.baseline_condition:.4g})" in text
    tr = ref.motion.evaluate(np.linspace(0, 2, 2001))
    assert f"peak |da| {np.abs(tr.da).max():.4g} m/s" in text
    assert f"a in [{tr.a.min():.4f}, {tr.a.max():.4f}] m" in text
    assert "wrote" in text and "401 samples over 1 period, 200 Hz" in text
    from psp3_pin import kinematics as kin

    pose = kin.direct_kinematics(ref.params, tr.a)
    assert "peak |theta|, |phi|, |lambda| " + ", ".join(
        f"{np.degrees(v):.3g}" for v in np.abs(pose.angles).max(axis=0)) + " deg" in text
    assert f"b in [{pose.b.min():.4f}, {pose.b.max():.4f}] m" in text
    assert f"peak |dda| {np.abs(tr.dda).max():.4g} m/s^2" in text


def test_excite_exit_1_when_not_converged_and_output_rules(tmp_path, capsys):
    out = tmp_path / "e.csv"
    assert main([*EXCITE, "--maxiter", "2", "-o", str(out)]) == 1
    assert "did not converge" in one_line_error(capsys)
    assert out.exists()  # written, and the verdict says what is wrong with it
    assert main([*EXCITE, "-o", str(out)]) == 2
    assert "exists" in one_line_error(capsys)
    assert main([*EXCITE, "-o", str(tmp_path / "e.txt")]) == 2
    assert ".csv" in one_line_error(capsys)
    assert main([*EXCITE, "--harmonics", "0", "-o", str(out)]) == 2
    assert "--help" in one_line_error(capsys)


def test_excite_exit_1_on_a_broken_limit(tmp_path, capsys, monkeypatch):
    """Planted fault: the fine-grid re-check reports a violation, the command fails."""
    from psp3_pin.identification import excitation

    monkeypatch.setattr(excitation.Excitation, "violation",
                        lambda self, refine=10: {"angle_limit": 0.01, "a_limits": 0.0})
    assert main([*EXCITE, "-o", str(tmp_path / "e.csv")]) == 1
    assert "angle_limit by 0.01" in one_line_error(capsys)


# ------------------------------------------------------------------ psp3 identify, --model

NOISE = 0.1


@pytest.fixture(scope="module")
def measured(excite_csv, tmp_path_factory):
    """Forces of the true robot (inverse dynamics, friction) along the excitation, noisy."""
    from psp3_pin.identification.experiment import true_robot

    truth = true_robot(cut="floating")
    traj = from_csv(excite_csv)
    tau = noc.inverse_dynamics(truth.chain, traj.a, traj.da, traj.dda,
                               friction=truth.friction)
    rng = np.random.default_rng(4)
    cols = {"t": traj.t, **{f"a{i + 1}": traj.a[:, i] for i in range(3)},
            **{f"tau{i + 1}": tau[:, i] + rng.normal(0, NOISE, len(traj.t)) for i in range(3)}}
    folder = tmp_path_factory.mktemp("measured")
    exact = dict(cols, **{f"da{i + 1}": traj.da[:, i] for i in range(3)},
                 **{f"dda{i + 1}": traj.dda[:, i] for i in range(3)})
    return (write(folder / "measured.csv", cols), write(folder / "exact.csv", exact), truth,
            traj)


@pytest.fixture(scope="module")
def model_json(measured, tmp_path_factory):
    path = tmp_path_factory.mktemp("model") / "model.json"
    assert main(["identify", "--data", str(measured[1]), "--friction", "-o", str(path)]) == 0
    return path


def test_identify_prints_the_table_of_the_identification(measured, tmp_path, capsys):
    from psp3_pin.identification.table import nominal_base

    path = tmp_path / "m.json"
    assert main(["identify", "--data", str(measured[1]), "--friction", "-o", str(path)]) == 0
    captured = capsys.readouterr()
    text = captured.out
    # the data of psp3 excite are not weak: no warning (issue 25; weak data warn:
    # tests/psp3_pin/identification/test_predicts.py)
    assert "weak excitation" not in captured.err
    assert "held-out validation (5 time blocks" in text
    data = read_measurements(measured[1])
    chain = Psp3().chain("floating")
    ident = noc.identify(chain, data.a, data.tau, t=data.t, dqa=data.da, ddqa=data.dda,
                         friction=True)
    nominal = nominal_base(chain, ident.base)
    for name, est, std, nom in zip(ident.base.names, ident.estimate, ident.std, nominal,
                                   strict=True):
        line = next(row for row in text.splitlines() if row.startswith(name))
        assert f"{est:12.6g} {std:10.3g} {nom:12.6g} {(est - nom) / std:8.2f}" in line
    assert f"{'fit RMS residual [N]':<24s}" + "".join(f"{v:12.4g}" for v in ident.rms) in text
    assert f"{ident.samples} samples, 28 base parameters" in text
    assert ident.condition < noc.identification.WEAK_CONDITION
    assert "derivatives as given" in text and "every base value matched" in text
    # the friction of the true robot is found, within a few std
    k = ident.base.names.index("a2.fc")
    assert abs(ident.estimate[k] - 0.8) < 4 * ident.std[k]
    saved = json.loads(path.read_text())
    assert saved["robot"]["cut"] == "floating"
    assert saved["identification"]["names"] == ident.base.names
    np.testing.assert_allclose(saved["identification"]["estimate"], ident.estimate,
                               rtol=1e-12)
    assert 0.9 * NOISE < max(ident.rms) < 1.1 * NOISE
    consistent = ident.consistent()
    assert f"largest base error {np.abs(consistent.base_error).max():.3g};" in text
    assert "residual std sigma [N]  " in text and f"{ident.sigma[0]:12.4g}" in text


def test_identify_with_spline_derivatives(measured, tmp_path, capsys):
    assert main(["identify", "--data", str(measured[0]), "--friction", "--smoothing", "gcv",
                 "-o", str(tmp_path / "m.json")]) == 0
    text = capsys.readouterr().out
    assert "derivatives from a smoothing spline (GCV)" in text
    # 10 % left out at each end, and 30 ms either side of each velocity reversal (friction)
    data = read_measurements(measured[0])
    ident = noc.identify(Psp3().chain("floating"), data.a, data.tau, t=data.t, friction=True)
    assert ident.samples < 321
    assert re.search(rf"^{ident.samples} samples", text, re.M)
    assert ("left out of the fit: the first and last 10 % of the time (the spline's end "
            "effects); 30 ms on each side of every velocity reversal (--reversal-window): "
            f"{401 - ident.samples} samples") in text
    assert main(["identify", "--data", str(measured[0]), "--friction", "--reversal-window",
                 "0", "-o", str(tmp_path / "n.json")]) == 0
    text = capsys.readouterr().out
    assert re.search(r"^321 samples", text, re.M)  # of 401: 10 % left out at each end
    assert "(the spline's end effects): 80 samples" in text and "reversal" not in text
    # exact derivatives: nothing left out, no line
    assert main(["identify", "--data", str(measured[1]), "-o", str(tmp_path / "e.json")]) == 0
    assert "left out of the fit" not in capsys.readouterr().out
    assert main(["identify", "--data", str(measured[0]), "--reversal-window", "-1",
                 "-o", str(tmp_path / "x.json")]) == 2
    assert "--reversal-window" in one_line_error(capsys)


def test_inverse_dynamics_with_the_model(measured, model_json, tmp_path, capsys):
    out = tmp_path / "f.csv"
    excite = measured[1]
    assert main(["inverse-dynamics", "-t", str(excite), "--model", str(model_json), "--cut",
                 "floating", "-o", str(out), "--quiet"]) == 0
    captured = capsys.readouterr()
    assert "falls back" not in captured.out and "--method rnea" in captured.err
    assert "warning: extrapolation" not in captured.err  # the motion identified on
    assert "constraintDynamics reproduces the motion" in captured.out and "PASS" in captured.out
    header, data = read_csv(out)
    tau = data[:, header.index("tau1"):header.index("tau3") + 1]
    # the identified model (consistent set, friction) against an independent computation
    saved = json.loads(model_json.read_text())
    chain = noc.with_parameters(Psp3().chain("floating"), saved["consistent"]["theta"])
    fr = saved["consistent"]["friction"]
    friction = noc.Friction(viscous=fr["viscous"], coulomb=fr["coulomb"])
    traj = measured[3]
    ref = noc.inverse_dynamics(chain, traj.a, traj.da, traj.dda, friction=friction,
                               method="noc")
    assert np.abs(tau - ref).max() < 1e-10 * np.abs(ref).max()
    # and it predicts the true robot's forces to about the noise
    truth = noc.inverse_dynamics(measured[2].chain, traj.a, traj.da, traj.dda,
                                 friction=measured[2].friction)
    assert np.sqrt(np.mean((tau - truth) ** 2)) < 0.5 * NOISE
    peak = "".join(f"{v:>12.4g}" for v in np.abs(tau).max(axis=0))
    assert re.search(r"peak \|force\| \[N\] +" + r" +".join(
        f"{v:.4g}" for v in np.abs(tau).max(axis=0)), captured.out), peak
    assert main(["inverse-dynamics", "-t", str(excite), "--model", str(model_json), "--cut",
                 "floating", "--method", "noc", "-o", str(out), "--force", "--quiet"]) == 0
    assert "L^T rnea = reported forces" in capsys.readouterr().out


def test_model_checks_fail_on_a_planted_fault(measured, model_json):
    from psp3_pin.cli._forces import model_checks

    traj = measured[3]
    saved = json.loads(model_json.read_text())
    chain = noc.with_parameters(Psp3().chain("floating"), saved["consistent"]["theta"])
    tau = noc.inverse_dynamics(chain, traj.a, traj.da, traj.dda)
    good = model_checks(chain, traj, tau, "rnea", None)
    assert max(v for _, v in good) < 1e-9
    bad = model_checks(chain, traj, tau + [0.0, 1e-3, 0.0], "rnea", None)
    assert min(v for _, v in bad) > 1e-9  # both checks see a 1 mN error


def _bad_file(tmp_path, text):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    return path


HEADER = "t,a1,a2,a3,tau1,tau2,tau3\n"


@pytest.mark.parametrize("content, message", [
    (HEADER + "".join(f"{k * 0.01},0.5,0.5,0.5,8,8,8\n" for k in range(5)), "5 samples"),
    ("t,a1,a2,tau1,tau2,tau3\n" + "0,0.5,0.5,8,8,8\n" * 12, "missing column(s) a3"),
    (HEADER + "".join(f"{k * 0.01},0.5,0.5,0.5,8,{'nan' if k == 4 else 8},8\n"
                      for k in range(12)), "line 6: column tau2 is nan"),
    (HEADER + "".join(f"{(k if k != 5 else 3) * 0.01},0.5,0.5,0.5,8,8,8\n"
                      for k in range(12)), "line 7: t = 0.03 does not increase"),
    (HEADER.strip() + ",da1\n" + "0,0.5,0.5,0.5,8,8,8,0\n" * 12, "but not da2"),
    (HEADER + "".join(f"{k * 0.01},0.5,0.5,0.5,8,8,8\n" for k in range(60)),
     "cannot see"),
])
def test_identify_bad_data_one_line_exit_2(tmp_path, capsys, content, message):
    path = _bad_file(tmp_path, content)
    assert main(["identify", "--data", str(path), "-o", str(tmp_path / "m.json")]) == 2
    line = one_line_error(capsys)
    assert line.startswith("psp3 identify: error:") and message in line, line
    assert not (tmp_path / "m.json").exists()


def test_identify_too_few_samples_for_the_base_parameters(measured, tmp_path, capsys):
    header, data = read_csv(measured[1])
    path = write(tmp_path / "few.csv", {h: data[:20, k] for k, h in enumerate(header)})
    assert main(["identify", "--data", str(path), "-o", str(tmp_path / "m.json")]) == 2
    assert "samples" in one_line_error(capsys)


def test_identify_usage_errors(measured, tmp_path, capsys):
    assert main(["identify", "--data", str(measured[1]), "--smoothing", "gcv", "-o",
                 str(tmp_path / "m.json")]) == 2
    assert "--smoothing applies to data without" in one_line_error(capsys)
    assert main(["identify", "--data", str(measured[1]), "-o", str(measured[1])]) == 2
    assert ".json" in one_line_error(capsys)
    assert main(["identify", "--data", str(tmp_path / "none.csv"), "-o",
                 str(tmp_path / "m.json")]) == 2
    assert "no such file" in one_line_error(capsys)


@pytest.mark.parametrize("edit, message", [
    (lambda d: "not json", "not a JSON file"),
    (lambda d: {**d, "format": "x"}, "not a model file"),
    (lambda d: {**d, "version": 9}, "version 9"),
    (lambda d: {k: v for k, v in d.items() if k != "consistent"}, "missing field"),
    (lambda d: {**d, "robot": {**d["robot"], "cut": "spherical"}}, "give --cut spherical"),
    (lambda d: {**d, "robot": {**d["robot"], "params": {**d["robot"]["params"],
                                                         "rail_radii": [0.2, 0.2, 0.2]}}},
     "another robot: rail_radii"),
    (lambda d: {**d, "consistent": {**d["consistent"], "theta": [1.0, "x"]}},
     "consistent.theta must be a list"),
    (lambda d: {**d, "consistent": {**d["consistent"], "friction": {"viscous": {"zz": 1.0},
                                                                    "coulomb": {}}}},
     "consistent.friction"),
    (lambda d: {**d, "identification": {**d["identification"], "information": [[1.0]]}},
     "malformed: identification (model information"),
    (lambda d: {**d, "consistent": {**d["consistent"], "covariance": [[1.0]]}},
     "consistent.covariance must be a 28 x 28 matrix"),
])
def test_inverse_dynamics_refuses_a_bad_model(measured, model_json, tmp_path, capsys, edit,
                                              message):
    data = json.loads(model_json.read_text())
    changed = edit(data)
    bad = tmp_path / "bad.json"
    bad.write_text(changed if isinstance(changed, str) else json.dumps(changed))
    assert main(["inverse-dynamics", "-t", str(measured[1]), "--model", str(bad), "--cut",
                 "floating", "-o", str(tmp_path / "f.csv"), "--quiet"]) == 2
    line = one_line_error(capsys)
    assert message in line, line
    assert not (tmp_path / "f.csv").exists()


def test_inverse_dynamics_refuses_a_model_of_another_cut(measured, model_json, tmp_path,
                                                         capsys):
    assert main(["inverse-dynamics", "-t", str(measured[1]), "--model", str(model_json),
                 "--cut", "spherical", "-o", str(tmp_path / "f.csv"), "--quiet"]) == 2
    assert "identified on the floating cut; give --cut floating" in one_line_error(capsys)


def test_inverse_dynamics_takes_the_model_files_cut_without_cut(measured, model_json, tmp_path,
                                                                capsys):
    out, ref = tmp_path / "f.csv", tmp_path / "g.csv"
    args = ["inverse-dynamics", "-t", str(measured[1]), "--model", str(model_json), "--quiet"]
    assert main([*args, "-o", str(out)]) == 0
    assert "floating cut" in capsys.readouterr().out
    assert main([*args, "--cut", "floating", "-o", str(ref)]) == 0
    assert out.read_text() == ref.read_text()
    # without --model the default stays the spherical cut
    assert main(["inverse-dynamics", "-t", str(measured[1]), "--quiet", "--no-check",
                 "-o", str(tmp_path / "h.csv")]) == 0
    assert "spherical cut" in capsys.readouterr().out


def test_identify_reports_a_consistent_set_that_misses_the_base_values(measured, tmp_path,
                                                                       capsys, monkeypatch):
    """Planted fault: the consistent set misses two base values; the line says which."""
    import dataclasses

    real = noc.Identification.consistent

    def missing(self, *args, **kwargs):
        out = real(self, *args, **kwargs)
        return dataclasses.replace(out, mismatched=[self.base.names[0], self.base.names[3]])

    monkeypatch.setattr(noc.Identification, "consistent", missing)
    assert main(["identify", "--data", str(measured[1]), "-o", str(tmp_path / "m.json")]) == 0
    text = capsys.readouterr().out
    names = noc.base_parameters(Psp3().chain("floating")).names
    assert f"NOT matched within 3 std: {names[0]}, {names[3]}" in text
    assert "every base value matched" not in text


def test_identify_skips_a_validation_the_data_cannot_hold(measured, tmp_path, capsys):
    """Too many time blocks for the samples: the identification runs, the note says why the
    validation did not, and what to give."""
    assert main(["identify", "--data", str(measured[1]), "--folds", "300",
                 "-o", str(tmp_path / "m.json")]) == 0
    captured = capsys.readouterr()
    assert "held-out validation skipped: the data are too few for 300 blocks" in captured.err
    assert "held-out RMS" not in captured.out and (tmp_path / "m.json").exists()
    assert main(["identify", "--data", str(measured[1]), "--folds", "0",
                 "-o", str(tmp_path / "n.json")]) == 0
    assert "held-out" not in capsys.readouterr().out
