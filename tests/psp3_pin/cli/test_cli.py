"""The psp3 command line, through main(argv) and through a subprocess."""

import csv
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from common import ROOT, one_line_error

import noc
from psp3_pin import Psp3
from psp3_pin.cli import main
from psp3_pin.trajectories import aggressive, seed


def read_csv(path):
    with open(path) as fh:
        rows = list(csv.reader(fh))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    return {name: data[:, k] for k, name in enumerate(header)}



def test_demo_writes_the_paper_example_and_prints_the_checks(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--output", str(out), "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "peak |force| [N]" in text and "constraintDynamics" in text
    for name in ("forces.csv", "forces.png", "parasitic.png"):
        assert (out / name).stat().st_size > 0
    cols = read_csv(out / "forces.csv")
    assert list(cols)[:13] == ["t", "a1", "a2", "a3", "da1", "da2", "da3", "dda1", "dda2",
                               "dda3", "tau1", "tau2", "tau3"]
    traj = seed().sample(2001)
    assert np.abs(cols["t"] - traj.t).max() == 0.0
    tau = noc.inverse_dynamics(Psp3().chain(), traj.a, traj.da, traj.dda)
    got = np.column_stack([cols[f"tau{i}"] for i in (1, 2, 3)])
    assert np.abs(got - tau).max() < 1e-12  # full precision in the file
    assert got[0] == pytest.approx([8.175] * 3, rel=1e-12)


def test_outputs_are_not_overwritten_without_force(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--output", str(out), "--quiet", "--samples", "51"]) == 0
    before = (out / "forces.csv").read_bytes()
    assert main(["demo", "--output", str(out), "--quiet", "--samples", "101"]) == 2
    assert "--force" in one_line_error(capsys)
    assert (out / "forces.csv").read_bytes() == before
    assert main(["demo", "--output", str(out), "--quiet", "--samples", "101", "--force"]) == 0
    assert (out / "forces.csv").read_bytes() != before
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temporary files left


def test_inverse_dynamics_with_motor_torques(tmp_path, capsys):
    csv_path, png = tmp_path / "f.csv", tmp_path / "f.png"
    argv = ["inverse-dynamics", "--trajectory", "aggressive", "--samples", "101", "--cut",
            "platform", "--lead", "0.005", "--efficiency", "0.8", "--output", str(csv_path),
            "--plot", str(png), "--quiet"]
    assert main(argv) == 0
    assert png.stat().st_size > 0
    cols = read_csv(csv_path)
    traj = aggressive().sample(101)
    tau = noc.inverse_dynamics(Psp3().chain("platform"), traj.a, traj.da, traj.dda)
    got = np.column_stack([cols[f"tau{i}"] for i in (1, 2, 3)])
    assert np.abs(got - tau).max() < 1e-12
    torque = np.column_stack([cols[f"motor_torque{i}"] for i in (1, 2, 3)])
    assert torque == pytest.approx(tau * 0.005 / (2 * np.pi * 0.8), rel=1e-12)


def test_inverse_dynamics_of_a_user_csv_leaves_the_file_untouched(tmp_path, capsys):
    traj = seed().sample(301)
    src = tmp_path / "motion.csv"
    with open(src, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t", "a1", "a2", "a3"])
        for k in range(len(traj.t)):
            w.writerow([repr(float(traj.t[k])), *(repr(float(x)) for x in traj.a[k])])
    before = src.read_bytes()
    out = tmp_path / "forces.csv"
    assert main(["inverse-dynamics", "-t", str(src), "-o", str(out), "--quiet"]) == 0
    assert src.read_bytes() == before
    cols = read_csv(out)
    tau = noc.inverse_dynamics(Psp3().chain(), traj.a, traj.da, traj.dda)
    got = np.column_stack([cols[f"tau{i}"] for i in (1, 2, 3)])
    # derivatives from a spline fit of the positions: close to the exact ones inside
    assert np.abs(got - tau)[10:-10].max() < 1e-4


def test_kinematics_commands(capsys):
    assert main(["kinematics", "direct", "0.5", "0.5", "0.5"]) == 0
    out = capsys.readouterr().out
    assert "z=0.500000000" in out and "theta=+0.000000" in out
    assert main(["kinematics", "inverse", "--z", "0.5", "--theta", "10", "--phi", "-5"]) == 0
    out = capsys.readouterr().out
    assert "theta=+10.000000" in out and "phi=-5.000000" in out and "parasitic" in out
    assert main(["kinematics", "position", "--x", "0.001", "--y", "0.0", "--z", "0.5"]) == 0
    assert "solution(s)" in capsys.readouterr().out


def test_urdf_command_with_parameters(tmp_path, capsys):
    path = tmp_path / "robot.urdf"
    argv = ["urdf", "--output", str(path), "--cut", "platform", "--param", "slider_mass=0.7",
            "--param", "rail_radius=0.2"]
    assert main(argv) == 0
    model = pin.buildModelFromUrdf(str(path))
    assert model.nq == 15
    assert model.inertias[model.getJointId("a1")].mass == pytest.approx(0.7)
    assert main(argv) == 2  # exists
    assert "exists" in one_line_error(capsys)


@pytest.mark.parametrize("argv, words", [
    (["kinematics", "direct", "0.5", "1.5", "-0.5"], "workspace"),
    (["kinematics", "direct", "0.5", "nan", "0.5"], "finite"),
    (["urdf", "-o", "x.urdf", "--param", "slider_mass=-1"], "slider_mass"),
    (["urdf", "-o", "x.urdf", "--param", "wheels=4"], "unknown parameter"),
    (["urdf", "-o", "x.urdf", "--param", "slider_mass"], "name=value"),
    (["inverse-dynamics", "-t", "no_such_file.csv", "-o", "f.csv"], "neither"),
    (["inverse-dynamics", "-t", "seed", "-o", "f.csv", "--samples", "1"], "at least"),
    (["inverse-dynamics", "-t", "seed", "-o", "f.csv", "--efficiency", "0.9"], "--lead"),
    (["inverse-dynamics", "-t", "seed", "-o", "f.csv", "--lead", "-1"], "lead"),
])
def test_bad_input_gives_one_line_and_status_2(argv, words, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    line = one_line_error(capsys)
    assert words in line
    assert not list(Path(tmp_path).glob("*.csv")) and not list(Path(tmp_path).glob("*.urdf"))


def test_debug_shows_the_traceback(capsys):
    with pytest.raises(noc.NocError):
        main(["--debug", "kinematics", "direct", "0.5", "1.5", "-0.5"])


def test_bad_usage_is_status_2_and_one_line_with_a_hint(capsys):
    assert main(["kinematics", "direct", "0.5"]) == 2
    line = one_line_error(capsys)
    assert line.startswith("psp3 kinematics: error:") and "--help" in line
    assert main(["demo", "--samples", "10**30"]) == 2
    assert "integer" in one_line_error(capsys)
    assert main([]) == 2


def test_subprocess_module_and_console_script(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    run = subprocess.run([sys.executable, "-m", "psp3_pin", "kinematics", "direct", "0.52",
                          "0.47", "0.5"], capture_output=True, text=True, env=env, timeout=120)
    assert run.returncode == 0, run.stderr
    assert "platform P" in run.stdout
    bad = subprocess.run([sys.executable, "-m", "psp3_pin", "kinematics", "direct", "0.5",
                          "1.5", "-0.5"], capture_output=True, text=True, env=env, timeout=120)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
    script = Path(sys.executable).parent / "psp3"
    if not script.exists():
        if os.environ.get("CI"):
            pytest.fail("the psp3 console script is not installed next to the interpreter")
        pytest.skip("psp3 console script not installed in this environment")
    run = subprocess.run([str(script), "--help"], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0 and "demo" in run.stdout and "degrees" in run.stdout.lower()


def test_smoothing_option_for_noisy_csv(tmp_path, capsys):
    traj = seed().sample(401)
    rng = np.random.default_rng(0)
    src = tmp_path / "noisy.csv"
    with open(src, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t", "a1", "a2", "a3"])
        for k in range(len(traj.t)):
            noisy = traj.a[k] + rng.normal(0, 2e-6, 3)
            w.writerow([repr(float(traj.t[k])), *(repr(float(x)) for x in noisy)])
    exact = noc.inverse_dynamics(Psp3().chain(), traj.a, traj.da, traj.dda)
    errors = {}
    for option in ([], ["--smoothing", "gcv"]):
        out = tmp_path / f"f{len(option)}.csv"
        assert main(["inverse-dynamics", "-t", str(src), "-o", str(out), "--quiet",
                     *option]) == 0
        cols = read_csv(out)
        got = np.column_stack([cols[f"tau{i}"] for i in (1, 2, 3)])
        errors[len(option)] = np.abs(got - exact)[20:-20].max()
    assert errors[2] < errors[0] / 5  # smoothing tames the noise that interpolation amplifies
    assert main(["inverse-dynamics", "-t", "seed", "-o", str(tmp_path / "x.csv"),
                 "--smoothing", "gcv"]) == 2
    assert main(["inverse-dynamics", "-t", str(src), "-o", str(tmp_path / "y.csv"),
                 "--smoothing", "-1"]) == 2


@pytest.mark.skipif(not Path("/proc/self").exists(), reason="needs Linux /proc")
def test_unwritable_output_fails_before_any_computation(capsys, tmp_path):
    # /proc refuses new files even for root (a chmod'ed directory would not stop root)
    assert main(["urdf", "-o", "/proc/robot.urdf"]) == 2
    assert "cannot write in /proc" in one_line_error(capsys)
    assert main(["inverse-dynamics", "-t", str(tmp_path), "-o", str(tmp_path / "f.csv")]) == 2
    assert "is a directory" in one_line_error(capsys)


def write_positions(path, t, a):
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t", "a1", "a2", "a3"])
        for k in range(len(t)):
            w.writerow([repr(float(t[k])), *(repr(float(x)) for x in a[k])])


def test_review_findings_give_clear_errors(tmp_path, capsys):
    src = tmp_path / "m.csv"
    traj = seed().sample(21)
    write_positions(src, traj.t, traj.a)
    before = src.read_bytes()
    out = tmp_path / "o.csv"
    # an image path without an image suffix: refused before anything is written
    assert main(["inverse-dynamics", "-t", "seed", "--samples", "5", "-o", str(out),
                 "--plot", str(tmp_path / "forces")]) == 2
    assert "suffix" in one_line_error(capsys) and not out.exists()
    assert main(["workspace", "--resolution", "3", "--plot", str(tmp_path / "ws.txt")]) == 2
    assert "suffix" in one_line_error(capsys)
    # the input trajectory as an output, even with --force
    assert main(["inverse-dynamics", "-t", str(src), "-o", str(src), "--force"]) == 2
    assert "is the input file of --trajectory" in one_line_error(capsys)
    assert src.read_bytes() == before
    # an extreme smoothing and an absurd lead
    assert main(["inverse-dynamics", "-t", str(src), "-o", str(out), "--smoothing",
                 "1e308"]) == 2
    assert "smoothing" in one_line_error(capsys)
    assert main(["inverse-dynamics", "-t", "seed", "--samples", "5", "-o", str(out),
                 "--lead", "1e308"]) == 2
    assert "lead" in one_line_error(capsys)


def test_work_energy_check_of_a_robot_held_still(tmp_path, capsys):
    src = tmp_path / "still.csv"
    t = np.linspace(0.0, 1.0, 11)
    write_positions(src, t, np.tile([0.52, 0.47, 0.5], (11, 1)))
    assert main(["inverse-dynamics", "-t", str(src), "-o", str(tmp_path / "f.csv"),
                 "--quiet"]) == 0
    line = [x for x in capsys.readouterr().out.splitlines() if "work =" in x][0]
    residual, threshold, verdict = line.split()[-3:]
    assert float(residual) < 1e-8 and verdict == "PASS"  # round-off of the energies, not 0/0


def test_csv_with_a_byte_order_mark(tmp_path):
    from psp3_pin.trajectories import from_csv

    src = tmp_path / "bom.csv"
    traj = seed().sample(11)
    write_positions(src, traj.t, traj.a)
    src.write_bytes(b"\xef\xbb\xbf" + src.read_bytes())
    assert np.abs(from_csv(src).a - traj.a).max() == 0.0


@pytest.mark.parametrize("options, cut", [([], "spherical"), (["--cut", "platform"], "platform")])
def test_demo_header_and_figure_title_name_the_cut(tmp_path, capsys, monkeypatch, options, cut):
    """Issue 29: the default cut was printed as "None cut" (header and forces.png)."""
    from psp3_pin.viz import plots

    titles = []
    save = plots.save

    def recording_save(fig, path, **kwargs):
        titles.append(fig._suptitle.get_text() if fig._suptitle is not None else "")
        return save(fig, path, **kwargs)

    monkeypatch.setattr(plots, "save", recording_save)
    out = tmp_path / "demo"
    assert main(["demo", "--output", str(out), "--quiet", "--samples", "51", *options]) == 0
    header = capsys.readouterr().out.splitlines()[0]
    expected = f"The paper's example: Table 3 motion (cm from home), seed robot, {cut} cut"
    assert header == expected
    assert titles[0] == expected  # forces.png; parasitic.png has its own title
    assert not any("None" in title for title in titles)
