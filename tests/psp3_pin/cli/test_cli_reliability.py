"""The reliability audit of the command line, case by case (issue: no input overwritten, no
device replaced, no hang, no open port, verdicts a user can trust).

``test_every_audit_case_in_one_go`` runs the whole list of command-line cases in one test, so
that a later change cannot bring one back unseen; the tests below it go deeper on the cases
that need a subprocess, a signal, a socket or a planted fault.
"""

import csv
import math
import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from common import ROOT
from processes import listening

import noc.cli.resources
from psp3_pin import Psp3, Psp3Params
from psp3_pin._io import OutputExists, atomic_path, write_csv
from psp3_pin.cli import main
from psp3_pin.errors import InvalidParameter
from psp3_pin.trajectories import aggressive, seed


def write_positions(path, traj, derivatives=("da", "dda")):
    cols = ["t", "a1", "a2", "a3"] + [f"{d}{i}" for d in derivatives for i in (1, 2, 3)]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for k in range(len(traj.t)):
            row = [traj.t[k], *traj.a[k]]
            for d in derivatives:
                row += list(getattr(traj, d)[k])
            w.writerow([repr(float(x)) for x in row])


def stderr_line(capsys):
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    return lines[0]


@pytest.fixture
def files(tmp_path):
    """A work folder with an input trajectory, links to it, a FIFO and an existing output."""
    d = tmp_path
    traj = seed().sample(21)
    write_positions(d / "traj.csv", traj, derivatives=())
    os.symlink(d / "traj.csv", d / "link.csv")
    os.mkfifo(d / "fifo.csv")
    os.mkfifo(d / "fifo.html")
    os.symlink("/dev/null", d / "null.csv")
    write_positions(d / "partial.csv", traj, derivatives=("da",))
    with open(d / "underscore.csv", "w") as fh:
        fh.write("t,a1,a2,a3\n" + "".join(f"{k}.0,0.5,0.5,{'0.5' if k != 3 else '0_5'}\n"
                                          for k in range(8)))
    (d / "existing.csv").write_text("keep me\n")
    return d


def snapshot(d: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in d.iterdir()
            if p.is_file() and not p.is_symlink() and stat.S_ISREG(p.stat().st_mode)}


# (argv, exit status, words the one-line error must contain); {d} is the work folder
CASES = [
    # an input is never an output: every command that reads a file, links included, --force
    (["inverse-dynamics", "-t", "{d}/traj.csv", "-o", "{d}/traj.csv", "--force"], 2, "input"),
    (["inverse-dynamics", "-t", "{d}/traj.csv", "-o", "{d}/link.csv", "--force"], 2, "input"),
    (["inverse-dynamics", "-t", "{d}/link.csv", "-o", "{d}/traj.csv", "--force"], 2, "input"),
    (["inverse-dynamics", "-t", "{d}/traj.csv", "-o", "{d}/f.csv", "--plot", "{d}/../"
      "{name}/traj.csv", "--force"], 2, "suffix"),
    (["simulate", "-t", "{d}/traj.csv", "-o", "{d}/traj.csv", "--force"], 2, "input"),
    (["simulate", "-t", "{d}/link.csv", "-o", "{d}/traj.csv", "--force"], 2, "input"),
    (["view", "--trajectory", "{d}/traj.csv", "--html", "{d}/traj.csv", "--force"], 2,
     "must end in .html"),
    (["view", "--trajectory", "{d}/traj.csv", "--html", "{d}/traj.html", "--force"], 0, ""),
    (["view", "--trajectory", "{d}/traj.html", "--html", "{d}/traj.html", "--force"], 2,
     "input"),
    # outputs are regular files: a device, a FIFO, a link to a device, a directory
    (["inverse-dynamics", "-t", "seed", "--samples", "5", "-o", "/dev/null", "--force"], 2,
     "character device"),
    (["inverse-dynamics", "-t", "seed", "--samples", "5", "-o", "{d}/fifo.csv", "--force"], 2,
     "FIFO"),
    (["inverse-dynamics", "-t", "seed", "--samples", "5", "-o", "{d}/null.csv", "--force"], 2,
     "links to /dev/null"),
    (["urdf", "-o", "/dev/null", "--force"], 2, "regular file"),
    (["workspace", "--resolution", "2", "-o", "/dev/null", "--force"], 2, "regular file"),
    (["simulate", "-t", "seed", "-o", "/dev/null", "--force"], 2, "regular file"),
    (["view", "--html", "{d}/fifo.html", "--force"], 2, "FIFO"),
    (["urdf", "-o", "{d}", "--force"], 2, "directory"),
    # two outputs, one file
    (["inverse-dynamics", "-t", "seed", "--samples", "5", "-o", "{d}/x.png", "--plot",
      "{d}/x.png"], 2, "same file"),
    (["inverse-dynamics", "-t", "seed", "--samples", "5", "-o", "{d}/y.png", "--plot",
      "{d}/../{name}/y.png"], 2, "same file"),
    # no output without --force, an existing one is kept
    (["inverse-dynamics", "-t", "seed", "--samples", "5", "-o", "{d}/existing.csv"], 2,
     "--force"),
    (["urdf", "-o", "-"], 2, "standard output"),
    (["view", "--html", "{d}/x.txt"], 2, ".html"),
    # sizes
    (["inverse-dynamics", "-t", "seed", "--samples", "1000000000", "-o", "{d}/big.csv"], 2,
     "at most 100,000,000"),
    (["inverse-dynamics", "-t", "seed", "--samples", str(10**30), "-o", "{d}/big.csv"], 2,
     "integer"),
    (["simulate", "-t", "seed", "--samples", "100000000", "-o", "{d}/big.csv"], 2, "GiB"),
    # bounded numbers
    (["inverse-dynamics", "-t", "seed", "-o", "{d}/l.csv", "--lead", "1e-320"], 2, "--lead"),
    (["inverse-dynamics", "-t", "seed", "-o", "{d}/l.csv", "--lead", "0.005", "--efficiency",
      "1e-300"], 2, "--efficiency"),
    (["simulate", "-t", "seed", "-o", "{d}/s.csv", "--rtol", "1e-300"], 2, "--rtol"),
    (["simulate", "-t", "seed", "-o", "{d}/s.csv", "--kp", "1e308"], 2, "--kp"),
    (["simulate", "-t", "seed", "-o", "{d}/s.csv", "--kd", "nan"], 2, "finite"),
    (["view", "--trajectory", "seed", "--speed", "1e308", "--html", "{d}/v.html"], 2,
     "--speed"),
    (["workspace", "--tilt-max", "90"], 2, "--tilt-max"),
    # plain numbers: 1_0 is not 10
    (["urdf", "-o", "{d}/r.urdf", "--param", "slider_mass=1_0"], 2, "'_'"),
    (["kinematics", "inverse", "--z", "0.5", "--theta", "1_0", "--phi", "0"], 2, "'_'"),
    (["demo", "-o", "{d}/demo", "--samples", "1_001"], 2, "plain integer"),
    (["inverse-dynamics", "-t", "{d}/underscore.csv", "-o", "{d}/u.csv"], 2, "0_5"),
    # CSV derivative columns: all six or none
    (["inverse-dynamics", "-t", "{d}/partial.csv", "-o", "{d}/p.csv"], 2, "dda1"),
    # --debug after the command's name, and messages with plain numbers and short paths
    (["urdf", "-o", "{d}/r.urdf", "--param", "platform_mass=-0.4"], 2, "= -0.4:"),
    (["urdf", "--param", "slider_mass=0.7", "-o", "{d}/" + "x" * 200 + "/" + "y" * 100_000],
     2, "[...]"),
    # a motion past the actuator limits: computed, warned about, marked
    (["inverse-dynamics", "-t", "{d}/fast.csv", "-o", "{d}/fast_out.csv", "--quiet"], 0,
     "actuator limits"),
    # checks with verdicts: too few samples to judge the power balance is said, not passed
    (["demo", "-o", "{d}/demo3", "--samples", "3", "--quiet"], 0, ""),
]


def fast_motion_csv(path):
    """50 Hz on leg 1 (15.7 m/s, 5e3 m/s^2): past the 2 m/s and 500 N limits."""
    t = np.linspace(0.0, 0.02, 41)
    w = 2 * math.pi * 50.0
    a = np.tile([0.5, 0.5, 0.5], (41, 1))
    da, dda = np.zeros_like(a), np.zeros_like(a)
    a[:, 0] += 0.05 * np.sin(w * t)
    da[:, 0] = 0.05 * w * np.cos(w * t)
    dda[:, 0] = -0.05 * w**2 * np.sin(w * t)
    from psp3_pin.trajectories import Trajectory

    write_positions(path, Trajectory(t, a, da, dda))


def test_every_audit_case_in_one_go(files, capsys, monkeypatch):
    d = files
    fast_motion_csv(d / "fast.csv")
    monkeypatch.setattr(noc.cli.resources, "available_memory", lambda: 8 * 2**30)
    failures = []
    for argv, status, words in CASES:
        argv = [a.replace("{d}", str(d)).replace("{name}", d.name) for a in argv]
        before = snapshot(d)
        got = main(argv)
        out, err = capsys.readouterr()
        text = err.strip()
        where = "psp3 " + " ".join(a if len(a) < 80 else a[:30] + "..." + a[-30:] for a in argv)
        if got != status:
            failures.append(f"{where}: exit {got}, expected {status}: {text[:300]}")
            continue
        if "Traceback" in text or "np.float64" in text:
            failures.append(f"{where}: {text[:300]}")
        if status == 2:
            lines = [x for x in text.splitlines() if x.strip()]
            if len(lines) != 1 or words not in lines[0] or len(lines[0]) > 600:
                failures.append(f"{where}: expected one line with {words!r}: {text[:300]}")
            # nothing the user had is changed by a refused command
            after = snapshot(d)
            changed = [k for k in before if after.get(k) != before[k]]
            if changed:
                failures.append(f"{where}: changed {changed}")
        elif words and words not in text:
            failures.append(f"{where}: expected {words!r} on stderr: {text[:300]}")
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
    assert stat.S_ISFIFO(os.stat(d / "fifo.csv").st_mode)
    assert (d / "existing.csv").read_text() == "keep me\n"
    assert not [p.name for p in d.iterdir() if p.name.startswith(".")]  # no temporary file
    assert not failures, "\n".join(failures)


def test_limits_are_marked_in_the_csv(tmp_path, capsys):
    fast_motion_csv(tmp_path / "fast.csv")
    out = tmp_path / "out.csv"
    assert main(["inverse-dynamics", "-t", str(tmp_path / "fast.csv"), "-o", str(out),
                 "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "force on" in err and "speed on" in err and "limit 500 N" in err
    with open(out) as fh:
        rows = list(csv.DictReader(fh))
    speed = np.array([abs(float(r["da1"])) for r in rows])
    force = np.array([max(abs(float(r[f"tau{i}"])) for i in (1, 2, 3)) for r in rows])
    assert np.array_equal(np.array([float(r["over_speed"]) for r in rows]), speed > 2.0)
    assert np.array_equal(np.array([float(r["over_force"]) for r in rows]), force > 500.0)
    assert 0 < (speed > 2.0).sum() < len(rows)
    # within the limits: no warning, all zero
    assert main(["inverse-dynamics", "-t", "seed", "--samples", "11", "-o",
                 str(tmp_path / "s.csv"), "--quiet"]) == 0
    assert "warning" not in capsys.readouterr().err


def test_demo_with_three_samples_says_the_power_balance_cannot_be_judged(tmp_path, capsys):
    assert main(["demo", "-o", str(tmp_path / "d"), "--samples", "3", "--quiet"]) == 0
    line = [x for x in capsys.readouterr().out.splitlines() if "work =" in x][0]
    assert "n/a" in line and "needs at least 5 samples" in line
    assert main(["demo", "-o", str(tmp_path / "e"), "--samples", "7", "--quiet"]) == 0
    line = [x for x in capsys.readouterr().out.splitlines() if "work =" in x][0]
    assert "n/a" in line and "too coarse" in line
    assert main(["demo", "-o", str(tmp_path / "f"), "--samples", "101", "--quiet"]) == 0
    line = [x for x in capsys.readouterr().out.splitlines() if "work =" in x][0]
    assert line.split()[-1] == "PASS"


def test_demo_leaves_no_empty_directory_behind_a_failure(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(noc.cli.resources, "available_memory", lambda: 2**30)
    out = tmp_path / "new"
    assert main(["demo", "-o", str(out), "--samples", "50000000"]) == 2
    assert "GiB" in stderr_line(capsys)
    assert not out.exists()


def test_debug_works_after_the_command(capsys):
    with pytest.raises(Exception) as info:
        main(["kinematics", "--debug", "direct", "0.5", "1.5", "-0.5"])
    assert "workspace" in str(info.value)
    with pytest.raises(InvalidParameter):
        main(["urdf", "-o", "x.urdf", "--param", "slider_mass=-1", "--debug"])


def test_param_angles_are_degrees_and_psp3_params_lists_them(tmp_path, capsys):
    out = tmp_path / "r.urdf"
    assert main(["urdf", "-o", str(out), "--param", "angle_limit=30"]) == 0
    model = pin.buildModelFromUrdf(str(out))
    j = model.getJointId("theta1")
    idx = model.joints[j].idx_q
    assert model.upperPositionLimit[idx] == pytest.approx(math.radians(30.0), rel=1e-12)
    capsys.readouterr()
    assert main(["params"]) == 0
    text = capsys.readouterr().out
    for name in ["rail_radius", *Psp3Params.field_names()]:
        assert f"  {name} " in text
    line = [x for x in text.splitlines() if x.strip().startswith("angle_limit")][0]
    assert "deg" in line and "45" in line
    line = [x for x in text.splitlines() if x.strip().startswith("slider_mass")][0]
    assert "kg" in line and "0.5" in line


def test_outputs_follow_links_and_keep_them(tmp_path):
    target = tmp_path / "real.csv"
    target.write_text("old\n")
    link = tmp_path / "link.csv"
    os.symlink(target, link)
    assert main(["inverse-dynamics", "-t", "seed", "--samples", "5", "-o", str(link),
                 "--force", "--quiet"]) == 0
    assert link.is_symlink() and target.read_text().startswith("t,a1")


def test_exclusive_create_when_another_run_wrote_the_file_meanwhile(tmp_path):
    path = tmp_path / "race.csv"
    with pytest.raises(OutputExists):
        with atomic_path(path, overwrite=False) as tmp:
            tmp.write_text("mine\n")
            path.write_text("the other run\n")  # the other run finishes first
    assert path.read_text() == "the other run\n"
    assert [p.name for p in tmp_path.iterdir()] == ["race.csv"]
    write_csv(path, {"x": np.arange(3.0)}, overwrite=True)
    assert path.read_text().startswith("x\n0.0")


def test_sigterm_while_writing_removes_the_temporary_file(tmp_path):
    out = tmp_path / "forces.csv"
    code = ("import sys, time; import noc.cli.output as io, psp3_pin.cli._common as c\n"
            "io.CSV_CHUNK = 20\n"
            "c.Progress.__call__ = lambda self, done: time.sleep(0.02)\n"
            "from psp3_pin.cli import main\n"
            "sys.exit(main(sys.argv[1:]))\n")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH",
                                                                                 "")]))
    proc = subprocess.Popen([sys.executable, "-c", code, "inverse-dynamics", "-t", "seed",
                             "--samples", "4001", "--no-check", "-o", str(out), "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            if [p for p in tmp_path.iterdir() if p.name.startswith(".forces.csv.")
                    and not p.name.endswith(".probe") and p.stat().st_size > 0]:
                break
            time.sleep(0.01)
        assert proc.poll() is None, proc.communicate()
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 143 and "terminated" in err, err
    assert list(tmp_path.iterdir()) == []  # neither the output nor a hidden temporary file




@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs Linux /proc")
def test_the_live_viewer_listens_on_loopback_only():
    from psp3_pin.viz import Psp3Viewer

    with Psp3Viewer() as viewer:
        sockets = listening(viewer.server_pid)
        assert len(sockets) >= 2, sockets  # ZeroMQ and the web page
        assert all(addr == "127.0.0.1" for addr, _ in sockets), sockets
        assert viewer.url.startswith("http://127.0.0.1:")


@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs Linux /proc")
def test_view_host_option_binds_where_asked_and_warns():
    code = ("import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
            "from psp3_pin.cli import main; sys.exit(main(sys.argv[1:]))")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH",
                                                                                 "")]))
    # 127.0.0.2 is a loopback address that is not the default: the warning must show, and
    # the web page must listen there (and nowhere else)
    proc = subprocess.Popen([sys.executable, "-c", code, "view", "--no-browser", "--host",
                             "127.0.0.2"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env)
    try:
        line = proc.stdout.readline()
        assert line.startswith("viewer at http://127.0.0.2:"), line + proc.stderr.read()
        server = int(line.rsplit("pid", 1)[1].strip(" )\n"))
        addrs = {addr for addr, _ in listening(server)}
        assert addrs == {"127.0.0.1", "127.0.0.2"}, addrs  # ZeroMQ stays on 127.0.0.1
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=20) == 0
        assert "warning: the viewer listens on 127.0.0.2" in proc.stderr.read()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stdout.close()
        proc.stderr.close()


def test_foreign_exceptions_become_package_errors():
    with pytest.raises(InvalidParameter, match="finite"):
        Psp3Params(slider_mass=10**400)
    with pytest.raises(InvalidParameter):
        Psp3Params(rail_radii=(10**400, 0.18, 0.18))
    # messages show plain numbers, never np.float64(...)
    assert "= 0.4: bad" in str(InvalidParameter("x", np.float64(0.4), "bad"))
    assert "= (0.4, [1.0, 2.0]): bad" in str(InvalidParameter(
        "x", (np.float64(0.4), np.array([1.0, 2.0])), "bad"))
    with pytest.raises(InvalidParameter, match=r"= -0\.4: must be >= 0 kg"):
        Psp3Params(slider_mass=np.float64(-0.4))


def test_aggressive_forces_match_the_generic_route_through_the_command(tmp_path):
    import noc

    out = tmp_path / "f.csv"
    assert main(["inverse-dynamics", "-t", "aggressive", "--samples", "201", "-o", str(out),
                 "--quiet"]) == 0
    with open(out) as fh:
        rows = list(csv.DictReader(fh))
    tau = np.array([[float(r[f"tau{i}"]) for i in (1, 2, 3)] for r in rows])
    traj = aggressive().sample(201)
    ref = noc.inverse_dynamics(Psp3().chain("platform"), traj.a, traj.da, traj.dda)
    assert np.abs(tau - ref).max() <= 1e-12 * np.abs(ref).max()
