"""noc.viewer: any closed chain in Meshcat, exported to offline HTML, with no server left behind.

Each robot of ``robots/`` (five-bar, Delta, 3-RPS) and the test four-bar is shown at an
assembled pose away from its reference; the exported page is decoded (its meshcat commands are
base64 msgpack) and the transforms it holds are compared with Pinocchio's placements of the
visuals at that pose. The real-browser test uses Debian's chromium, headless with software
WebGL (skipped without it, except on CI).
"""

import base64
import gc
import os
import re
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path
from xml.etree import ElementTree

import fourbar
import numpy as np
import pinocchio as pin
import pytest

import noc
from noc import InvalidChain, InvalidFile, ShapeError

pytest.importorskip("meshcat")
umsgpack = pytest.importorskip("umsgpack")

from browser import screenshot  # noqa: E402
from processes import alive, listening, meshcat_children  # noqa: E402

from noc.viewer import MESHCAT_MISSING, ChainViewer, ViewerError, skeleton_model  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
ROBOTS = ROOT / "robots"
FILES = {  # URDF, closure file
    "fivebar": ("fivebar/fivebar.urdf", "fivebar/fivebar.yaml"),
    "delta": ("delta/delta.urdf", "delta/delta.yaml"),
    "3rps": ("3rps/robot.urdf", "3rps/robot.yaml"),
}
MJCF = {"fivebar-mjcf": "fivebar/fivebar.xml", "delta-mjcf": "delta/delta.xml",
        "3rps-mjcf": "3rps/rps3.xml"}
# from the reference pose's actuated coordinates [rad or m]
OFFSETS = {"fivebar": [0.15, -0.1], "delta": [0.2, 0.05, -0.1], "3rps": [0.02, -0.01, 0.0],
           "fourbar": [0.2]}
OFFSETS.update({name: OFFSETS[name.split("-")[0]] for name in MJCF})


# ------------------------------------------------------------------------------ helpers


def make_chain(name: str) -> noc.ClosedChain:
    if name == "fourbar":
        m = fourbar.model()
        return noc.ClosedChain(m, noc.find_closures(m), ["crank"],
                               q_reference=fourbar.guess(0.3))
    if name in MJCF:
        return noc.chain_from_mjcf(ROBOTS / MJCF[name])
    urdf, yaml = FILES[name]
    return noc.chain_from_urdf(ROBOTS / urdf, closures=ROBOTS / yaml)


def visual_source(name: str):
    """What the viewer draws: the MJCF files' geoms, the 3-RPS's URDF visuals, else skeletons."""
    if name in MJCF:
        return ROBOTS / MJCF[name]
    return ROBOTS / FILES["3rps"][0] if name == "3rps" else None


def assembled(chain: noc.ClosedChain, name: str) -> np.ndarray:
    q_ref = chain.q_reference
    if name == "fourbar":
        q_ref = chain.assemble(chain.qa_of(q_ref))
    q = chain.assemble(chain.qa_of(q_ref) + np.array(OFFSETS[name]), q_ref)
    assert np.linalg.norm(chain.residual(q)) < 1e-9
    assert np.linalg.norm(pin.difference(chain.model, q, chain.q_reference)) > 1e-3
    return q


def commands(html: str) -> list[dict]:
    """The meshcat commands embedded in an exported page, in order."""
    found = re.findall(r'data:application/octet-binary;base64,([^"]+)"', html)
    return [umsgpack.unpackb(base64.b64decode(raw)) for raw in found]


def transforms(html: str) -> dict[str, np.ndarray]:
    """The last transform (4, 4) of each meshcat path in a page."""
    out = {}
    for cmd in commands(html):
        if cmd["type"] == "set_transform":
            out[cmd["path"]] = np.array(cmd["matrix"], dtype=float).reshape(4, 4).T
    return out








@pytest.fixture(scope="module")
def fivebar_viewer():
    with ChainViewer(make_chain("fivebar")) as viewer:
        yield viewer
    assert not alive(viewer.server_pid)


# ------------------------------------------------------------------------------ the robots


@pytest.mark.parametrize("name", ["fivebar", "delta", "3rps", "fourbar", *MJCF])
def test_each_robot_is_shown_at_an_assembled_pose_and_exported(name, tmp_path):
    chain = make_chain(name)
    q = assembled(chain, name)
    before = meshcat_children()
    with ChainViewer(chain, visual_source(name)) as viewer:
        pid = viewer.server_pid
        assert viewer.visual_model.ngeoms > 0
        if name in MJCF:  # the file's geometry, not the skeleton
            world = ElementTree.parse(ROBOTS / MJCF[name]).getroot().find("worldbody")
            assert viewer.visual_model.ngeoms == len(list(world.iter("geom")))
        viewer.display(q)
        path = viewer.export_html(tmp_path / f"{name}.html")
        visual = viewer.visual_model
    assert not alive(pid) and meshcat_children() <= before
    assert path == tmp_path / f"{name}.html"
    assert 100_000 < path.stat().st_size < 20_000_000
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # atomic: no temp
    html = path.read_text(encoding="utf-8")
    assert html.lstrip().startswith("<!DOCTYPE html>") and "<title>noc viewer</title>" in html
    assert "<script src" not in html and "<link " not in html  # opens offline
    # the page holds every visual at the displayed pose (Pinocchio's placements at q)
    data, visual_data = chain.model.createData(), visual.createData()
    pin.forwardKinematics(chain.model, data, q)
    pin.updateGeometryPlacements(chain.model, data, visual, visual_data)
    shown = transforms(html)
    objects = {c["path"] for c in commands(html) if c["type"] == "set_object"}
    for k, g in enumerate(visual.geometryObjects):
        node = f"/meshcat/noc/visuals/{g.name}"
        assert node in objects
        expected = visual_data.oMg[k].homogeneous @ np.diag([*g.meshScale, 1.0])
        np.testing.assert_allclose(shown[node], expected, atol=1e-9, err_msg=g.name)


def test_the_3rps_draws_its_urdf_visuals():
    chain = make_chain("3rps")
    text = (ROBOTS / FILES["3rps"][0]).read_text()
    geometry = noc.viewer.urdf_visual_model(chain, ROBOTS / FILES["3rps"][0])
    assert geometry.ngeoms == text.count("<visual>") == 7
    assert noc.viewer.urdf_visual_model(chain, text).ngeoms == 7  # the URDF text itself
    with pytest.raises(InvalidFile, match="visuals"):  # another robot's file
        noc.viewer.urdf_visual_model(make_chain("fivebar"), ROBOTS / FILES["3rps"][0])
    with pytest.raises(InvalidFile, match="geometry"):
        noc.viewer.mjcf_visual_model(make_chain("fivebar"), ROBOTS / MJCF["3rps-mjcf"])
    with pytest.raises(InvalidFile):
        noc.viewer.mjcf_visual_model(make_chain("fivebar"), ROBOTS / "no-such.xml")


@pytest.mark.parametrize("name", ["fivebar", "delta", "fourbar"])
def test_the_skeleton_joins_the_joints_and_closes_the_loops(name):
    chain = make_chain(name)
    q = assembled(chain, name)
    skeleton = skeleton_model(chain)
    model = chain.model
    data, visual_data = model.createData(), skeleton.createData()
    pin.framesForwardKinematics(model, data, q)
    pin.updateGeometryPlacements(model, data, skeleton, visual_data)
    near, far = [], []
    for k, g in enumerate(skeleton.geometryObjects):
        if g.name.startswith("noc_segment_"):
            m = visual_data.oMg[k]
            half = m.rotation[:, 2] * g.geometry.halfLength
            near.append(m.translation - half)
            far.append(m.translation + half)
    near, far = np.array(near), np.array(far)
    joints = np.array([data.oMi[j].translation for j in range(model.njoints)])
    # every segment starts at a joint, and every child joint ends a segment
    assert np.min(np.linalg.norm(near[:, None] - joints[None], axis=-1), axis=1).max() < 1e-12
    for j in range(1, model.njoints):
        if np.linalg.norm(joints[j] - joints[model.parents[j]]) > 1e-9:  # else no segment
            assert np.linalg.norm(far - joints[j], axis=-1).min() < 1e-12, model.names[j]
    # both frames of every closure end a segment, and at a closed pose they meet
    for f1, f2 in chain.closure_frames:
        p1, p2 = data.oMf[f1].translation, data.oMf[f2].translation
        assert np.linalg.norm(far - p1, axis=-1).min() < 1e-12
        assert np.linalg.norm(far - p2, axis=-1).min() < 1e-12
        assert np.linalg.norm(p1 - p2) < 1e-9
    counts = {"fivebar": (6, 4)}  # 2 base-to-motor, 2 proximal, 2 distal-to-tip; 4 joints
    if name in counts:
        n_seg, n_joint = counts[name]
        assert len(near) == n_seg and skeleton.ngeoms == n_seg + n_joint
    with pytest.raises(ShapeError, match="radius"):
        skeleton_model(chain, radius=-1.0)


def test_animate_from_actuated_coordinates_and_from_configurations(fivebar_viewer, monkeypatch):
    import meshcat

    sent = []
    original = meshcat.Visualizer.set_animation

    def spy(self, animation, **options):
        sent.append(animation)
        return original(self, animation, **options)

    monkeypatch.setattr(meshcat.Visualizer, "set_animation", spy)
    chain = fivebar_viewer.chain
    t = np.linspace(0.0, 2.0, 11)
    qa = chain.qa_of(chain.q_reference) + 0.2 * np.sin(np.pi * t)[:, None] * [1.0, -1.0]
    for speed, fps, frames in ((1.0, 30.0, 61), (2.0, 30.0, 31), (1.0, 10.0, 21)):
        assert fivebar_viewer.animate(t, qa, speed=speed, fps=fps) == frames
        clip = next(iter(sent[-1].clips.values()))
        last = max(track.frames[-1] for track in clip.tracks.values())
        assert clip.fps == fps and last / fps == pytest.approx(2.0 / speed, rel=1e-12)
    # every frame closes the loops: the distal tips meet in each animated frame
    animation = sent[-1]
    ends = {}
    skeleton = fivebar_viewer.visual_model
    for path, clip in animation.clips.items():
        name = path.lower().rsplit("/", 1)[-1]
        if name in ("noc_segment_elbow1_0", "noc_segment_elbow2_0"):
            half = skeleton.geometryObjects[skeleton.getGeometryId(name)].geometry.halfLength
            positions = np.array(clip.tracks["position"].values, dtype=float)
            rotations = [pin.Quaternion(w, x, y, z).toRotationMatrix()  # meshcat: x, y, z, w
                         for x, y, z, w in clip.tracks["quaternion"].values]
            ends[name] = positions + np.array([r[:, 2] * half for r in rotations])
    gap = np.linalg.norm(ends["noc_segment_elbow1_0"] - ends["noc_segment_elbow2_0"], axis=1)
    assert len(gap) == 21 and gap.max() < 1e-9
    q = np.array([chain.complete(row) for row in qa])
    assert fivebar_viewer.animate(t, q=q, fps=10.0) == 21
    fivebar_viewer.display(chain.q_reference)


# ------------------------------------------------------------------------------ bad input


def test_bad_input_raises_the_documented_errors(fivebar_viewer, tmp_path):
    chain = fivebar_viewer.chain
    with pytest.raises(ShapeError, match="q"):
        fivebar_viewer.display(np.zeros(chain.nq + 1))
    with pytest.raises(ShapeError, match="finite"):
        fivebar_viewer.display(np.full(chain.nq, np.nan))
    t = np.linspace(0.0, 1.0, 5)
    qa = np.tile(chain.qa_of(chain.q_reference), (5, 1))
    with pytest.raises(ShapeError, match="qa"):
        fivebar_viewer.animate(t, qa[:, :1])
    with pytest.raises(ShapeError, match="increasing"):
        fivebar_viewer.animate(t[::-1], qa)
    with pytest.raises(ViewerError, match="either"):
        fivebar_viewer.animate(t, qa, q=np.zeros((5, chain.nq)))
    with pytest.raises(ViewerError, match="either"):
        fivebar_viewer.animate(t)
    for options in ({"fps": 0.0}, {"fps": 1000.0}, {"speed": -1.0}, {"speed": float("nan")}):
        with pytest.raises(ViewerError):
            fivebar_viewer.animate(t, qa, **options)
    with pytest.raises(ViewerError, match="frames"):
        fivebar_viewer.animate(t, qa, speed=1e-5)
    with pytest.raises(ViewerError, match="does not exist"):
        fivebar_viewer.export_html(tmp_path / "no-such-dir" / "x.html")
    with pytest.raises(ViewerError, match="folder"):
        fivebar_viewer.export_html(tmp_path)
    out = tmp_path / "x.html"
    out.write_text("mine")
    with pytest.raises(ViewerError, match="exists"):
        fivebar_viewer.export_html(out, overwrite=False)
    assert out.read_text() == "mine"
    fivebar_viewer.export_html(out)
    assert out.stat().st_size > 100_000
    with pytest.raises(ViewerError, match="azimuth"):
        fivebar_viewer.frame_camera(azimuth=float("inf"))


def test_bad_arguments_start_no_server():
    before = meshcat_children()
    with pytest.raises(InvalidChain, match="noc.ClosedChain"):
        ChainViewer("not a chain")
    with pytest.raises(InvalidChain, match="noc.ClosedChain"):
        ChainViewer(make_chain("fivebar").model)
    chain = make_chain("fivebar")
    with pytest.raises(ViewerError, match="visual_model"):
        ChainViewer(chain, visual_model=42)
    with pytest.raises(ViewerError, match="host"):
        ChainViewer(chain, host=" ")
    with pytest.raises(InvalidFile):
        ChainViewer(chain, visual_model=ROBOTS / "no-such.urdf")
    assert meshcat_children() <= before


def test_missing_meshcat_is_a_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "meshcat", None)
    with pytest.raises(ViewerError) as info:
        ChainViewer(make_chain("fourbar"))
    assert str(info.value) == MESHCAT_MISSING
    assert 'pip install "psp3-noc[viz]"' in MESHCAT_MISSING


def test_import_noc_does_not_import_meshcat():
    code = ("import sys, noc; assert 'meshcat' not in sys.modules, 'import noc'; "
            "noc.ChainViewer; assert 'meshcat' not in sys.modules, 'noc.ChainViewer'; "
            "print('ok')")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH",
                                                                                 "")]))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60, env=env)
    assert out.stdout.strip() == "ok", out.stderr


# ------------------------------------------------------------------------------ lifecycle


def test_close_stops_the_server_and_a_closed_viewer_refuses():
    viewer = ChainViewer(make_chain("fourbar"))
    pid = viewer.server_pid
    assert alive(pid) and viewer.server_alive()
    with urllib.request.urlopen(viewer.url, timeout=10) as reply:  # the live page is served
        assert reply.status == 200 and b"MeshCat" in reply.read()
    viewer.close()
    assert not alive(pid) and viewer.closed and not viewer.server_alive()
    viewer.close()  # idempotent
    q = viewer.chain.q_reference
    for call in (lambda: viewer.display(q), lambda: viewer.url, lambda: viewer.html(),
                 lambda: viewer.animate([0.0, 1.0], q=np.array([q, q]))):
        with pytest.raises(ViewerError, match="closed"):
            call()


def test_the_context_manager_and_the_collector_stop_the_server():
    with pytest.raises(ShapeError):
        with ChainViewer(make_chain("fourbar")) as viewer:
            pid = viewer.server_pid
            viewer.display([1.0])
    assert not alive(pid)
    viewer = ChainViewer(make_chain("fourbar"))
    pid = viewer.server_pid
    del viewer
    gc.collect()
    assert not alive(pid)


def test_the_server_stops_when_its_python_process_is_killed():
    code = ("import os, signal, sys; sys.path.insert(0, 'tests'); import fourbar, noc; "
            "m = fourbar.model(); c = noc.ClosedChain(m, noc.find_closures(m), ['crank']); "
            "v = noc.ChainViewer(c); print(v.server_pid, flush=True); "
            "os.kill(os.getpid(), signal.SIGKILL)")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH",
                                                                                 "")]))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60, env=env, cwd=ROOT)
    pid = int(out.stdout.split()[0])
    deadline = time.monotonic() + 10
    while alive(pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not alive(pid), "the meshcat server outlived its (killed) parent"


@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs Linux /proc")
def test_the_server_listens_on_loopback_only(fivebar_viewer):
    sockets = listening(fivebar_viewer.server_pid)
    assert len(sockets) >= 2, sockets  # ZeroMQ and the web page
    assert all(addr == "127.0.0.1" for addr, _ in sockets), sockets
    assert fivebar_viewer.url.startswith("http://127.0.0.1:")


@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs Linux /proc")
def test_the_host_option_moves_the_web_page_only():
    with ChainViewer(make_chain("fourbar"), host="127.0.0.2") as viewer:
        addrs = {addr for addr, _ in listening(viewer.server_pid)}
        assert addrs == {"127.0.0.1", "127.0.0.2"}, addrs  # ZeroMQ stays on 127.0.0.1
        assert viewer.url.startswith("http://127.0.0.2:")


def test_a_dead_server_is_an_error_not_a_hang():
    viewer = ChainViewer(make_chain("fourbar"))
    os.kill(viewer.server_pid, signal.SIGKILL)
    deadline = time.monotonic() + 10
    while viewer.server_alive() and time.monotonic() < deadline:
        time.sleep(0.05)
    with pytest.raises(ViewerError, match="no longer running"):
        viewer.display(viewer.chain.q_reference)
    viewer.close()


def test_a_server_that_cannot_start_is_an_error_in_noc_and_in_psp3(monkeypatch):
    from noc.viewer import server
    from psp3_pin import Psp3Error
    from psp3_pin.viz._meshcat_server import _Server

    meshcat, _, _ = server.import_meshcat()
    monkeypatch.setattr(server, "_SERVER_BOOTSTRAP", "import sys; print('boom', "
                        "file=sys.stderr, flush=True); sys.exit(3)")
    before = meshcat_children()
    with pytest.raises(ViewerError, match=r"exited at start \(status 3\): boom"):
        server.MeshcatServer(meshcat)
    with pytest.raises(Psp3Error, match=r"exited at start \(status 3\): boom"):
        _Server(meshcat)
    assert meshcat_children() <= before


def test_the_servers_last_message_is_read_before_the_error(monkeypatch):
    """The error waits for the server's stderr to be read to its end, so that it names the
    last message even when that reader is slow (under load it named none, now and then)."""
    import time

    from noc.viewer import server

    meshcat, _, _ = server.import_meshcat()
    monkeypatch.setattr(server, "_SERVER_BOOTSTRAP", "import sys; print('late', "
                        "file=sys.stderr, flush=True); sys.exit(4)")
    real = server._drain

    def slow(stream, sink, at_end):  # the stderr reader (the one without at_end) lags
        if at_end is None:
            def late_sink(line, sink=sink):
                time.sleep(0.5)
                sink(line)
            return real(stream, late_sink, at_end)
        return real(stream, sink, at_end)

    monkeypatch.setattr(server, "_drain", slow)
    with pytest.raises(ViewerError, match=r"exited at start \(status 4\): late"):
        server.MeshcatServer(meshcat)


# ------------------------------------------------------------------------------ browser






def test_the_five_bar_renders_in_a_real_browser(chromium, fivebar_viewer, tmp_path):
    chain = fivebar_viewer.chain
    pages = {"home": chain.q_reference, "moved": assembled(chain, "fivebar")}
    images = {}
    for stem, q in pages.items():
        fivebar_viewer.display(q)
        fivebar_viewer.frame_camera()
        path = fivebar_viewer.export_html(tmp_path / f"{stem}.html", controls=False)
        images[stem] = screenshot(chromium, path, tmp_path)
    fivebar_viewer.display(chain.q_reference)
    h, w = 600, 800
    for stem, image in images.items():
        # the skeleton's coloured links (the background is a blue gradient: compare with it)
        orange = (image[..., 0] > 0.6) & (image[..., 2] < 0.4)
        green = (image[..., 1] > 0.45) & (image[..., 0] < 0.35) & (image[..., 2] < 0.45)
        assert orange.mean() > 0.002 and green.mean() > 0.002, stem
        ys, xs = np.nonzero(orange | green)
        assert 0.15 < xs.mean() / w < 0.85 and 0.15 < ys.mean() / h < 0.85, stem
    changed = np.abs(images["home"] - images["moved"]).max(axis=-1) > 0.1
    assert changed.mean() > 0.003, "the two poses look the same"
