"""psp3 optimise: the optimised motion against the quintic, its CSV, figure and errors."""

import math

import numpy as np
import pytest
from common import one_line_error, read_csv

import noc
from psp3_pin import Psp3, Psp3Params
from psp3_pin.cli import main
from psp3_pin.optimisation import actuators_at

ARGS = ["optimise", "--start-task", "0.45", "-10", "5", "--goal-task", "0.55", "12", "-8",
        "--duration", "0.25", "--quiet"]





def test_writes_the_trajectory_and_the_figure_and_prints_the_saving(tmp_path, capsys):
    out, png = tmp_path / "opt.csv", tmp_path / "opt.png"
    assert main([*ARGS, "--objective", "peak", "-o", str(out), "--plot", str(png)]) == 0
    text = capsys.readouterr().out
    assert "saving 28.4" in text and "peak |force| [N], optimised" in text
    assert png.stat().st_size > 0
    header, data = read_csv(out)
    assert header == ["t", "a1", "a2", "a3", "da1", "da2", "da3", "dda1", "dda2", "dda3",
                      "tau1", "tau2", "tau3"]
    assert data.shape == (61, 13)
    p = Psp3Params()
    start = actuators_at(p, 0.45, math.radians(-10), math.radians(5))
    goal = actuators_at(p, 0.55, math.radians(12), math.radians(-8))
    assert np.abs(data[0, 1:4] - start).max() < 1e-15 and np.abs(data[-1, 1:4] - goal).max() < 1e-15
    assert np.abs(data[[0, -1], 4:10]).max() == 0.0
    ref = noc.inverse_dynamics(Psp3().chain(), data[:, 1:4], data[:, 4:7], data[:, 7:10])
    assert np.abs(data[:, 10:] - ref).max() / np.abs(ref).max() < 1e-10
    # an existing output is kept without --force, replaced with it
    before = out.read_bytes()
    assert main([*ARGS, "-o", str(out)]) == 2
    assert "exists" in one_line_error(capsys) and out.read_bytes() == before
    assert main([*ARGS, "-o", str(out), "--force"]) == 0
    assert out.read_bytes() != before  # the energy optimum replaced the peak one


def test_actuator_poses_and_active_limits(capsys):
    assert main(["optimise", "--start", "0.45", "0.5", "0.52", "--goal", "0.55", "0.47", "0.5",
                 "--duration", "0.2", "--velocity-limit", "0.7", "--basis", "5", "--samples",
                 "41", "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "active constraints: velocity_limit" in text and "saving 3.98 %" in text
    # a bound below what the bumps can reach: the limit is broken at a sample, status 1
    assert main(["optimise", "--start", "0.45", "0.5", "0.52", "--goal", "0.55", "0.47", "0.5",
                 "--duration", "0.2", "--velocity-limit", "0.6", "--basis", "5", "--samples",
                 "41", "--quiet"]) == 1
    assert "breaks a limit at a sample: velocity_limit" in capsys.readouterr().err


def test_no_convergence_is_status_1(capsys):
    assert main([*ARGS, "--maxiter", "1"]) == 1
    assert "did not converge" in capsys.readouterr().err


@pytest.mark.parametrize("extra, words", [
    (["--samples", "60"], "odd"),
    (["--samples", "3"], "at least 5"),
    (["--basis", "0"], "at least 1"),
    (["--duration", "0"], "(0, 60]"),
    (["--duration", "nan"], "finite"),
    (["--force-limit", "-1"], "(0, 1e+06]"),
    (["--velocity-limit", "1_0"], "plainly"),
    (["--objective", "time"], "invalid choice"),
    (["-o", "out.txt"], ".csv"),
    (["--plot", "out.txt"], "png"),
])
def test_bad_options_give_one_line_and_status_2(extra, words, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main([*ARGS, *extra]) == 2
    assert words in one_line_error(capsys)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("argv, words", [
    (["optimise", "--goal", "0.5", "0.5", "0.5"], "required"),
    (["optimise", "--start", "0.5", "0.5", "0.5", "--start-task", "0.5", "0", "0", "--goal",
      "0.5", "0.5", "0.5"], "not allowed with"),
    (["optimise", "--start", "0.5", "1.5", "-0.5", "--goal", "0.5", "0.5", "0.5"],
     "outside the workspace"),
    (["optimise", "--start-task", "0.5", "95", "0", "--goal", "0.5", "0.5", "0.5"],
     "(-90, 90)"),
    (["optimise", "--start-task", "0.5", "60", "0", "--goal", "0.5", "0.5", "0.5"],
     "outside the workspace"),
])
def test_bad_poses_give_one_line_and_status_2(argv, words, capsys):
    assert main(argv) == 2
    assert words in one_line_error(capsys)
