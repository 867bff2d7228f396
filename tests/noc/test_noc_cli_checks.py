"""noc inverse-dynamics' checks, limits and --q-guess; noc info's file pose; noc view.

Each printed check fails on a planted fault (exit status 1); the limit warnings name the
joint, the peak, the limit and the samples; ``--q-guess`` picks the assembly mode as the API's
``q_guess`` does; an unreachable sample is named by its file, line and time.
"""

import dataclasses
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from common import DATA, ROOT
from processes import alive, listening

import noc
from noc.cli import main

FOURBAR = DATA / "loaders" / "fourbar.xml"
MJCF = ["--mjcf", str(FOURBAR)]
EPR = ["--urdf", str(DATA / "loaders" / "fourbar_epr" / "robot.urdf"),
       "--closures", str(DATA / "loaders" / "fourbar_epr" / "robot.yaml")]
FIVEBAR = ["--urdf", str(ROOT / "robots" / "fivebar" / "fivebar.urdf"),
           "--closures", str(ROOT / "robots" / "fivebar" / "fivebar.yaml")]
T = np.linspace(0.0, 2.0, 201)
QA, DQA, DDQA = 0.3 * np.sin(2 * T), 0.6 * np.cos(2 * T), -1.2 * np.sin(2 * T)
#: The other assembly of the four-bar at crank = 0 (the loader's reference, the closed pose
#: nearest the zero pose with every joint free, has knee > 0).
OTHER_MODE = "0,-0.6341838408,-1.094677266"


def write(path, header, columns):
    rows = [",".join(header)] + [",".join(repr(float(x)) for x in row)
                                 for row in np.column_stack(columns)]
    path.write_text("\n".join(rows) + "\n")
    return path


def motion(tmp_path):
    return write(tmp_path / "motion.csv", ["t", "crank", "dcrank", "ddcrank"],
                 [T, QA, DQA, DDQA])


def run(argv, capsys):
    status = main(argv)
    out, err = capsys.readouterr()
    return status, out, err


def forces(path):
    return np.loadtxt(path, delimiter=",", skiprows=1)[:, 1]


# ------------------------------------------------------------------------------ checks


def test_the_checks_pass_with_thresholds_and_units(tmp_path, capsys):
    out = tmp_path / "f.csv"
    status, stdout, err = run(["inverse-dynamics", *MJCF, "--trajectory", str(motion(tmp_path)),
                               "-o", str(out), "--quiet"], capsys)
    assert status == 0 and err == "", err
    assert "201 samples over 2 s; peak |tau|: crank " in stdout and " N m\n" in stdout
    assert "checks (at 101 of the 201 samples):" in stdout
    rows = [ln for ln in stdout.splitlines() if ln.endswith(("PASS", "FAIL"))]
    assert [ln.split("  ")[1].strip() for ln in rows] == [
        "constraintDynamics reproduces the motion", "closures hold: position |phi(q)|",
        "closures hold: velocity |Phi dq|", "closures hold: acceleration |Phi ddq + gamma|"]
    for line in rows:
        residual, threshold, verdict = line.split()[-3:]
        assert verdict == "PASS" and float(threshold) == 1e-9 and float(residual) < 1e-11
    # the forces themselves: the API's, and Pinocchio's constraintDynamics agrees with them
    chain = noc.chain_from_mjcf(FOURBAR)
    tau = noc.inverse_dynamics(chain, QA[:, None], DQA[:, None], DDQA[:, None])[:, 0]
    assert np.abs(forces(out) - tau).max() <= 1e-12 * np.abs(tau).max()
    check = noc.check_constraint_dynamics(chain, QA[::20, None], DQA[::20, None],
                                          DDQA[::20, None], tau_a=forces(out)[::20, None])
    assert check.ok(1e-9)


def test_no_check_skips_the_checks(tmp_path, capsys):
    status, stdout, _ = run(["inverse-dynamics", *MJCF, "--trajectory", str(motion(tmp_path)),
                             "-o", str(tmp_path / "f.csv"), "--no-check"], capsys)
    assert status == 0 and "checks: not run (--no-check)" in stdout and "PASS" not in stdout


def _planted(field, delta):
    """inverse_dynamics_result with one field of its result perturbed (a planted fault)."""
    real = noc.inverse_dynamics_result

    def faulty(*args, **kwargs):
        res = real(*args, **kwargs)
        value = getattr(res, field).copy()
        value[..., -1] += delta
        return dataclasses.replace(res, **{field: value})

    return faulty


@pytest.mark.parametrize("field, delta, failing", [
    ("tau_a", 1e-6, "constraintDynamics reproduces the motion"),
    ("q", 1e-7, "closures hold: position |phi(q)|"),
    ("dq", 1e-7, "closures hold: velocity |Phi dq|"),
    ("ddq", 1e-7, "closures hold: acceleration |Phi ddq + gamma|")])
def test_each_check_fails_on_a_planted_fault(tmp_path, capsys, monkeypatch, field, delta,
                                             failing):
    monkeypatch.setattr(noc, "inverse_dynamics_result", _planted(field, delta))
    out = tmp_path / "f.csv"
    status, stdout, err = run(["inverse-dynamics", *MJCF, "--trajectory", str(motion(tmp_path)),
                               "-o", str(out), "--quiet"], capsys)
    assert status == 1, (stdout, err)
    line = next(ln for ln in stdout.splitlines() if failing in ln)
    assert line.endswith("FAIL"), stdout
    assert err.startswith("noc inverse-dynamics: error: ") and "check(s) FAILED: " in err
    assert failing in err
    if field == "tau_a":  # a wrong force: only Pinocchio's dynamics sees it
        assert "1 check(s) FAILED" in err
    assert err.count("\n") == 1 and "line " in err and "(t = " in err
    assert out.exists()  # written, then reported as untrustworthy


# ------------------------------------------------------------------------------ limits


def test_forces_beyond_the_urdf_effort_limit_are_named(tmp_path, capsys):
    status, _, err = run(["inverse-dynamics", *EPR, "--trajectory", str(motion(tmp_path)),
                          "-o", str(tmp_path / "f.csv")], capsys)
    tau = forces(tmp_path / "f.csv")
    k = int(np.argmax(np.abs(tau)))
    over = np.flatnonzero(np.abs(tau) > 1.0)
    assert status == 0
    warnings = [ln for ln in err.splitlines() if "warning" in ln]
    assert warnings[0] == (
        f"noc inverse-dynamics: warning: crank: peak |tau| {abs(tau[k]):.6g} N m at t = "
        f"{T[k]:.6g} s exceeds the limit 1 N m ({EPR[1]} <limit effort>) at {over.size} of 201 "
        f"samples, lines {over[0] + 2} to {over[-1] + 2} (t = {T[over[0]]:.6g} to "
        f"{T[over[-1]]:.6g} s)")
    # the speed limit of 1 rad/s is not exceeded (peak 0.6 rad/s): no warning for it
    assert len(warnings) == 1


@pytest.mark.parametrize("actuator, limit", [
    ('<motor name="m" joint="crank" gear="2" ctrlrange="-1.5 1.5"/>', 3.0),
    ('<general name="m" joint="crank" gear="1" forcerange="-2.5 2"/>', 2.5),
    (None, None)])
def test_mjcf_force_limits(tmp_path, capsys, actuator, limit):
    text = FOURBAR.read_text()
    if actuator is not None:
        text = text.replace('<motor name="crank_motor" joint="crank" gear="1"/>', actuator)
    robot = tmp_path / "robot.xml"
    robot.write_text(text)
    status, _, err = run(["inverse-dynamics", "--mjcf", str(robot), "--trajectory",
                          str(motion(tmp_path)), "-o", str(tmp_path / "f.csv")], capsys)
    peak = np.abs(forces(tmp_path / "f.csv")).max()
    assert status == 0
    if limit is None:
        assert err == ""
    else:
        assert peak > limit  # the motion needs more than the file allows
        assert f"exceeds the limit {limit:g} N m ({robot} <" in err


def test_the_summary_gives_newtons_for_prismatic_joints(tmp_path, capsys):
    t = np.linspace(0.0, 1.0, 21)
    a = 0.5 + 0.01 * np.sin(t)
    cols = [t, a, a, a, 0.01 * np.cos(t), 0.01 * np.cos(t), 0.01 * np.cos(t),
            -0.01 * np.sin(t), -0.01 * np.sin(t), -0.01 * np.sin(t)]
    traj = write(tmp_path / "m.csv", ["t", "a1", "a2", "a3", "da1", "da2", "da3", "dda1",
                                      "dda2", "dda3"], cols)
    status, stdout, err = run(["inverse-dynamics", "--mjcf",
                               str(ROOT / "robots" / "psp3" / "psp3.xml"), "--trajectory",
                               str(traj), "-o", str(tmp_path / "f.csv")], capsys)
    assert status == 0, err
    summary = next(ln for ln in stdout.splitlines() if "peak |tau|" in ln)
    assert summary.count(" N") == 3 and " N m" not in summary


# ------------------------------------------------------------------------------ --q-guess


def test_q_guess_picks_the_other_assembly_as_the_api_does(tmp_path, capsys):
    traj = motion(tmp_path)
    out = tmp_path / "f.csv"
    status, stdout, _ = run(["inverse-dynamics", *MJCF, "--trajectory", str(traj), "-o",
                             str(out), "--q-guess", OTHER_MODE], capsys)
    assert status == 0
    assert ("assembly mode - (--q-guess's) at the first sample (t = 0 s): knee = -0.634184, "
            "rocker = -1.09468") in stdout
    chain = noc.chain_from_mjcf(FOURBAR)
    guess = np.array([float(x) for x in OTHER_MODE.split(",")])
    tau = noc.inverse_dynamics(chain, QA[:, None], DQA[:, None], DDQA[:, None],
                               q_guess=guess)[:, 0]
    assert np.abs(forces(out) - tau).max() <= 1e-12 * np.abs(tau).max()
    default = noc.inverse_dynamics(chain, QA[:, None], DQA[:, None], DDQA[:, None])[:, 0]
    assert np.abs(default - tau).max() > 0.1  # the other mode's forces really differ


def test_a_negative_first_value_of_q_guess_is_taken_with_an_equals_sign(tmp_path, capsys):
    status, stdout, err = run(["inverse-dynamics", *MJCF, "--trajectory", str(motion(tmp_path)),
                               "-o", str(tmp_path / "f.csv"), "--q-guess=-0.0,0.63,1.09"],
                              capsys)
    assert status == 0 and "knee = 0.634184" in stdout, err


def test_q_guess_is_carried_over_the_chunks(tmp_path, capsys, monkeypatch):
    import noc.cli.inverse_dynamics as command

    monkeypatch.setattr(command, "CHUNK", 7)
    out = tmp_path / "f.csv"
    assert run(["inverse-dynamics", *MJCF, "--trajectory", str(motion(tmp_path)), "-o",
                str(out), "--q-guess", OTHER_MODE], capsys)[0] == 0
    chain = noc.chain_from_mjcf(FOURBAR)
    guess = np.array([float(x) for x in OTHER_MODE.split(",")])
    tau = noc.inverse_dynamics(chain, QA[:, None], DQA[:, None], DDQA[:, None],
                               q_guess=guess)[:, 0]
    assert np.abs(forces(out) - tau).max() <= 1e-12 * np.abs(tau).max()


@pytest.mark.parametrize("value, message", [
    ("0,1", "--q-guess has 2 values; give nq = 3, in the order crank, knee, rocker"),
    ("0,nan,1", "--q-guess: 'nan' for knee is not a finite decimal number"),
    ("0,1,1e999", "--q-guess: '1e999' for rocker is not a finite decimal number"),
    ("0,x,1", "'x' for knee")])
def test_bad_q_guess_is_one_line(tmp_path, capsys, value, message):
    status, stdout, err = run(["inverse-dynamics", *MJCF, "--trajectory",
                               str(motion(tmp_path)), "-o", str(tmp_path / "f.csv"),
                               f"--q-guess={value}"], capsys)
    assert status == 2 and err.count("\n") == 1 and message in err, err
    assert not (tmp_path / "f.csv").exists()


def test_an_unreachable_sample_names_its_line_and_time_and_advises_q_guess(tmp_path, capsys):
    t = np.arange(8.0)
    th1, th2 = np.zeros(8), np.zeros(8)
    th1[3], th2[3] = 1.0, -1.0  # outside the five-bar's workspace
    zero = np.zeros(8)
    traj = write(tmp_path / "motion.csv", ["t", "theta1", "theta2", "dtheta1", "dtheta2",
                                           "ddtheta1", "ddtheta2"], [t, th1, th2, zero, zero,
                                                                     zero, zero])
    status, _, err = run(["inverse-dynamics", *FIVEBAR, "--trajectory", str(traj), "-o",
                          str(tmp_path / "f.csv")], capsys)
    assert status == 2 and err.count("\n") == 1
    assert err.startswith(f"noc inverse-dynamics: error: {traj}, line 5 (t = 3 s): the loop "
                          "closures did not converge")
    assert "--q-guess with nq = 4 values" in err and "q_guess" not in err.replace("--q-guess", "")
    assert "sample 3" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["motion.csv"]


# ------------------------------------------------------------------------------ info


def test_info_reports_the_open_file_pose_and_the_configuration_names(capsys):
    status, out, _ = run(["info", *MJCF], capsys)
    assert status == 0
    chain = noc.chain_from_mjcf(FOURBAR)
    q0 = pin.neutral(chain.model)
    r = np.linalg.norm(chain.residual(q0))
    move = pin.difference(chain.model, q0, chain.q_reference)
    assert r > 0.1  # the fixture's zero pose is open
    assert "the file's pose does not close the loops; closure residuals there [m, rad]:" in out
    assert f"    1  coupler_tip -- rocker_tip: {r:.3g}\n" in out
    assert (f"closing it moved the joints by up to {np.abs(move).max():.6g} rad "
            f"({chain.velocity_names[int(np.argmax(np.abs(move)))]})") in out
    assert "configuration (--q-guess order, nq = 3), at the reference pose:" in out
    for name, value in zip(["crank", "knee", "rocker"], chain.q_reference, strict=True):
        assert f"       {name} = {value:.10g}\n" in out
    status, out, _ = run(["info", *FIVEBAR], capsys)
    assert status == 0 and "the file's pose closes the loops" in out


# ------------------------------------------------------------------------------ view


def test_view_exports_a_self_contained_page_in_the_completed_assembly(tmp_path, capsys):
    page = tmp_path / "v.html"
    status, out, err = run(["view", *MJCF, "--trajectory", str(motion(tmp_path)), "--html",
                            str(page), "--q-guess", OTHER_MODE], capsys)
    assert status == 0, err
    assert out.splitlines()[0] == ("assembly mode - (--q-guess's) at the first sample (t = 0 s)"
                                   ": knee = -0.634184, rocker = -1.09468")
    html = page.read_text(encoding="utf-8")
    assert html.lstrip().startswith("<!DOCTYPE html>") and page.stat().st_size > 100_000
    assert "<script src" not in html and "<link " not in html  # opens offline
    assert sorted(p.name for p in tmp_path.iterdir()) == ["motion.csv", "v.html"]
    status, _, err = run(["view", *MJCF, "--html", str(page)], capsys)
    assert status == 2 and "exists; use --force" in err
    status, out, _ = run(["view", *MJCF, "--html", str(page), "--force"], capsys)
    assert status == 0 and "knee = 0.134615, rocker = 0.964812" in out
    status, out, _ = run(["view", *MJCF, "--html", str(page), "--force", "--q-guess",
                          OTHER_MODE], capsys)  # a pose, no motion: the other assembly
    assert status == 0 and "knee = -0.634184, rocker = -1.09468" in out
    status, _, err = run(["view", *MJCF, "--html", str(tmp_path / "v.txt")], capsys)
    assert status == 2 and "must end in .html" in err


@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs Linux /proc")
def test_the_live_view_listens_on_loopback_only_and_stops_on_sigterm(tmp_path):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT),
                                                       os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.Popen([sys.executable, "-m", "noc", "view", *MJCF, "--no-browser"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            cwd=tmp_path)
    try:
        first = proc.stdout.readline()
        line = proc.stdout.readline()
        assert first.startswith("assembly mode + (the reference pose's) at the first sample"), \
            (first, proc.stderr.read())
        assert line.startswith("viewer at http://127.0.0.1:"), line
        pid = int(line.rsplit("pid ", 1)[1].rstrip(")\n"))
        deadline = time.monotonic() + 30
        sockets = listening(pid)
        while len(sockets) < 2 and time.monotonic() < deadline:
            time.sleep(0.1)
            sockets = listening(pid)
        assert len(sockets) >= 2 and all(a == "127.0.0.1" for a, _ in sockets), sockets
        proc.send_signal(signal.SIGTERM)
        proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0
    deadline = time.monotonic() + 10
    while alive(pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not alive(pid)


def test_the_missing_viewer_hint_gives_both_install_commands(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "meshcat", None)
    status, _, err = run(["view", *MJCF, "--html", str(tmp_path / "v.html")], capsys)
    assert status == 2 and err.count("\n") == 1
    assert 'pip install "psp3-noc[viz]"' in err and 'pip install ".[viz]"' in err
    assert not (tmp_path / "v.html").exists()


def test_a_check_object_prints_a_short_summary():
    chain = noc.chain_from_mjcf(FOURBAR)
    qa, dqa, ddqa = QA[:50, None], DQA[:50, None], DDQA[:50, None]
    check = noc.check_constraint_dynamics(chain, qa, dqa, ddqa)
    text = repr(check)
    assert text.startswith("ConstraintDynamicsCheck(50 samples: acceleration error ")
    assert text.endswith("PASS at 1e-9)") and len(text) < 200 and "array" not in text
    assert f"{check.acceleration_error.max():.2e}" in text
    tau = noc.inverse_dynamics(chain, qa, dqa, ddqa) + 1e-6  # a planted fault
    bad = noc.check_constraint_dynamics(chain, qa, dqa, ddqa, tau_a=tau)
    assert repr(bad).endswith("FAIL at 1e-9)") and str(bad) == repr(bad)


def test_speeds_beyond_the_urdf_velocity_limit_are_named(tmp_path, capsys):
    t = np.linspace(0.0, 2.0, 201)
    qa, dqa, ddqa = 0.3 * np.sin(5 * t), 1.5 * np.cos(5 * t), -7.5 * np.sin(5 * t)
    traj = write(tmp_path / "fast.csv", ["t", "crank", "dcrank", "ddcrank"], [t, qa, dqa, ddqa])
    status, _, err = run(["inverse-dynamics", *EPR, "--trajectory", str(traj), "-o",
                          str(tmp_path / "f.csv")], capsys)
    over = np.flatnonzero(np.abs(dqa) > 1.0)
    k = int(np.argmax(np.abs(dqa)))
    assert status == 0
    line = next(ln for ln in err.splitlines() if "|speed|" in ln)
    assert line == (
        f"noc inverse-dynamics: warning: crank: peak |speed| {abs(dqa[k]):.6g} rad/s at t = "
        f"{t[k]:.6g} s exceeds the limit 1 rad/s ({EPR[1]} <limit velocity>) at {over.size} of "
        f"201 samples, lines {over[0] + 2} to {over[-1] + 2} (t = {t[over[0]]:.6g} to "
        f"{t[over[-1]]:.6g} s)")
