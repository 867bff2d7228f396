"""The lifecycle of a Meshcat viewer: start, serve on localhost, frames, stop, HTML export.

:class:`MeshcatViewer` is the base of every viewer built on noc (:class:`noc.viewer.ChainViewer`,
``psp3_pin.viz.Psp3Viewer``); a subclass draws its own scene and keeps only that. The base:

- starts a meshcat server of the viewer's own (:class:`~noc.viewer.server.MeshcatServer`: its
  web page on 127.0.0.1 unless ``host`` says otherwise, its ZeroMQ socket always on 127.0.0.1)
  and loads the model into Pinocchio's :class:`pinocchio.visualize.MeshcatVisualizer`;
- turns a lost or silent server into the viewer's error, never a hang (:meth:`_talking`);
- gives the frames of an animation (a frame every ``speed / fps`` seconds of the motion and
  one at its last sample, at most :data:`~noc.viewer.MAX_FRAMES`) and plays it;
- stops the server on :meth:`~MeshcatViewer.close`, at the end of a ``with`` block, when the
  viewer is garbage collected and at interpreter exit (and the server stops by itself if this
  process dies);
- writes the scene as one self-contained HTML page that opens offline, atomically.

A subclass may name its own error class (:attr:`MeshcatViewer.error`, e.g. ``Psp3Error``),
the hints of its messages, the title of its pages, and how a page is written.
"""

from __future__ import annotations

import contextlib
import os
import sys
import time
import weakref
import webbrowser
from collections.abc import Iterator
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import pinocchio as pin

from ._export import check_output, write_atomic
from ._motion import frame_times
from .server import (
    MESHCAT_MISSING,
    SERVER_REPLY_TIMEOUT,
    MeshcatServer,
    ViewerError,
    can_open_a_browser,
    client_window,
    import_meshcat,
    page_html,
    shutdown,
)

__all__ = ["MeshcatViewer"]


class MeshcatViewer:
    """A viewer in a meshcat server of its own: the lifecycle every noc viewer shares.

    A subclass calls :meth:`_import_meshcat` first, then :meth:`_start` with its model, its
    geometry and the validated host, and draws its scene in the running viewer; everything
    else (the address, the server's process, closing, the HTML page) is here.
    """

    #: the class of the errors the lifecycle raises (:class:`ViewerError` here)
    error: ClassVar[type[Exception]] = ViewerError
    #: the page title of :meth:`html` and :meth:`export_html` by default
    title: ClassVar[str] = "noc viewer"
    #: what the messages tell the user to do after the viewer is closed, or its server lost
    _closed_hint: ClassVar[str] = "; make a new viewer"
    _lost_hint: ClassVar[str] = "; close the viewer and make a new one"
    _silent_hint: ClassVar[str] = "close the viewer and make a new one"

    _meshcat: Any
    _zmq: Any
    _viz: Any
    _server: MeshcatServer
    _closed: bool = True
    _has_animation: bool = False

    # ------------------------------------------------------------------ start

    def _import_meshcat(self) -> type:
        """Import meshcat (kept on the viewer); return Pinocchio's MeshcatVisualizer class.

        Raises:
            error: meshcat is not installed (the message is :data:`MESHCAT_MISSING`).
        """
        try:
            meshcat, zmq, visualizer_class = import_meshcat()
        except ViewerError as exc:
            if self.error is ViewerError:
                raise
            raise self.error(MESHCAT_MISSING) from exc.__cause__
        self._meshcat, self._zmq = meshcat, zmq
        return visualizer_class

    def _start(self, model: pin.Model, visual_model: pin.GeometryModel, host: str,
               root: str, visualizer_class: type) -> None:
        """Start the server on ``host`` and load the model under the node ``root``.

        On any failure the server is stopped again before the error goes on.

        Raises:
            error: the server does not start or does not answer.
        """
        self._closed = False
        self._has_animation = False
        try:
            self._server = MeshcatServer(self._meshcat, host)
        except ViewerError as exc:
            self._closed = True
            if self.error is ViewerError:
                raise
            raise self.error(str(exc)) from None
        self._sockets: list = []
        # close() runs it; so do the garbage collector and the interpreter's exit
        self._finalizer = weakref.finalize(self, shutdown, self._server, self._sockets)
        try:
            window = client_window(self._meshcat, self._zmq, self._server.zmq_url,
                                   self._server.web_url)
            self._sockets.append(window.zmq_socket)
            self._viz = visualizer_class(model, None, visual_model)
            with self._talking():
                self._viz.initViewer(viewer=self._meshcat.Visualizer(window=window))
                self._viz.loadViewerModel(rootNodeName=root)
        except BaseException:
            self.close()
            raise

    # ------------------------------------------------------------------ serve, stop

    def __enter__(self) -> MeshcatViewer:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    @property
    def url(self) -> str:
        """The address of the live viewer, e.g. ``http://127.0.0.1:7000/static/``."""
        self._check_open()
        return self._server.web_url

    @property
    def server_pid(self) -> int:
        """The process id of the meshcat server (which :meth:`close` stops)."""
        return self._server.pid

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` has been called."""
        return self._closed

    def server_alive(self) -> bool:
        """Whether the meshcat server process is running."""
        return self._server.alive()

    def open_browser(self) -> bool:
        """Open :attr:`url` in a graphical web browser, if one can be expected.

        On Linux only with a display (``DISPLAY`` or ``WAYLAND_DISPLAY``), so that a console
        browser never takes over the terminal.

        Returns:
            whether a browser was asked to open the page.
        """
        if not can_open_a_browser():
            return False
        try:
            return bool(webbrowser.open(self.url, new=2))
        except webbrowser.Error:
            return False

    def serve(self, what: str, browser: bool = True) -> None:
        """Serve the live viewer until Ctrl-C (what the viewer commands do).

        Prints the URL with ``what`` it shows and the server's pid, opens a browser with
        ``browser`` (where one can be expected), and returns after Ctrl-C (a caller that turns
        SIGTERM and SIGHUP into KeyboardInterrupt stops it the same way); the caller's ``with``
        then stops the server.

        Raises:
            error: the meshcat server stopped on its own.
        """
        try:
            opened = self.open_browser() if browser else False
            print(f"viewer at {self.url} ({what}; meshcat server pid {self.server_pid})")
            if browser and not opened:
                print("no graphical browser found: open the URL above yourself")
            print("press Ctrl-C to stop", flush=True)
            while self.server_alive():
                time.sleep(0.2)
        except KeyboardInterrupt:
            print("stopping the viewer", file=sys.stderr)
            return
        raise self.error(f"the meshcat server (pid {self.server_pid}) stopped unexpectedly")

    def close(self) -> None:
        """Stop the meshcat server (terminate by pid, then wait for it). Idempotent."""
        self._closed = True
        finalizer = getattr(self, "_finalizer", None)
        if finalizer is not None:
            finalizer()

    def _check_open(self) -> None:
        if self._closed:
            raise self.error(f"the viewer is closed{self._closed_hint}")
        if not self._server.alive():
            raise self.error(f"the meshcat server (pid {self._server.pid}) is no longer "
                             f"running{self._lost_hint}")

    @contextlib.contextmanager
    def _talking(self) -> Iterator[None]:
        """Turn a lost or silent server into the viewer's error (never a hang)."""
        self._check_open()
        try:
            yield
        except self._zmq.ZMQError as exc:
            raise self.error(f"the meshcat server (pid {self._server.pid}) did not answer "
                             f"within {SERVER_REPLY_TIMEOUT:g} s ({exc}); "
                             f"{self._silent_hint}") from None

    # ------------------------------------------------------------------ frames

    def _frames(self, t: np.ndarray, speed: float, fps: float
                ) -> tuple[np.ndarray, np.ndarray]:
        """Frame numbers (F,) and the motion's time at each (F,) [s], for sample times t (N,).

        Raises:
            ViewerError: more than :data:`~noc.viewer.MAX_FRAMES` frames.
        """
        return frame_times(t, speed, fps)

    def _animation(self, fps: float) -> Any:
        """A new meshcat animation at ``fps`` frames per second."""
        return self._meshcat.animation.Animation(default_framerate=fps)

    def _play(self, animation: Any, loop: bool) -> None:
        """Send ``animation`` to the viewer and play it (repeated if ``loop``)."""
        with self._talking():
            self._viz.viewer.set_animation(animation, play=True,
                                           repetitions=2**31 - 1 if loop else 1)
        self._has_animation = True

    def _clear_animation(self) -> None:
        """Stop and forget the animation, if one was played."""
        if self._has_animation:
            with self._talking():
                self._viz.viewer.set_animation(self._meshcat.animation.Animation(), play=False)
            self._has_animation = False

    # ------------------------------------------------------------------ HTML export

    def html(self, title: str | None = None, *, controls: bool = True) -> str:
        """The scene as one self-contained HTML page (JavaScript inlined, animation included).

        Args:
            title: the page's title; default the viewer's (:attr:`title`).
            controls: keep meshcat's control panel (scene tree, animation play / pause);
                without it the page shows the scene only (e.g. for screenshots).

        Raises:
            error: the viewer is closed, or its server does not answer.
        """
        with self._talking():
            return page_html(self._viz.viewer.static_html(),
                             self.title if title is None else title, controls)

    def export_html(self, path: str | os.PathLike, *, title: str | None = None,
                    controls: bool = True, overwrite: bool = True) -> Path:
        """Write the scene to an HTML file that opens offline, atomically.

        The page is written to a temporary file beside ``path`` and then moved onto it, so
        that a failure never leaves half a page (nor a temporary file).

        Args:
            path: the file to write (its folder must exist).
            title: the page's title; default the viewer's (:attr:`title`).
            controls: keep meshcat's control panel (see :meth:`html`).
            overwrite: replace an existing file (default); if false, an existing file, also
                one made meanwhile by another process, is an error.

        Returns:
            the path written.

        Raises:
            error: the path is a folder, its folder does not exist, the file exists and
                ``overwrite`` is false, the file cannot be written, or the viewer is closed.
        """
        target = self._page_target(path, overwrite)
        return self._write_page(target, self.html(title, controls=controls), overwrite)

    def _page_target(self, path: str | os.PathLike, overwrite: bool) -> Path:
        """``path`` as a Path if a page may be written there (else the viewer's error)."""
        return check_output(path, overwrite)

    def _write_page(self, target: Path, text: str, overwrite: bool) -> Path:
        """Write ``text`` to ``target`` atomically; return ``target``."""
        return write_atomic(target, text, overwrite)
