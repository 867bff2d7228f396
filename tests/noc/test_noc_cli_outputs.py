"""The output rules shared by the noc and psp3 command lines (noc.cli.output, .signals).

Each rule is run through the real commands: the umask gives the file's mode, ``-`` is the
standard output for noc (refused by psp3), a 254-character name works, and SIGTERM or SIGHUP
during the write leaves neither a partial output nor a temporary file, with exit status 143.
"""

import os
import resource
import signal
import stat
import subprocess
import sys
import time

import numpy as np
import pytest
from common import DATA, ROOT

import noc.cli.inverse_dynamics as inverse_dynamics_command
from noc.cli import main as noc_main
from noc.cli.output import OutputError, OutputExists, atomic_path, check_writable
from psp3_pin.cli import main as psp3_main

MJCF = ["--mjcf", str(DATA / "loaders" / "fourbar.xml")]
ENV = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))


def motion(path, n, duration=None):
    t = np.linspace(0.0, duration or n / 100.0, n)
    qa = 0.3 * np.sin(2.0 * t)
    with open(path, "w") as fh:
        fh.write("t,crank\n")
        fh.writelines(f"{a!r},{b!r}\n" for a, b in zip(t.tolist(), qa.tolist(), strict=True))
    return path


@pytest.fixture
def umask():
    """Set a umask for one test (restored afterwards)."""
    old = os.umask(0o022)
    os.umask(old)
    yield lambda mask: os.umask(mask)
    os.umask(old)


@pytest.mark.parametrize("mask, mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_outputs_respect_the_umask_in_both_commands(tmp_path, capsys, umask, mask, mode):
    traj = motion(tmp_path / "motion.csv", 50)
    umask(mask)
    out = tmp_path / "forces.csv"
    assert noc_main(["inverse-dynamics", *MJCF, "--trajectory", str(traj), "-o", str(out),
                     "--quiet"]) == 0
    assert stat.S_IMODE(out.stat().st_mode) == mode
    out2 = tmp_path / "psp3.csv"
    assert psp3_main(["inverse-dynamics", "-t", "seed", "--samples", "5", "-o", str(out2),
                      "--quiet"]) == 0
    assert stat.S_IMODE(out2.stat().st_mode) == mode


def test_dash_writes_the_csv_to_standard_output_and_the_report_to_stderr(tmp_path, capsys):
    traj = motion(tmp_path / "motion.csv", 50)
    assert noc_main(["inverse-dynamics", *MJCF, "--trajectory", str(traj), "-o", "-",
                     "--quiet"]) == 0
    out, err = capsys.readouterr()
    lines = out.splitlines()
    assert lines[0] == "t,tau_crank" and len(lines) == 51
    assert np.array([ln.split(",") for ln in lines[1:]], dtype=float).shape == (50, 2)
    assert "wrote the standard output" in err and "PASS" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["motion.csv"]  # no file named '-'
    # psp3 refuses it, in one line
    assert psp3_main(["inverse-dynamics", "-t", "seed", "--samples", "5", "-o", "-"]) == 2
    assert "standard output ('-') is not supported" in capsys.readouterr().err
    with pytest.raises(OutputError, match="not supported"):
        check_writable("-", False)


def test_a_254_character_output_name_works(tmp_path, capsys):
    traj = motion(tmp_path / "motion.csv", 50)
    name = "f" * 250 + ".csv"
    assert len(name) == 254
    out = tmp_path / name
    assert noc_main(["inverse-dynamics", *MJCF, "--trajectory", str(traj), "-o", str(out),
                     "--quiet"]) == 0, capsys.readouterr().err
    assert out.read_text().startswith("t,tau_crank\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["motion.csv", name])
    out2 = tmp_path / ("p" * 250 + ".csv")
    assert psp3_main(["inverse-dynamics", "-t", "seed", "--samples", "5", "-o", str(out2),
                      "--quiet"]) == 0
    assert out2.exists()


def test_exclusive_create_and_temporary_file_removed_on_error(tmp_path):
    path = tmp_path / "x.csv"
    with pytest.raises(OutputExists), atomic_path(path, overwrite=False) as tmp:
        tmp.write_text("mine\n")
        path.write_text("other\n")
    assert path.read_text() == "other\n" and [p.name for p in tmp_path.iterdir()] == ["x.csv"]
    with pytest.raises(RuntimeError), atomic_path(tmp_path / "y.csv") as tmp:
        tmp.write_text("partial")
        raise RuntimeError
    assert [p.name for p in tmp_path.iterdir()] == ["x.csv"]


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP])
def test_a_signal_during_the_write_leaves_no_file_behind(tmp_path, signum):
    # the real command on a motion long enough that it is still writing when the signal
    # comes: the temporary file beside the output has its first chunks
    traj = motion(tmp_path / "motion.csv", 40_000)
    out = tmp_path / "forces.csv"
    proc = subprocess.Popen([sys.executable, "-m", "noc", "inverse-dynamics", *MJCF,
                             "--trajectory", str(traj), "-o", str(out), "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV,
                            cwd=tmp_path)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            if [p for p in tmp_path.iterdir() if p.name.startswith(".forces.csv.")
                    and not p.name.endswith(".probe") and p.stat().st_size > 0]:
                break
            time.sleep(0.01)
        assert proc.poll() is None, proc.communicate()
        proc.send_signal(signum)
        stdout, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 143, err
    assert err == "noc inverse-dynamics: terminated\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["motion.csv"]


RSS = ("import resource, sys\n"
       "from noc.cli import main\n"
       "code = main(sys.argv[1:])\n"
       "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, file=sys.stderr)\n"
       "sys.exit(code)\n")


def _peak_rss(tmp_path, n):
    """Peak RSS [bytes] of a real noc inverse-dynamics run of n samples, in a subprocess."""
    traj = motion(tmp_path / f"m{n}.csv", n)
    done = subprocess.run([sys.executable, "-c", RSS, "inverse-dynamics", *MJCF,
                           "--trajectory", str(traj), "-o", str(tmp_path / f"f{n}.csv"),
                           "--quiet", "--no-check"], capture_output=True, text=True, env=ENV,
                          timeout=600)
    assert done.returncode == 0, done.stderr
    return int(done.stderr.strip().splitlines()[-1]) * 1024  # ru_maxrss is in KiB on Linux


def test_memory_stays_flat_with_ten_times_the_samples(tmp_path):
    small, large = 2_000, 20_000
    rss_small, rss_large = _peak_rss(tmp_path, small), _peak_rss(tmp_path, large)
    assert rss_large < 1.5 * rss_small, (rss_small, rss_large)
    # the growth per sample: about 135 bytes measured (the arrays of the motion); the command
    # before it streamed (every row a Python list, the output text built whole) measured 415
    per_sample = (rss_large - rss_small) / (large - small)
    assert per_sample < 300, per_sample
    assert per_sample < inverse_dynamics_command.BYTES_PER_SAMPLE  # the estimate is an upper bound
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss > 0


def test_a_long_run_shows_a_progress_bar_unless_quiet(tmp_path, capsys, monkeypatch):
    traj = motion(tmp_path / "motion.csv", 300)
    monkeypatch.setattr(inverse_dynamics_command, "LONG_RUN", 100)  # this run is "long"
    monkeypatch.setattr(inverse_dynamics_command, "CHUNK", 50)
    args = ["inverse-dynamics", *MJCF, "--trajectory", str(traj), "--force", "-o",
            str(tmp_path / "f.csv")]
    assert noc_main(args) == 0
    err = capsys.readouterr().err
    assert "inverse dynamics: " in err and "/300 [" in err  # tqdm's bar, on stderr
    assert noc_main([*args, "--quiet"]) == 0
    assert capsys.readouterr().err == ""
    monkeypatch.setattr(inverse_dynamics_command, "LONG_RUN", 10_000)  # short, not a TTY
    assert noc_main(args) == 0
    assert capsys.readouterr().err == ""


def test_a_run_beyond_the_memory_is_refused_before_it_starts(tmp_path, capsys, monkeypatch):
    import noc.cli.resources

    traj = motion(tmp_path / "motion.csv", 300)
    monkeypatch.setattr(noc.cli.resources, "available_memory", lambda: 100_000)
    out = tmp_path / "f.csv"
    assert noc_main(["inverse-dynamics", *MJCF, "--trajectory", str(traj), "-o",
                     str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("noc inverse-dynamics: error: 300 samples need about ")
    assert "use fewer samples" in err and err.count("\n") == 1 and not out.exists()


def test_the_memory_check_comes_before_the_file_is_parsed(tmp_path, capsys, monkeypatch):
    import noc.cli.resources

    traj = motion(tmp_path / "motion.csv", 5_000)
    with open(traj, "a") as fh:
        fh.write("oops,1\n")  # parsing would stop here with another error
    need = 5_000 * inverse_dynamics_command.BYTES_PER_SAMPLE
    monkeypatch.setattr(noc.cli.resources, "available_memory", lambda: need)
    assert noc_main(["inverse-dynamics", *MJCF, "--trajectory", str(traj), "-o",
                     str(tmp_path / "f.csv")]) == 2
    err = capsys.readouterr().err
    assert "samples need about" in err and "oops" not in err
    monkeypatch.setattr(noc.cli.resources, "available_memory", lambda: 100 * need)
    assert noc_main(["inverse-dynamics", *MJCF, "--trajectory", str(traj), "-o",
                     str(tmp_path / "f.csv")]) == 2
    assert "line 5002, column t: 'oops' is not a finite decimal number" in capsys.readouterr().err
