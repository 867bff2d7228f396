"""The noc command line: info and inverse-dynamics on the four-bar fixtures, and its errors."""

import subprocess
import sys

import fourbar
import numpy as np
import pytest
from common import DATA
from scipy.interpolate import make_interp_spline

import noc
import noc.cli
from noc.cli import main

LOADERS = DATA / "loaders"
EPR = ["--urdf", str(LOADERS / "fourbar_epr" / "robot.urdf"),
       "--closures", str(LOADERS / "fourbar_epr" / "robot.yaml")]
MJCF = ["--mjcf", str(LOADERS / "fourbar.xml")]
ONSHAPE = ["--urdf", str(LOADERS / "fourbar_onshape.urdf"), "--actuated", "crank"]

T = np.linspace(0.0, 2.0, 201)
QA = 0.3 * np.sin(2 * T)
DQA = 0.6 * np.cos(2 * T)
DDQA = -1.2 * np.sin(2 * T)


def run(argv, capsys):
    status = main(argv)
    out, err = capsys.readouterr()
    return status, out, err


def write(path, header, columns):
    rows = [",".join(header)] + [",".join(repr(float(x)) for x in row)
                                 for row in np.column_stack(columns)]
    path.write_text("\n".join(rows) + "\n")
    return path


def read(path):
    lines = path.read_text().splitlines()
    return lines[0].split(","), np.array([[float(x) for x in ln.split(",")] for ln in lines[1:]])


def reference_forces(q_reference, dqa, ddqa):
    m = fourbar.model()
    ref = noc.ClosedChain(m, noc.find_closures(m), ["crank"], q_reference=q_reference)
    return noc.inverse_dynamics(ref, QA[:, None], dqa[:, None], ddqa[:, None])[:, 0]


@pytest.mark.parametrize("robot, frames", [
    (EPR, "closedloop1_A -- closedloop1_B"), (MJCF, "coupler_tip -- rocker_tip"),
    (ONSHAPE, "closing_tip_1 -- closing_tip_2")])
def test_info(capsys, robot, frames):
    status, out, err = run(["info", *robot], capsys)
    assert status == 0 and err == ""
    assert "degrees of freedom at the reference pose: 1 (nv 3 - rank 2 of the 3 closure rows)" \
        in out
    assert f"    1  point  {frames}: 3 rows, rank 2" in out
    assert "crank [N m]" in out and "total mass: 4.5 kg moving" in out
    assert "closure residual" in out


@pytest.mark.parametrize("robot", [EPR, MJCF, ONSHAPE])
def test_inverse_dynamics_with_derivative_columns(tmp_path, capsys, robot):
    traj = write(tmp_path / "motion.csv", ["t", "crank", "dcrank", "ddcrank"],
                 [T, QA, DQA, DDQA])
    out = tmp_path / "forces.csv"
    status, stdout, err = run(["inverse-dynamics", *robot, "--trajectory", str(traj),
                               "--output", str(out)], capsys)
    assert status == 0 and f"wrote {out}" in stdout
    # the EPR fixture's URDF states effort="1": the forces exceed it (a warning, not an error)
    assert err == "" or err.startswith("noc inverse-dynamics: warning: crank: peak |tau|")
    header, data = read(out)
    assert header == ["t", "tau_crank"]
    assert np.array_equal(data[:, 0], T)
    q_ref = noc.chain_from_mjcf(LOADERS / "fourbar.xml").q_reference
    tau = reference_forces(q_ref, DQA, DDQA)
    assert np.abs(data[:, 1] - tau).max() <= 1e-12 * np.abs(tau).max()


def test_inverse_dynamics_with_spline_derivatives(tmp_path, capsys):
    traj = write(tmp_path / "motion.csv", ["t", "crank"], [T, QA])
    out = tmp_path / "forces.csv"
    assert run(["inverse-dynamics", *MJCF, "--trajectory", str(traj), "-o", str(out)],
               capsys)[0] == 0
    _, data = read(out)
    spline = make_interp_spline(T, QA, k=5)
    q_ref = noc.chain_from_mjcf(LOADERS / "fourbar.xml").q_reference
    tau = reference_forces(q_ref, spline.derivative(1)(T), spline.derivative(2)(T))
    assert np.abs(data[:, 1] - tau).max() <= 1e-12 * np.abs(tau).max()
    exact = reference_forces(q_ref, DQA, DDQA)  # and the spline is close to the exact motion
    assert np.abs(data[:, 1] - exact).max() < 1e-5 * np.abs(exact).max()


def test_outputs_are_never_overwritten_without_force_nor_an_input(tmp_path, capsys):
    traj = write(tmp_path / "motion.csv", ["t", "crank"], [T, QA])
    out = tmp_path / "forces.csv"
    out.write_text("keep me\n")
    args = ["inverse-dynamics", *MJCF, "--trajectory", str(traj), "--output", str(out)]
    status, _, err = run(args, capsys)
    assert status == 2 and out.read_text() == "keep me\n"
    assert err == f"noc inverse-dynamics: error: {out} exists; use --force to overwrite it, " \
                  "or choose another output\n"
    assert run([*args, "--force"], capsys)[0] == 0 and out.read_text().startswith("t,tau_crank")
    before = traj.read_text()
    status, _, err = run(["inverse-dynamics", *MJCF, "--trajectory", str(traj), "--output",
                          str(traj), "--force"], capsys)
    assert status == 2 and "is the input file of --trajectory" in err and traj.read_text() == before
    status, _, err = run(["inverse-dynamics", *MJCF, "--trajectory", str(traj), "--output",
                          str(LOADERS / "fourbar.xml"), "--force"], capsys)
    assert status == 2 and "is the input file of --mjcf" in err
    status, _, err = run(["inverse-dynamics", *MJCF, "--trajectory", str(traj), "--output",
                          str(tmp_path), "--force"], capsys)
    assert status == 2 and "is a directory; an output must be a regular file" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["forces.csv", "motion.csv"]


BAD_TRAJECTORIES = [
    ("t,crank,extra\n0,0,0\n", "unknown column 'extra'"),
    ("t\n0\n", "missing column 'crank'"),
    ("t,crank,dcrank\n" + "".join(f"{i},0,0\n" for i in range(8)),
     "derivative columns ddcrank are missing"),
    ("t,crank\n" + "".join(f"{i},0\n" for i in range(5)), "5 rows; at least 6 are needed"),
    ("t,crank\n" + "".join(f"{i},{'nan' if i == 3 else 0}\n" for i in range(8)),
     "line 5, column crank: 'nan' is not a finite decimal number"),
    ("t,crank\n" + "".join(f"{i % 4},0\n" for i in range(8)), "t must increase strictly"),
    ("t,crank\n0,1,2\n", "line 2 has 3 cells, the header 2"),
    ("", "empty"),
]


@pytest.mark.parametrize("text, message", BAD_TRAJECTORIES)
def test_bad_trajectories_are_one_line_errors(tmp_path, capsys, text, message):
    traj = tmp_path / "motion.csv"
    traj.write_text(text)
    out = tmp_path / "forces.csv"
    status, stdout, err = run(["inverse-dynamics", *MJCF, "--trajectory", str(traj),
                               "--output", str(out)], capsys)
    assert status == 2 and stdout == "" and not out.exists()
    assert err.startswith(f"noc inverse-dynamics: error: {traj}: ") and message in err
    assert err.count("\n") == 1


def test_a_trajectory_beyond_the_size_limit_is_refused_unread(tmp_path, capsys, monkeypatch):
    traj = write(tmp_path / "motion.csv", ["t", "crank"], [T, QA])
    monkeypatch.setattr(noc.cli._trajectory, "MAX_CSV_BYTES", 100)
    status, _, err = run(["inverse-dynamics", *MJCF, "--trajectory", str(traj), "--output",
                          str(tmp_path / "f.csv")], capsys)
    assert status == 2 and f"{traj.stat().st_size} bytes; at most 100 are accepted" in err


def test_robot_errors_are_one_line(tmp_path, capsys):
    status, _, err = run(["info", "--mjcf", str(LOADERS / "fourbar_two_top.xml")], capsys)
    assert status == 2 and err.count("\n") == 1
    assert err.startswith(f"noc info: error: {LOADERS / 'fourbar_two_top.xml'}:14: 2 top-level")
    status, _, err = run(["info"], capsys)
    assert status == 2 and "give the robot as --urdf FILE" in err
    status, _, err = run(["info", *MJCF, "--closures", "x.yaml"], capsys)
    assert status == 2 and "--closures is for a URDF" in err
    status, _, err = run(["info", "--urdf", str(LOADERS / "fourbar_onshape.urdf")], capsys)
    assert status == 2 and "--actuated" in err
    status, _, err = run(["info", *MJCF, "--actuated", "crank,,"], capsys)
    assert status == 2 and "give joint names separated by commas" in err
    status, _, err = run(["inverse-dynamics", *MJCF], capsys)
    assert status == 2 and err.startswith("noc inverse-dynamics: error: the following "
                                          "arguments are required")
    assert "(see noc inverse-dynamics --help)" in err


def test_debug_shows_the_traceback(capsys):
    with pytest.raises(noc.InvalidFile):
        main(["info", "--mjcf", str(LOADERS / "fourbar_two_top.xml"), "--debug"])
    with pytest.raises(noc.InvalidFile):
        main(["--debug", "info", "--mjcf", str(LOADERS / "fourbar_two_top.xml")])


def test_python_dash_m_noc(tmp_path):
    done = subprocess.run([sys.executable, "-m", "noc", "info", *MJCF], capture_output=True,
                          text=True, timeout=120, cwd=tmp_path)
    assert done.returncode == 0 and "actuated joints: 1" in done.stdout
    done = subprocess.run([sys.executable, "-m", "noc", "info", "--mjcf", "none.xml"],
                          capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert done.returncode == 2
    assert done.stderr == "noc info: error: none.xml: no such file\n"


def test_info_gives_each_actuated_joint_its_unit(capsys):
    # Pinocchio names prismatic joints PZ, PrismaticUnaligned, ...: the unit comes from the
    # joint's motion subspace, not from the name
    from common import ROOT

    assert main(["info", "--mjcf", str(ROOT / "robots" / "psp3" / "psp3.xml")]) == 0
    out = capsys.readouterr().out
    assert all(f"       a{i} [N]\n" in out for i in (1, 2, 3)), out
    assert main(["info", "--urdf", str(DATA / "loaders" / "fourbar_epr" / "robot.urdf"),
                 "--closures", str(DATA / "loaders" / "fourbar_epr" / "robot.yaml")]) == 0
    assert "crank [N m]" in capsys.readouterr().out
