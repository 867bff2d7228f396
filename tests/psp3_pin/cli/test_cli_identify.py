"""psp3 excite, psp3 identify and psp3 inverse-dynamics --model: outputs, numbers, errors."""

from __future__ import annotations

import csv

import numpy as np
import pytest

import noc
from psp3_pin import Psp3
from psp3_pin.cli import main
from psp3_pin.trajectories import from_csv

EXCITE = ["excite", "--harmonics", "2", "--samples", "21", "--maxiter", "40", "--seed", "1",
          "--quiet", "--rate", "200"]


def read(path):
    with open(path) as fh:
        rows = list(csv.reader(fh))
    return rows[0], np.array(rows[1:], dtype=float)


def write(path, cols):
    names = list(cols)
    data = np.column_stack([cols[n] for n in names])
    with open(path, "w") as fh:
        fh.write(",".join(names) + "\n")
        for row in data:
            fh.write(",".join(repr(float(v)) for v in row) + "\n")
    return path


def one_line_error(capsys):
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    return lines[0]


@pytest.fixture(scope="module")
def excite_csv(tmp_path_factory):
    path = tmp_path_factory.mktemp("excite") / "excite.csv"
    assert main([*EXCITE, "-o", str(path)]) == 0
    return path


def test_excite_writes_a_trajectory_that_inverse_dynamics_reads(excite_csv, tmp_path, capsys):
    header, data = read(excite_csv)
    assert header == ["t", "a1", "a2", "a3", "da1", "da2", "da3", "dda1", "dda2", "dda3"]
    assert data.shape == (401, 10) and data[-1, 0] == 2.0
    np.testing.assert_allclose(data[-1, 1:], data[0, 1:], atol=1e-12)  # one whole period
    out = tmp_path / "f.csv"
    assert main(["inverse-dynamics", "-t", str(excite_csv), "-o", str(out), "--quiet"]) == 0
    _, forces = read(out)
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
