"""noc identify and noc inverse-dynamics --model on the five-bar of robots/fivebar (issue 25):
a true five-bar unlike its files (heavier links, an off-centre end-effector, friction), an
excitation and noise; the consistent model beats the nominal one and the base estimate on a
new motion, its std columns, the warnings, the output rules, the errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from common import one_line_error, read_csv

import noc
from noc.cli import main

ROBOT = Path(__file__).resolve().parents[2] / "robots" / "fivebar"
FILES = ["--urdf", str(ROBOT / "fivebar.urdf"), "--closures", str(ROBOT / "fivebar.yaml")]
NOISE = 2e-4  # [N m]


def chain():
    return noc.chain_from_urdf(ROBOT / "fivebar.urdf", closures=ROBOT / "fivebar.yaml")


def truth(nominal):
    theta = noc.parameters(nominal).copy()
    rng = np.random.default_rng(5)
    for b in range(len(theta) // 10):
        if theta[10 * b] != 0.0:
            theta[10 * b:10 * b + 10] *= 1 + 0.2 * rng.uniform(-1, 1)
    k = noc.parameter_names(nominal).index("elbow1.m")  # the end-effector's body
    theta[k + 1] += 0.03 * 0.01  # its centre of mass 1 cm off
    friction = noc.Friction(viscous={"theta1": 2e-3, "theta2": 3e-3},
                            coulomb={"theta1": 5e-3, "theta2": 4e-3})
    return noc.with_parameters(nominal, theta), friction


def motion(t, scale=1.0, seed=0):
    rng = np.random.default_rng(seed)
    q, dq, ddq = (np.zeros((len(t), 2)) for _ in range(3))
    for j in range(2):
        for f in (0.6, 1.1, 1.9):
            a, w, p = scale * 0.12 * rng.uniform(0.5, 1), 2 * np.pi * f * (1 + 0.2 * j), \
                rng.uniform(0, 2 * np.pi)
            q[:, j] += a * np.sin(w * t + p)
            dq[:, j] += a * w * np.cos(w * t + p)
            ddq[:, j] -= a * w * w * np.sin(w * t + p)
    return q, dq, ddq


def write(path, t, q, cols):
    names = ["t", "theta1", "theta2", *cols]
    data = np.column_stack([t, q, *cols.values()])
    np.savetxt(path, data, delimiter=",", header=",".join(names), comments="", fmt="%.15g")
    return path


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fivebar")
    nominal = chain()
    true, friction = truth(nominal)
    t = np.arange(3000) / 500.0
    q, dq, ddq = motion(t)
    tau = noc.inverse_dynamics(true, q, dq, ddq, friction=friction)
    noisy = tau + NOISE * np.random.default_rng(1).standard_normal(tau.shape)
    data = write(folder / "log.csv", t, q, {"tau_theta1": noisy[:, 0],
                                            "tau_theta2": noisy[:, 1]})
    model = folder / "model.json"
    return folder, nominal, true, friction, data, model


def test_identify_and_inverse_dynamics_with_the_model(setup, capsys):
    folder, nominal, true, friction, data, model = setup
    assert main(["identify", *FILES, "--data", str(data), "--friction", "--folds", "3",
                 "-o", str(model)]) == 0
    captured = capsys.readouterr()
    assert "held-out validation (3 time blocks" in captured.out
    # the assembly mode that the completion used, named as noc inverse-dynamics names it
    assert "assembly mode - (the reference pose's) at the first sample (t = 0 s): " in captured.out
    assert "consistent standard set fitted in the data's metric" in captured.out
    assert "wrote" in captured.out
    saved = json.loads(model.read_text())
    assert saved["format"] == "noc-identified-model"
    assert saved["robot"]["actuated"] == ["theta1", "theta2"]
    # the same identification as the API's (positions only: spline derivatives)
    t, q = np.loadtxt(data, delimiter=",", skiprows=1)[:, 0], \
        np.loadtxt(data, delimiter=",", skiprows=1)[:, 1:3]
    tau = np.loadtxt(data, delimiter=",", skiprows=1)[:, 3:5]
    ident = noc.identify(nominal, q, tau, t=t, friction=True)
    np.testing.assert_allclose(saved["identification"]["estimate"], ident.estimate, rtol=1e-9,
                               atol=1e-12)
    # a new motion: the model's forces against the truth, the nominal's and the base's
    tn = np.arange(1000) / 500.0
    qn, dqn, ddqn = motion(tn, 0.8, seed=9)
    new = write(folder / "new.csv", tn, qn, {"dtheta1": dqn[:, 0], "dtheta2": dqn[:, 1],
                                             "ddtheta1": ddqn[:, 0], "ddtheta2": ddqn[:, 1]})
    out = folder / "f.csv"
    assert main(["inverse-dynamics", *FILES, "--trajectory", str(new), "--model", str(model),
                 "-o", str(out), "--quiet"]) == 0
    captured = capsys.readouterr()
    assert "constraintDynamics reproduces the motion" in captured.out
    assert "FAIL" not in captured.out and "warning: extrapolation" not in captured.err
    header, table = read_csv(out)
    assert header == ["t", "tau_theta1", "tau_theta2", "tau_theta1_std", "tau_theta2_std"]
    exact = noc.inverse_dynamics(true, qn, dqn, ddqn, friction=friction)

    def rms(x):
        return float(np.sqrt(np.mean((x - exact) ** 2)))

    consistent = rms(table[:, 1:3])
    assert consistent < rms(noc.inverse_dynamics(nominal, qn, dqn, ddqn)) / 5
    # the five-bar's base estimate is itself consistent: the consistent set predicts as well
    # (no worse), and far better than the nominal robot files
    assert consistent <= rms(ident.predict(qn, dqn, ddqn)) * (1 + 1e-6)
    # an independent route for the forces: the file's consistent set on the API
    ce = noc.with_parameters(nominal, saved["consistent"]["theta"])
    fr = saved["consistent"]["friction"]
    ref = noc.inverse_dynamics(ce, qn, dqn, ddqn, friction=noc.Friction(**fr))
    assert np.abs(table[:, 1:3] - ref).max() < 1e-9 * np.abs(ref).max()
    # the std columns are Y_b C Y_b^T of the file's covariance
    base = ident.base
    Y = base.regressor(noc.regressor(nominal, qn, dqn, ddqn, friction=True))
    cov = np.array(saved["consistent"]["covariance"])
    std = np.sqrt(np.einsum("nib,bc,nic->ni", Y, cov, Y))
    assert np.abs(table[:, 3:5] - std).max() < 1e-9 * std.max()
    # a larger motion: the extrapolation warning names the joint and the quantity
    qx, dqx, ddqx = motion(tn, 2.0, seed=9)
    far = write(folder / "far.csv", tn, qx, {"dtheta1": dqx[:, 0], "dtheta2": dqx[:, 1],
                                             "ddtheta1": ddqx[:, 0], "ddtheta2": ddqx[:, 1]})
    assert main(["inverse-dynamics", *FILES, "--trajectory", str(far), "--model", str(model),
                 "-o", str(folder / "g.csv"), "--quiet", "--no-check"]) == 0
    err = capsys.readouterr().err
    assert "noc inverse-dynamics: warning: extrapolation: " in err
    assert "theta1 position up to" in err and "rad" in err


def test_weak_data_warn(setup, capsys):
    folder, nominal, true, friction, data, model = setup
    t = np.arange(2000) / 500.0
    q, dq, ddq = motion(t, 0.05)  # a small motion about the home pose
    tau = noc.inverse_dynamics(true, q, dq, ddq, friction=friction)
    weak = write(folder / "weak.csv", t, q, {"tau_theta1": tau[:, 0], "tau_theta2": tau[:, 1],
                                             "dtheta1": dq[:, 0], "dtheta2": dq[:, 1],
                                             "ddtheta1": ddq[:, 0], "ddtheta2": ddq[:, 1]})
    assert main(["identify", *FILES, "--data", str(weak), "--folds", "0",
                 "-o", str(folder / "weak.json")]) == 0
    captured = capsys.readouterr()
    assert "noc identify: warning: weak excitation: the condition number" in captured.err
    assert "held-out" not in captured.out
    # the good data of the fixture do not warn
    assert main(["identify", *FILES, "--data", str(data), "--folds", "0",
                 "-o", str(folder / "good.json")]) == 0
    assert "weak excitation" not in capsys.readouterr().err


def test_errors_are_one_line(setup, capsys, tmp_path):
    folder, nominal, true, friction, data, model = setup
    if not model.exists():
        assert main(["identify", *FILES, "--data", str(data), "--friction", "--folds", "0",
                     "-o", str(model)]) == 0
        capsys.readouterr()
    # an existing output is kept without --force
    assert main(["identify", *FILES, "--data", str(data), "-o", str(model)]) == 2
    assert "--force" in one_line_error(capsys)
    # data without the force columns
    bad = tmp_path / "bad.csv"
    bad.write_text("t,theta1,theta2\n" + "".join(f"{k * 0.01},0,0\n" for k in range(20)))
    assert main(["identify", *FILES, "--data", str(bad), "-o", str(tmp_path / "m.json")]) == 2
    assert "missing column 'tau_theta1'" in one_line_error(capsys)
    assert main(["identify", *FILES, "--data", str(data), "--folds", "1",
                 "-o", str(tmp_path / "m.json")]) == 2
    assert "--folds" in one_line_error(capsys)
    # a model of other actuated joints, a broken model, not a model
    broken = tmp_path / "broken.json"
    saved = json.loads(model.read_text())
    for edit, message in ((lambda d: {**d, "robot": {**d["robot"], "actuated": ["x"]}},
                           "actuated joints"),
                          (lambda d: {**d, "consistent": {**d["consistent"],
                                                          "covariance": [[1.0]]}},
                           "consistent.covariance"),
                          (lambda d: {"format": "other"}, "not a model file"),
                          (lambda d: "{", "not a JSON file")):
        changed = edit(saved)
        broken.write_text(changed if isinstance(changed, str) else json.dumps(changed))
        assert main(["inverse-dynamics", *FILES, "--trajectory", str(data).replace(
            "log.csv", "new.csv") if (folder / "new.csv").exists() else str(bad),
            "--model", str(broken), "-o", str(tmp_path / "f.csv"), "--quiet"]) == 2
        assert message in one_line_error(capsys)
        assert not (tmp_path / "f.csv").exists()
    assert main(["inverse-dynamics", *FILES, "--trajectory", str(bad), "--model",
                 str(tmp_path / "none.json"), "-o", str(tmp_path / "f.csv"), "--quiet"]) == 2
    assert "none.json: cannot be read (No such file or directory)" in one_line_error(capsys)
