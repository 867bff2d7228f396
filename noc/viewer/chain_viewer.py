"""A Meshcat view of any closed chain: poses, motions, and an HTML page that opens offline.

:class:`ChainViewer` draws a :class:`noc.ClosedChain` with Pinocchio's
:class:`pinocchio.visualize.MeshcatVisualizer`, in a meshcat server of its own
(:class:`noc.viewer.server.MeshcatServer`: web page on 127.0.0.1 unless ``host`` says
otherwise, stopped by :meth:`ChainViewer.close`, the context manager, the garbage collector,
interpreter exit, and by itself if this process dies): the lifecycle of
:class:`noc.viewer.lifecycle.MeshcatViewer`, which this class extends with the chain's scene.
The geometry is a ``pin.GeometryModel`` given by the caller, the ``<visual>`` elements of a
URDF, or the chain's skeleton (:mod:`noc.viewer.skeleton`); the chain itself keeps no geometry.

Meshcat 0.3.2 workarounds (as in ``psp3_pin.viz``): the camera is set as a property of
``/Cameras/default/rotated/<object>`` (y up: (x, y, z) of the base frame -> (x, z, -y)), never
by ``setCameraPosition``; the orbit always looks at meshcat's origin, so the robot is drawn
shifted by minus the centre of its bounding box; ``captureImage`` (which waits forever without
a browser) is never called.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ..errors import NocError, at_sample, shown
from ..model.chain import ClosedChain, check_chain
from ..validation import as_vector
from ._motion import MAX_FRAMES, positive, sample_times, samples
from .lifecycle import MeshcatViewer
from .server import LOOPBACK, ViewerError, check_host
from .skeleton import mjcf_visual_model, skeleton_model, urdf_visual_model

__all__ = ["MAX_FRAMES", "ChainViewer"]

_ROOT = "noc"  # the robot's node under meshcat's /meshcat


def _homogeneous(m: pin.SE3, scale: np.ndarray) -> np.ndarray:
    """The 4 x 4 transform of ``m`` with the mesh scale (3,) applied in its own frame."""
    out = np.array(m.homogeneous)
    out[:3, :3] = out[:3, :3] @ np.diag(scale)
    return out


def _half_extent(geometry: Any) -> np.ndarray:
    """Half sizes (3,) of a box around a coal primitive in its own frame [m] (0: unknown)."""
    if hasattr(geometry, "halfSide"):
        return np.asarray(geometry.halfSide, dtype=float)
    if hasattr(geometry, "halfLength") and hasattr(geometry, "radius"):  # capsule, cylinder
        r = float(geometry.radius)
        extra = r if type(geometry).__name__ == "Capsule" else 0.0
        return np.array([r, r, float(geometry.halfLength) + extra])
    if hasattr(geometry, "radius"):
        return np.full(3, float(geometry.radius))
    return np.zeros(3)


def _visual_model(chain: ClosedChain, visual_model: object) -> pin.GeometryModel:
    """The geometry to show (see :class:`ChainViewer`)."""
    if visual_model is None:
        return skeleton_model(chain)
    if isinstance(visual_model, pin.GeometryModel):
        for g in visual_model.geometryObjects:
            if not 0 <= g.parentJoint < chain.model.njoints:
                raise ViewerError(f'visual "{g.name}" hangs on joint {g.parentJoint}, which the '
                                  f"chain's model (njoints {chain.model.njoints}) does not have")
        return visual_model
    if isinstance(visual_model, (str, os.PathLike)):
        is_text = isinstance(visual_model, str) and visual_model.lstrip().startswith("<")
        mjcf = not is_text and Path(visual_model).suffix.lower() in (".xml", ".mjcf")
        geometry = (mjcf_visual_model if mjcf else urdf_visual_model)(chain, visual_model)
        return geometry if geometry.ngeoms else skeleton_model(chain)
    raise ViewerError("visual_model must be None (the skeleton), a pinocchio.GeometryModel or "
                      "the path of the chain's URDF or MJCF file; got "
                      f"{type(visual_model).__name__}")


class ChainViewer(MeshcatViewer):
    """A live Meshcat view of a closed chain, with an HTML export that works offline.

    The viewer starts its own meshcat server and shows the chain at ``chain.q_reference``,
    the camera framing it. Use it as a context manager, or call :meth:`close`.

    Args:
        chain: the chain to show (:class:`noc.ClosedChain`).
        visual_model: what to draw: ``None``, the chain's skeleton
            (:func:`noc.viewer.skeleton_model`: capsules from each joint to its child joints
            and closure frames, so that a model without visuals is visible); a
            ``pin.GeometryModel`` on ``chain.model``'s joints; the path (or text) of the URDF
            the chain was loaded from, to draw its ``<visual>`` elements
            (:func:`noc.viewer.urdf_visual_model`); or the path of its MJCF file (``.xml``,
            ``.mjcf``), to draw its ``<geom>`` elements (:func:`noc.viewer.mjcf_visual_model`).
            A file without geometry gives the skeleton.
        host: the interface the live web page listens on: ``127.0.0.1`` (this machine only,
            the default); ``0.0.0.0`` opens it to the network, deliberately. The server's
            control socket (ZeroMQ) always stays on 127.0.0.1.

    Raises:
        InvalidChain: ``chain`` is not a :class:`noc.ClosedChain`.
        ViewerError: meshcat is not installed (the message is
            :data:`noc.viewer.MESHCAT_MISSING`), its server does not start, a bad ``host``, or
            a ``visual_model`` of another type or on joints the chain does not have.
        InvalidFile: ``visual_model`` is a file that cannot be read or does not fit the chain.

    Example (from the repository's top folder):
        >>> import tempfile
        >>> from pathlib import Path
        >>> import noc
        >>> chain = noc.chain_from_urdf("robots/fivebar/fivebar.urdf",
        ...                             closures="robots/fivebar/fivebar.yaml")
        >>> with tempfile.TemporaryDirectory() as out, ChainViewer(chain) as viewer:
        ...     viewer.display(chain.assemble(chain.qa_of(chain.q_reference) + 0.1))
        ...     page = viewer.export_html(Path(out) / "fivebar.html")
        ...     print(page.name, page.stat().st_size > 10_000)
        fivebar.html True
    """

    def __init__(self, chain: ClosedChain, visual_model: pin.GeometryModel | str | os.PathLike
                 | None = None, *, host: str = LOOPBACK) -> None:
        self.chain = check_chain(chain)
        self.visual_model = _visual_model(self.chain, visual_model)
        host = check_host(host)
        visualizer_class = self._import_meshcat()
        self._start(self.chain.model, self.visual_model, host, _ROOT, visualizer_class)
        try:
            self.display(self.chain.q_reference)
            self.frame_camera()
        except BaseException:
            self.close()
            raise

    _closed_hint = "; make a new ChainViewer"

    def __repr__(self) -> str:
        state = "closed" if self._closed else self._server.web_url
        return f"<ChainViewer nq={self.chain.nq}, {self.visual_model.ngeoms} visuals, {state}>"

    # ------------------------------------------------------------------ poses

    def _configuration(self, q: object, name: str = "q") -> np.ndarray:
        """The configuration q (nq,) on the manifold (quaternions normalized)."""
        q = as_vector(q, self.chain.nq, name)
        return pin.normalize(self.chain.model, q)

    def display(self, q: object) -> None:
        """Show the chain at one configuration (and stop any animation).

        Args:
            q: a full configuration, shape (nq,) [m, rad; unit quaternions for spherical and
                free joints], e.g. ``chain.assemble(qa)``. It is drawn as given: whether it
                closes the loops is the caller's choice (``chain.residual(q)`` tells).

        Raises:
            ShapeError: ``q`` is not nq finite numbers.
            ViewerError: the viewer is closed, or its server does not answer.
        """
        q = self._configuration(q)
        self._check_open()
        self._clear_animation()
        with self._talking():
            self._viz.display(q)

    def frame_camera(self, *, azimuth: float = math.radians(-60.0),
                     elevation: float = math.radians(20.0), fov: float = math.radians(35.0),
                     fill: float = 0.9) -> None:
        """Point the camera at the chain (as last displayed) so that it fills the view.

        Args:
            azimuth: direction of the camera from the chain's centre, about z of the base
                frame from +x [rad]; the default -60 deg looks at the xz plane from -y, at an
                angle, so that planar mechanisms in xz and spatial ones both read well.
            elevation: height of the camera above the horizontal plane [rad], in
                (-pi/2, pi/2).
            fov: vertical field of view [rad], in (0, pi).
            fill: fraction of the half image the chain may reach, in (0, 1].

        Raises:
            ViewerError: a value out of its range, or the viewer is closed.
        """
        for name, value, low, high in (("azimuth", azimuth, -math.inf, math.inf),
                                       ("elevation", elevation, -0.5 * math.pi, 0.5 * math.pi),
                                       ("fov", fov, 0.0, math.pi), ("fill", fill, 0.0, 1.0)):
            x = float(value) if isinstance(value, (int, float)) else math.nan
            if not (low < x < high or (name == "fill" and x == 1.0)) or not math.isfinite(x):
                raise ViewerError(f"{name} must be a finite number in ({low:g}, {high:g}); "
                                  f"got {shown(value)}")
        points = self._points()
        centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
        back = np.array([math.cos(elevation) * math.cos(azimuth),
                         math.cos(elevation) * math.sin(azimuth), math.sin(elevation)])
        right = np.cross(-back, [0.0, 0.0, 1.0])
        right /= np.linalg.norm(right)
        up = np.cross(right, -back)
        tan_v = math.tan(0.5 * fov) * fill
        tan_h = tan_v * 4.0 / 3.0  # an 800 x 600 window
        corners = points - centre
        distance = float(np.max(np.maximum(corners @ back + np.abs(corners @ up) / tan_v,
                                           corners @ back + np.abs(corners @ right) / tan_h)))
        eye = max(distance, 1e-3) * back
        shift = np.eye(4)
        shift[:3, 3] = -centre
        with self._talking():
            viewer = self._viz.viewer
            viewer[_ROOT].set_transform(shift)  # meshcat's orbit looks at its origin
            viewer["/Grid"].set_transform(shift)  # the grid and the axes: the base frame's
            viewer["/Axes"].set_transform(shift)
            viewer["/Cameras/default"].set_transform(np.eye(4))
            camera = viewer["/Cameras/default/rotated/<object>"]
            camera.set_property("position", [float(eye[0]), float(eye[2]), float(-eye[1])])
            camera.set_property("fov", math.degrees(fov))
            camera.set_property("zoom", 1.0)

    def _points(self) -> np.ndarray:
        """Corners of boxes around every visual and the joints, in the base frame (P, 3) [m]."""
        data = self._viz.data
        visual_data = self._viz.visual_data
        points = [np.array(data.oMi[j].translation) for j in range(self.chain.model.njoints)]
        signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
        for k, g in enumerate(self.visual_model.geometryObjects):
            m = visual_data.oMg[k]
            half = _half_extent(g.geometry) * np.asarray(g.meshScale, dtype=float)
            points.extend(signs * half @ np.asarray(m.rotation).T + m.translation)
        return np.array(points)

    # ------------------------------------------------------------------ motion

    def animate(self, t: object, qa: object = None, *, q: object = None, speed: float = 1.0,
                fps: float = 30.0, loop: bool = True) -> int:
        """Play a motion as a meshcat animation, at real time times ``speed``.

        Give the actuated coordinates ``qa`` (each sample completed by the chain, from the
        previous sample's assembly, so the assembly mode of the first is kept) or full
        configurations ``q``. Frames are taken every ``speed / fps`` seconds of the motion
        (plus its last sample); between samples ``qa`` is interpolated linearly and completed,
        ``q`` interpolated on the configuration manifold (``pin.interpolate``). The animation
        is part of :meth:`html` and :meth:`export_html`; the static scene shows the first
        sample.

        Args:
            t: sample times, shape (N,), N >= 2, strictly increasing [s].
            qa: actuated coordinates, shape (N, na) [m, rad].
            q: instead of ``qa``, configurations, shape (N, nq).
            speed: playback rate: 1 is real time [-], in (0, 1e6].
            fps: frames per second of the animation [1/s], in (0, 240].
            loop: repeat the animation (else it plays once).

        Returns:
            the number of frames.

        Raises:
            ShapeError: ``t``, ``qa`` or ``q`` of the wrong shape or not finite; ``t`` not
                increasing.
            ViewerError: neither or both of ``qa`` and ``q``; a bad ``speed`` or ``fps``; more
                than :data:`MAX_FRAMES` frames; the viewer is closed.
            NotConverged, SingularConfiguration: a sample (``sample <k>:``) or a frame between
                samples cannot be assembled.
        """
        if (qa is None) == (q is None):
            raise ViewerError("give either qa (actuated coordinates) or q (configurations)")
        t = sample_times(t)
        speed = positive("speed", speed, 1e6)
        fps = positive("fps", fps, 240.0)
        chain = self.chain
        model = chain.model
        if qa is not None:
            qa = samples(qa, len(t), chain.na, "qa")
            qs = []
            for k, row in enumerate(qa):
                try:
                    qs.append(chain._complete_near(row, qs[-1]) if qs else chain.complete(row))
                except NocError as exc:
                    raise at_sample(exc, k) from None
        else:
            qs = [self._configuration(row, "q") for row in samples(q, len(t), chain.nq, "q")]
        self._check_open()
        frames, times = self._frames(t, speed, fps)
        configurations = []
        for time in times:
            k = min(int(np.searchsorted(t, time, side="right")) - 1, len(t) - 2)
            u = float((time - t[k]) / (t[k + 1] - t[k]))
            q_frame = pin.interpolate(model, qs[k], qs[k + 1], u)
            if qa is not None and 0.0 < u < 1.0:
                q_frame = chain._complete_near(qa[k] + u * (qa[k + 1] - qa[k]), qs[k])
            configurations.append(q_frame)
        animation = self._animation(fps)
        data, visual_data = model.createData(), self.visual_model.createData()
        nodes = [(k, self._viz.getViewerNodeName(g, pin.GeometryType.VISUAL),
                  np.asarray(g.meshScale, dtype=float))
                 for k, g in enumerate(self.visual_model.geometryObjects)]
        viewer = self._viz.viewer
        for frame, q_frame in zip(frames, configurations, strict=True):
            pin.forwardKinematics(model, data, q_frame)
            pin.updateGeometryPlacements(model, data, self.visual_model, visual_data)
            with animation.at_frame(viewer, float(frame)) as at:
                for k, name, scale in nodes:
                    at[name].set_transform(_homogeneous(visual_data.oMg[k], scale))
        self.display(configurations[0])
        self._play(animation, loop)
        return len(frames)
