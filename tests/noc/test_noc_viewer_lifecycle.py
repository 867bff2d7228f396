"""One viewer lifecycle: noc.viewer.MeshcatViewer under ChainViewer and Psp3Viewer."""

import numpy as np
import pytest

from noc.viewer import ChainViewer, ViewerError


def test_one_lifecycle_serves_both_viewers():
    from noc.viewer import MeshcatViewer
    from psp3_pin import Psp3Error
    from psp3_pin.viz import Psp3Viewer

    for cls, error in ((ChainViewer, ViewerError), (Psp3Viewer, Psp3Error)):
        assert issubclass(cls, MeshcatViewer) and cls.error is error
        for name in ("close", "url", "server_pid", "server_alive", "html", "export_html",
                     "open_browser", "serve", "_start", "_talking", "_frames", "_play"):
            assert getattr(cls, name) is getattr(MeshcatViewer, name), (cls, name)


def test_the_frames_of_an_animation_stop_at_max_frames():
    from noc.viewer._motion import MAX_FRAMES, frame_times

    t = np.array([0.0, (MAX_FRAMES - 1) / 30.0])  # exactly MAX_FRAMES frames at 30 fps
    frames, times = frame_times(t, 1.0, 30.0)
    assert len(frames) == MAX_FRAMES and times[-1] == t[-1]
    with pytest.raises(ViewerError, match=f"{MAX_FRAMES + 1} frames"):  # one past the last
        frame_times(np.array([0.0, (MAX_FRAMES - 0.5) / 30.0]), 1.0, 30.0)
    with pytest.raises(ViewerError, match="more than"):
        frame_times(t, 1e-9, 30.0)


def test_serve_returns_on_ctrl_c_and_a_server_that_dies_is_the_viewers_error(capsys, monkeypatch):
    import os
    import signal
    import threading
    import time
    from pathlib import Path

    import noc
    import noc.viewer.lifecycle as lifecycle

    pytest.importorskip("meshcat")
    robots = Path(__file__).resolve().parents[2] / "robots" / "fivebar"
    chain = noc.chain_from_urdf(robots / "fivebar.urdf", closures=robots / "fivebar.yaml")
    monkeypatch.setattr(lifecycle, "can_open_a_browser", lambda: False)
    with ChainViewer(chain) as viewer:
        # Ctrl-C while serving: a return, with the line that says so
        timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
        timer.start()
        viewer.serve("the five-bar")
        timer.join()
        out = capsys.readouterr()
        assert f"viewer at {viewer.url} (the five-bar; meshcat server pid" in out.out
        assert "no graphical browser found" in out.out and "stopping the viewer" in out.err
        # the server killed under it: the viewer's own error, not a hang
        threading.Timer(0.5, lambda: os.kill(viewer.server_pid, signal.SIGKILL)).start()
        start = time.monotonic()
        with pytest.raises(ViewerError, match="stopped unexpectedly"):
            viewer.serve("the five-bar", browser=False)
        assert time.monotonic() - start < 10
