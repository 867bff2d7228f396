"""A Meshcat viewer of the 3-PSP: inspect poses, animate motions, export offline HTML.

:class:`Psp3Viewer` draws the robot's visual model with :class:`pinocchio.visualize.
MeshcatVisualizer` in a meshcat server of its own (a subprocess, stopped by :meth:`Psp3Viewer.
close`, by the context manager, at interpreter exit, and by the server itself if this process
dies). Poses are given by the actuated heights a [m] or the task coordinates (z, theta, phi)
[m, rad]; the closed-form kinematics of :class:`psp3_pin.Psp3` completes the configuration.
Optional overlays: the actuator force on each slider as an arrow along +z of {B} (5 mm/N by
default, pointing down for a negative force) and the platform frame {T} as red/green/blue axes
(x, y, z). :meth:`Psp3Viewer.export_html` writes a self-contained page (the meshcat viewer's
JavaScript inlined, the animation included) that opens offline in any WebGL browser.

Meshcat 0.3.2 needs a few workarounds, all inside this module:

* ``MeshcatVisualizer.setCameraPosition`` / ``setCameraTarget`` call methods that
  ``meshcat.Visualizer`` does not have. The camera is set directly: its position is a property
  of ``/Cameras/default/rotated/<object>`` in a y-up frame, (x, y, z) of {B} -> (x, z, -y).
* The camera's orbit controls always look at the origin of meshcat's world, whatever transform
  ``/Cameras/default`` has. To look at the robot's centre c, the robot (and the floor grid) is
  drawn shifted by -c: meshcat's world origin is c, and the orbit pivots about the robot.
* ``captureImage`` waits forever when no browser is connected: it is never called. Images are
  made by a headless browser from the exported HTML (``docs/make_screenshot.py``).
* The server's replies are awaited with a timeout, so that a dead server raises
  :class:`psp3_pin.errors.Psp3Error` instead of hanging.

Meshcat is imported only when a viewer is made; without it :class:`Psp3Viewer` raises
``Psp3Error`` with :data:`noc.viewer.MESHCAT_MISSING` (both install commands:
``pip install "psp3-noc[viz]"``, and from a checkout ``pip install ".[viz]"``).
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from noc.viewer import MAX_FRAMES, MeshcatViewer, ViewerError  # noqa: F401 (MAX_FRAMES)

from .._io import check_writable, write_atomic
from ..errors import InvalidParameter, Psp3Error
from ..robot import Psp3
from ..trajectories import Trajectory
from ._meshcat_server import LOOPBACK, MESHCAT_MISSING
from .scene import _ROOT, _number, _Scene, _transform

__all__ = ["MESHCAT_MISSING", "Psp3Viewer"]


class Psp3Viewer(MeshcatViewer, _Scene):
    """A live Meshcat view of the robot, with an HTML export that works offline.

    The viewer starts its own meshcat server (listening on 127.0.0.1 only, unless ``host`` says
    otherwise; ports from 6000 for ZeroMQ and 7000 for the web page) and shows the robot at
    home, with the camera framing it. Use it as a context manager, or call :meth:`close`; the
    server is also stopped at interpreter exit, and stops by itself if this process dies.

    Args:
        robot: the robot; default ``Psp3()`` (the paper's parameters).
        cut: which tree of the robot to draw (``"spherical"``, ``"platform"``, ...): all cuts
            show the same mechanism.
        open_browser: open :attr:`url` in the default web browser (only where a graphical
            browser can be expected: Windows, macOS, or a DISPLAY / WAYLAND_DISPLAY).
        force_scale: length of the force arrows per newton [m/N] (default 5 mm/N).
        host: the interface the live viewer's web page listens on: ``127.0.0.1`` (this
            machine only, the default); ``0.0.0.0`` opens it to the network, deliberately.
            Its control socket (ZeroMQ) always stays on 127.0.0.1.

    Raises:
        Psp3Error: meshcat is not installed, or its server does not start.
        InvalidParameter: an unknown cut, or a bad ``force_scale``.

    Example:
        >>> import math
        >>> import tempfile
        >>> from pathlib import Path
        >>> with tempfile.TemporaryDirectory() as out, Psp3Viewer() as viewer:
        ...     viewer.display(task=(0.5, math.radians(15), 0.0))
        ...     page = viewer.export_html(Path(out) / "pose.html")
        ...     print(page.name, page.stat().st_size > 10_000)
        pose.html True
    """

    def __init__(self, robot: Psp3 | None = None, cut: str = "spherical", *,
                 open_browser: bool = False, force_scale: float = 0.005,
                 host: str = LOOPBACK):
        visualizer_class = self._import_meshcat()
        if robot is not None and not isinstance(robot, Psp3):
            raise InvalidParameter("robot", robot, "expected a Psp3 or None")
        self.robot = robot or Psp3()
        self.cut = cut
        built = self.robot.built(cut)  # validates the cut
        self.force_scale = _number("force_scale", force_scale, 0.0, math.inf, closed=False)
        self._model = built.model
        self._visual_model = built.visual_model
        self._platform_frame = next(
            (self._model.getFrameId(n) for n in ("platform", "platform1")
             if self._model.existFrame(n)), None)
        self._slider_frames = [self._model.getFrameId(f"slider{i}") for i in (1, 2, 3)]
        self._slider_geoms = [self._visual_model.getGeometryId(f"slider{i}_0")
                              if self._visual_model.existGeometryName(f"slider{i}_0") else None
                              for i in (1, 2, 3)]
        self._visible: dict[str, bool] = {}
        if not isinstance(host, str) or not host.strip() or len(host) > 255:
            raise InvalidParameter("host", host, "expected an interface address or name, "
                                   "e.g. 127.0.0.1 (this machine only) or 0.0.0.0 (all)")
        self._start(self._model, self._visual_model, host.strip(), _ROOT, visualizer_class)
        try:
            with self._talking():
                home = self.robot.configuration(np.array(self.robot.params.home_a), cut)
                self._kinematics(home, self._viz.data, self._viz.visual_data)
                self._build_scene(*self._bounds(self._viz.visual_data))
            self.display()
            self.frame_camera()
        except BaseException:
            self.close()
            raise
        if open_browser:
            self.open_browser()

    # ------------------------------------------------------------------ lifecycle

    error = Psp3Error
    title = "psp3 viewer"
    _closed_hint = ""
    _lost_hint = ""
    _silent_hint = "close the viewer and open a new one"

    def __repr__(self) -> str:
        state = "closed" if self._closed else self._server.web_url
        return f"<Psp3Viewer {self.cut} cut, {state}>"

    def jupyter_cell(self, height: int = 480):
        """An inline view of the live viewer for a Jupyter notebook (an IFrame of :attr:`url`).

        Args:
            height: height of the frame [px].
        """
        try:
            from IPython.display import IFrame
        except ImportError:
            raise Psp3Error("jupyter_cell needs IPython (run it inside a notebook)") from None
        return IFrame(self.url, width="100%", height=height)

    # ------------------------------------------------------------------ scene

    def display(self, a: object = None, *, task: object = None, forces: object = None,
                show_frames: bool = False) -> None:
        """Show the robot at one pose (and stop any animation).

        Args:
            a: actuated heights a_1, a_2, a_3 along z of {B}, shape (3,) [m]; default home.
            task: instead of ``a``, the platform's (z, theta, phi) [m, rad, rad]: height of P in
                {B}, rotation about x, then about the rotated y (the parasitic x, y, lambda
                follow from them).
            forces: actuator forces F_i on the sliders along +z of {B}, shape (3,) [N], drawn as
                arrows of ``force_scale`` m/N beside each slider; ``None`` hides them.
            show_frames: draw the platform frame {T} at P (x red, y green, z blue).

        Raises:
            Psp3Error: both ``a`` and ``task`` given, or the viewer is closed.
            ShapeError: ``a``, ``task`` or ``forces`` not three finite numbers.
            WorkspaceError: the pose is outside the workspace or beyond a joint limit.
        """
        a = self._actuated(a, task)
        forces = self._forces(forces, None)
        self._check_open()
        self._clear_animation()
        self._show(a, forces, show_frames)

    def animate(self, trajectory: Trajectory, *, speed: float = 1.0, fps: float = 30.0,
                forces: object = None, show_frames: bool = False, loop: bool = True) -> int:
        """Play a trajectory in the viewer as a meshcat animation, at real time times ``speed``.

        Frames are taken every ``speed / fps`` seconds of the trajectory (plus its last
        sample), with the actuated heights interpolated linearly between its samples and the
        pose completed in closed form; meshcat interpolates between frames. The static scene
        shows the first frame; the animation is part of :meth:`export_html`.

        Args:
            trajectory: the motion (``t`` [s], ``a`` [m]), e.g. ``named("seed").sample(201)``.
            speed: playback rate: 1 is real time, 0.5 half speed [-], > 0.
            fps: frames per second of the animation [1/s], in (0, 240].
            forces: actuator forces along +z of {B} [N], shape (3,) or (N, 3) with one row per
                trajectory sample (interpolated like ``a``); ``None``: no arrows.
            show_frames: draw the platform frame {T} in every frame.
            loop: repeat the animation (else it plays once and goes back to the start).

        Returns:
            the number of frames.

        Raises:
            InvalidParameter: not a Trajectory, or a bad ``speed`` / ``fps``, or too many
                frames (more than :data:`MAX_FRAMES`).
            ShapeError: ``forces`` of the wrong shape.
            WorkspaceError: a sample of the trajectory is outside the workspace.
        """
        if not isinstance(trajectory, Trajectory):
            raise InvalidParameter("trajectory", type(trajectory).__name__,
                                   "expected a psp3_pin.trajectories.Trajectory")
        speed = _number("speed", speed, 0.0, math.inf, closed=False)
        fps = _number("fps", fps, 0.0, 240.0)
        t = np.asarray(trajectory.t, dtype=float)
        forces = self._forces(forces, len(t))
        self._check_open()
        self.robot.configuration(trajectory.a, self.cut)  # errors name the trajectory's sample
        try:
            frames, times = self._frames(t, speed, fps)
        except ViewerError as exc:
            raise InvalidParameter("speed", speed, str(exc)) from None
        a = np.column_stack([np.interp(times, t, trajectory.a[:, i]) for i in range(3)])
        f = None if forces is None else np.column_stack(
            [np.interp(times, t, forces[:, i]) for i in range(3)])
        q = self.robot.configuration(a, self.cut)
        animation = self._animation(fps)
        data = self._model.createData()
        visual_data = self._visual_model.createData()
        nodes = self._visual_nodes()
        viewer = self._viz.viewer
        for k, frame in enumerate(frames):
            self._kinematics(q[k], data, visual_data)
            with animation.at_frame(viewer, float(frame)) as at:
                for index, name, scale in nodes:
                    m = visual_data.oMg[index]
                    at[name].set_transform(_transform(m.rotation, m.translation))
                    if np.any(scale != 1.0):
                        at[name].set_property("scale", "vector3", [float(s) for s in scale])
                overlays = self._overlay_poses(data, visual_data, None if f is None else f[k])
                for path, (rot, p, scale) in overlays.items():
                    at[path].set_transform(_transform(rot, p))
                    if path.endswith(("/shaft", "/head")):
                        at[path].set_property("scale", "vector3", [float(s) for s in scale])
        self._show(a[0], None if f is None else f[0], show_frames)
        self._play(animation, loop)
        return len(frames)

    # ------------------------------------------------------------------ export

    def _page_target(self, path: str | os.PathLike, overwrite: bool) -> Path:
        """``path`` as a Path if a page may be written there (psp3's output rules)."""
        return check_writable(path, force=overwrite)

    def _write_page(self, target: Path, text: str, overwrite: bool) -> Path:
        """Write ``text`` to ``target`` atomically (psp3's output rules); return ``target``."""
        return write_atomic(target, lambda tmp: tmp.write_text(text, encoding="utf-8"),
                            overwrite=overwrite)
