"""The Meshcat viewer: real-browser screenshots, no hangs, no server left behind, psp3 view.

The screenshots use Debian's chromium, headless with software WebGL. Without chromium these
tests are skipped, except on CI (the environment variable CI set), where they fail.
"""

import gc
import math
import os
import signal
import subprocess
import sys
import threading
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from psp3_pin import Psp3, Psp3Error, ShapeError, WorkspaceError
from psp3_pin.cli import main
from psp3_pin.errors import InvalidParameter
from psp3_pin.trajectories import Trajectory, aggressive, seed

pytest.importorskip("meshcat")

from browser import screenshot  # noqa: E402
from common import ROOT, one_line_error
from processes import alive, meshcat_children

from psp3_pin.viz.viewer import MESHCAT_MISSING, Psp3Viewer  # noqa: E402

TILT = (0.5, math.radians(-15.0), math.radians(10.0))  # z [m], theta, phi [rad]



# ------------------------------------------------------------------------------ helpers








def coloured(image: np.ndarray) -> np.ndarray:
    """Pixels of the robot's coloured parts (sliders, collars, platform): high chroma.

    The viewer's background, floor and rails are grey, so they do not count.
    """
    return image.max(axis=-1) - image.min(axis=-1) > 0.25






def within(seconds: float, fn, *args, **kwargs):
    """Run fn in a thread; fail (instead of hanging) if it takes longer than ``seconds``."""
    result, error = [], []

    def run():
        try:
            result.append(fn(*args, **kwargs))
        except BaseException as exc:  # re-raised below
            error.append(exc)

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    thread.join(seconds)
    if thread.is_alive():
        pytest.fail(f"{getattr(fn, '__name__', fn)} did not return within {seconds} s")
    if error:
        raise error[0]
    return result[0]



@pytest.fixture(scope="module")
def viewer():
    with Psp3Viewer() as v:
        yield v
    assert not alive(v.server_pid)


# ------------------------------------------------------------------------------ browser


def test_two_poses_and_an_animation_render_in_a_real_browser(chromium, viewer, tmp_path):
    pages = [tmp_path / f"{name}.html" for name in ("home", "tilt", "first", "anim")]
    home, tilt, first, anim = pages
    traj = aggressive().sample(201)
    viewer.display()
    viewer.export_html(home)
    viewer.display(task=TILT, forces=[8.2, 8.2, 8.2], show_frames=True)
    viewer.export_html(tilt)
    viewer.display(traj.a[0], show_frames=True)
    viewer.export_html(first)
    viewer.animate(traj, show_frames=True)  # the page plays it: 1.5 s later it has moved
    viewer.export_html(anim)
    viewer.display()
    for page in pages:
        text = page.read_text()
        assert "<!DOCTYPE html>" in text[:200]
        assert "<script src" not in text and "<link " not in text  # everything inlined

    images = {page.stem: screenshot(chromium, page, tmp_path) for page in pages}
    h, w = 600, 800
    for name, image in images.items():
        mask = coloured(image)
        middle = mask[int(0.05 * h):int(0.95 * h), int(0.15 * w):int(0.85 * w)]
        assert middle.mean() > 0.005, f"{name}: the robot is not visible"
        ys, xs = np.nonzero(mask)
        # framed: centred, and far larger than with meshcat's default camera (about 10 %)
        assert abs(xs.mean() / w - 0.5) < 0.15 and abs(ys.mean() / h - 0.5) < 0.2, name
        assert (xs.max() - xs.min()) / w > 0.2, f"{name}: the robot looks small"
    for a, b in (("home", "tilt"), ("home", "first"), ("first", "anim")):
        changed = np.abs(images[a] - images[b]).max(axis=-1) > 0.1
        assert changed.mean() > 0.003, f"{a} and {b} look the same"


# ------------------------------------------------------------------------------ no hangs


def test_display_animate_export_without_a_browser_do_not_hang(viewer, tmp_path):
    traj = aggressive().sample(101)
    within(20, viewer.display, task=TILT, forces=[1.0, -2.0, 3.0], show_frames=True)
    frames = within(20, viewer.animate, traj, forces=np.tile([8.0, 9.0, 10.0], (101, 1)))
    assert frames == 61
    path = within(20, viewer.export_html, tmp_path / "out.html")
    assert path.stat().st_size > 100_000
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # atomic: no temp
    within(20, viewer.display)


def test_animation_runs_at_real_time_times_speed(viewer, monkeypatch):
    import meshcat

    sent = []
    original = meshcat.Visualizer.set_animation

    def spy(self, animation, **options):
        sent.append((animation, options))
        return original(self, animation, **options)

    monkeypatch.setattr(meshcat.Visualizer, "set_animation", spy)  # __slots__: patch the class
    traj = seed().sample(201)  # 2 s
    for speed, fps, frames in ((1.0, 30, 61), (2.0, 30, 31), (0.5, 30, 121), (1.0, 10, 21)):
        assert viewer.animate(traj, speed=speed, fps=fps) == frames
        animation, options = sent[-1]
        assert options["play"] is True
        clip = next(iter(animation.clips.values()))
        assert clip.fps == fps
        last = max(track.frames[-1] for track in clip.tracks.values())
        assert last / fps == pytest.approx(traj.duration / speed, rel=1e-12)  # seconds played
    short = Trajectory(np.linspace(0.0, 1.05, 8), np.full((8, 3), 0.5), np.zeros((8, 3)),
                       np.zeros((8, 3)))
    assert viewer.animate(short, fps=30) == 33  # 0 .. 31 plus the last sample at 31.5
    viewer.display()


def test_bad_input_raises_clear_errors(viewer):
    with pytest.raises(ShapeError, match="forces"):
        viewer.display(forces=[1.0, 2.0])
    with pytest.raises(ShapeError, match="a"):
        viewer.display([0.5, 0.5])
    with pytest.raises(Psp3Error, match="not both"):
        viewer.display([0.5, 0.5, 0.5], task=TILT)
    with pytest.raises(WorkspaceError):
        viewer.display(task=(0.5, math.radians(60.0), 0.0))
    traj = seed().sample(11)
    with pytest.raises(ShapeError, match="forces"):
        viewer.animate(traj, forces=np.zeros((10, 3)))
    for kwargs in ({"speed": 0.0}, {"speed": math.inf}, {"fps": -1.0}, {"fps": 1000.0}):
        with pytest.raises(InvalidParameter):
            viewer.animate(traj, **kwargs)
    with pytest.raises(InvalidParameter):
        viewer.animate(traj.a)
    with pytest.raises(Psp3Error, match="does not exist"):
        viewer.export_html(Path("/nonexistent-dir/x.html"))
    viewer.display()


# ------------------------------------------------------------------------------ lifecycle


def test_close_stops_the_server_process():
    v = Psp3Viewer()
    pid = v.server_pid
    assert alive(pid) and v.server_alive()
    with urllib.request.urlopen(v.url, timeout=10) as reply:  # the live page is served
        assert reply.status == 200 and b"MeshCat" in reply.read()
    v.close()
    assert not alive(pid) and v.closed
    v.close()  # idempotent
    with pytest.raises(Psp3Error, match="closed"):
        v.display()
    with pytest.raises(Psp3Error, match="closed"):
        _ = v.url


def test_the_context_manager_stops_the_server_even_on_error():
    with pytest.raises(WorkspaceError):
        with Psp3Viewer(Psp3(), "platform") as v:
            pid = v.server_pid
            assert alive(pid)
            v.display([0.5, 0.5, 2.0])
    assert not alive(pid)


def test_a_forgotten_viewer_stops_its_server_when_collected():
    v = Psp3Viewer()
    pid = v.server_pid
    del v
    gc.collect()
    assert not alive(pid)


def test_the_server_stops_when_its_python_process_is_killed():
    code = ("import os, signal; from psp3_pin.viz import Psp3Viewer; v = Psp3Viewer(); "
            "print(v.server_pid, flush=True); os.kill(os.getpid(), signal.SIGKILL)")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH",
                                                                                 "")]))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60, env=env)
    pid = int(out.stdout.split()[0])
    deadline = time.monotonic() + 10
    while alive(pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not alive(pid), "the meshcat server outlived its (killed) parent"


def test_missing_meshcat_is_a_clear_error(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "meshcat", None)
    with pytest.raises(Psp3Error) as info:
        Psp3Viewer()
    assert str(info.value) == MESHCAT_MISSING
    assert main(["view", "--html", str(tmp_path / "x.html")]) == 2
    assert 'pip install "psp3-noc[viz]"' in one_line_error(capsys)
    assert not (tmp_path / "x.html").exists()


# ------------------------------------------------------------------------------ psp3 view


def test_psp3_view_html_writes_a_file_and_leaves_no_server(tmp_path, capsys):
    out = tmp_path / "pose.html"
    before = meshcat_children()
    argv = ["view", "--html", str(out), "--task", "0.5", "15", "-10", "--show-forces",
            "--show-frames"]
    assert main(argv) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    assert out.stat().st_size > 100_000 and "<title>psp3 viewer</title>" in out.read_text()
    assert meshcat_children() <= before

    # an existing file is only replaced with --force
    first = out.read_bytes()
    assert main(["view", "--html", str(out), "--pose", "0.52", "0.47", "0.50"]) == 2
    assert "--force" in one_line_error(capsys)
    assert out.read_bytes() == first
    assert main(["view", "--html", str(out), "--pose", "0.52", "0.47", "0.50", "--force"]) == 0
    assert out.read_bytes() != first
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]
    assert meshcat_children() <= before


def test_psp3_view_animates_a_trajectory_into_html(tmp_path, capsys):
    out = tmp_path / "seed.html"
    assert main(["view", "--trajectory", "seed", "--speed", "2", "--html", str(out)]) == 0
    assert "31 frames" in capsys.readouterr().out
    assert out.stat().st_size > 100_000


@pytest.mark.parametrize("args, message", [
    (["--pose", "0.5", "0.5"], "--pose expects 3 values"),
    (["--pose", "0.5", "0.5", "0.5", "0.5"], "--pose expects 3 values"),
    (["--pose", "0.5", "x", "0.5"], "not a number"),
    (["--pose", "0.5", "0.5", "0.9"], "outside the workspace"),
    (["--task", "0.5", "60", "0"], "outside the workspace"),
    (["--task", "0.5", "10"], "--task expects 3 values"),
    (["--pose", "0.5", "0.5", "0.5", "--task", "0.5", "0", "0"], "one of"),
    (["--trajectory", "no-such-file.csv"], "neither"),
    (["--speed", "2"], "--trajectory only"),
    (["--trajectory", "seed", "--speed", "0"], "--speed"),
    (["--cut", "nope"], "cut"),
])
def test_psp3_view_bad_input_is_one_line_and_status_2(tmp_path, capsys, args, message):
    out = tmp_path / "x.html"
    before = meshcat_children()
    assert main(["view", "--html", str(out), *args]) == 2
    assert message in one_line_error(capsys)
    assert not out.exists()
    assert meshcat_children() <= before


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["ctrl-c", "sigterm"])
def test_psp3_view_serves_until_interrupted_then_stops_the_server(signum):
    # SIGINT's Python handler is set explicitly: a shell may start us with SIGINT ignored
    code = ("import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
            "from psp3_pin.cli import main; sys.exit(main(sys.argv[1:]))")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH",
                                                                                 "")]))
    proc = subprocess.Popen([sys.executable, "-c", code, "view", "--no-browser", "--task",
                             "0.5", "10", "0"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env)
    try:
        line = proc.stdout.readline()
        assert line.startswith("viewer at http://"), line + proc.stderr.read()
        url = line.split()[2]
        server = int(line.rsplit("pid", 1)[1].strip(" )\n"))
        assert alive(server)
        with urllib.request.urlopen(url, timeout=10) as reply:
            assert reply.status == 200
        assert proc.poll() is None  # still serving
        proc.send_signal(signum)
        assert proc.wait(timeout=20) == 0
        assert "stopping" in proc.stderr.read()
        assert not alive(server)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stdout.close()
        proc.stderr.close()


def test_a_tiny_speed_is_refused_not_overflowing(tmp_path, capsys):
    from psp3_pin.cli import main

    out = tmp_path / "v.html"
    assert main(["view", "--trajectory", "seed", "--speed", "1e-300", "--html", str(out),
                 "--no-browser"]) == 2
    err = capsys.readouterr().err.strip()
    assert "speed" in err and "Traceback" not in err and not out.exists()
