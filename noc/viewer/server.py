"""A safe meshcat server: start it, talk to it with timeouts, and always stop it.

Robot-agnostic machinery for any Meshcat viewer built on noc (:class:`noc.viewer.ChainViewer`,
and ``psp3_pin.viz.Psp3Viewer``):

- :class:`MeshcatServer` runs meshcat's own server (ZeroMQ bridge plus web page) in a
  subprocess. Its web page listens on :data:`LOOPBACK` (127.0.0.1, this machine only) unless
  ``host`` says otherwise; its ZeroMQ control socket always stays on 127.0.0.1. A watchdog
  thread in the server makes it exit when its parent process is gone (so not even a killed
  Python leaves a server behind); its output is drained so that it can never block on a full
  pipe, and it runs in a session of its own so that Ctrl-C in a notebook does not kill it.
  :meth:`MeshcatServer.stop` terminates it by pid (SIGTERM, SIGKILL after 5 s) and reaps it.
- :func:`client_window` is a meshcat client whose socket waits for each reply at most
  :data:`SERVER_REPLY_TIMEOUT` seconds, so that a dead server raises instead of hanging.
- :func:`import_meshcat` imports meshcat lazily; without it, :class:`ViewerError` with the
  message :data:`MESHCAT_MISSING`.

Every error here is a :class:`ViewerError` (a :class:`noc.NocError` and ``RuntimeError``).
Meshcat 0.3.2's ``captureImage`` waits forever without a connected browser and
``MeshcatVisualizer.setCameraPosition`` fails: neither is used by noc.
"""

from __future__ import annotations

import contextlib
import os
import queue
import subprocess
import sys
import threading
import time
from collections import deque
from collections.abc import Callable
from types import ModuleType
from typing import Any

from ..errors import NocError, shown

__all__ = [
    "LOOPBACK",
    "MESHCAT_MISSING",
    "SERVER_REPLY_TIMEOUT",
    "SERVER_START_TIMEOUT",
    "MeshcatServer",
    "ViewerError",
    "can_open_a_browser",
    "check_host",
    "client_window",
    "import_meshcat",
    "page_html",
    "shutdown",
]


class ViewerError(NocError, RuntimeError):
    """A viewer cannot do what was asked.

    Meshcat is missing, the server does not start or answer, the viewer is closed, an option
    is out of its range, or an output path cannot be written.
    """


#: The message of the error raised when meshcat is not installed.
MESHCAT_MISSING = ('meshcat is needed for viewing: pip install "psp3-noc[viz]", or from a '
                   'checkout of the project: pip install ".[viz]"')
#: Seconds to wait for the meshcat server to start, and for each of its replies.
SERVER_START_TIMEOUT = 30.0
SERVER_REPLY_TIMEOUT = 20.0

#: The interface the live viewer listens on unless told otherwise: this machine only.
LOOPBACK = "127.0.0.1"

# Runs in the server process: meshcat's server, which also exits when this process is gone (its
# parent pid changes), so that not even a killed Python leaves a server behind. meshcat's own
# main() binds ZeroMQ to 127.0.0.1 but its web server to every interface (tornado's default
# address ""); here the web server listens on the host given (loopback by default) and ZeroMQ,
# which only this process talks to, stays on loopback.
_SERVER_BOOTSTRAP = r"""
import os, sys, threading, time
parent, host = int(sys.argv[1]), sys.argv[2]
def _watch():
    while True:
        if os.getppid() != parent:
            os._exit(0)
        time.sleep(0.25)
threading.Thread(target=_watch, daemon=True).start()
import tornado.web
from meshcat.servers import zmqserver
_listen = tornado.web.Application.listen
def listen(self, port, address=host, **kwargs):
    return _listen(self, port, address=address, **kwargs)
tornado.web.Application.listen = listen
bridge = zmqserver.ZMQWebSocketBridge(host="127.0.0.1")
shown = host if host not in ("", "0.0.0.0", "::") else "127.0.0.1"
print("zmq_url=" + bridge.zmq_url, flush=True)
print("web_url=" + bridge.web_url.replace("//127.0.0.1:", "//" + (
    "[" + shown + "]" if ":" in shown else shown) + ":", 1), flush=True)
try:
    bridge.run()
except KeyboardInterrupt:
    pass
"""


def import_meshcat() -> tuple[ModuleType, ModuleType, type]:
    """meshcat, zmq and pinocchio's ``MeshcatVisualizer``, imported now.

    Raises:
        ViewerError: meshcat (or pyzmq) is not installed; the message is
            :data:`MESHCAT_MISSING`.
    """
    try:
        import meshcat
        import meshcat.animation
        import meshcat.geometry
        import meshcat.visualizer
        import zmq
        from pinocchio.visualize import MeshcatVisualizer
    except ImportError as exc:
        raise ViewerError(MESHCAT_MISSING) from exc
    return meshcat, zmq, MeshcatVisualizer


# ---------------------------------------------------------------------------- the server


def _drain(stream, sink: Callable[[str], None], at_end: Callable[[], None] | None) -> None:
    """Read a pipe of the server to its end, so that a full pipe never blocks the server."""
    try:
        for raw in iter(stream.readline, b""):
            sink(raw.decode("utf-8", "replace").rstrip())
    except (OSError, ValueError):  # closed under us
        pass
    finally:
        if at_end is not None:
            at_end()


class MeshcatServer:
    """A meshcat server subprocess: start, URLs, stop (by pid, then wait).

    Args:
        meshcat_module: the imported ``meshcat`` package (from :func:`import_meshcat`); its
            folder is put on the server's ``PYTHONPATH``.
        host: the interface the web page listens on (default :data:`LOOPBACK`); ``0.0.0.0``
            opens it to the network, deliberately. ZeroMQ always listens on 127.0.0.1.

    Attributes:
        pid: the server's process id.
        zmq_url: the ZeroMQ address, e.g. ``tcp://127.0.0.1:6000``.
        web_url: the live page, e.g. ``http://127.0.0.1:7000/static/``.

    Raises:
        ViewerError: the server did not print its addresses within
            :data:`SERVER_START_TIMEOUT` seconds, or exited at start (its last messages are
            in the error); the process is stopped before the error is raised.
    """

    def __init__(self, meshcat_module: ModuleType, host: str = LOOPBACK) -> None:
        env = dict(os.environ)
        site = os.path.dirname(os.path.dirname(os.path.abspath(meshcat_module.__file__)))
        env["PYTHONPATH"] = os.pathsep.join(p for p in (site, env.get("PYTHONPATH")) if p)
        self.proc = subprocess.Popen(
            [sys.executable, "-u", "-c", _SERVER_BOOTSTRAP, str(os.getpid()), host],
            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env,
            start_new_session=True)  # Ctrl-C in a terminal or a notebook does not reach it
        self.pid = self.proc.pid
        self._lines: queue.Queue[str | None] = queue.Queue()
        self._errors: deque[str] = deque(maxlen=20)
        self._threads = [
            threading.Thread(target=_drain, args=(self.proc.stdout, self._lines.put,
                                                  lambda: self._lines.put(None)),
                             daemon=True, name=f"meshcat-{self.pid}-out"),
            threading.Thread(target=_drain, args=(self.proc.stderr, self._errors.append, None),
                             daemon=True, name=f"meshcat-{self.pid}-err"),
        ]
        for thread in self._threads:
            thread.start()
        try:
            self.zmq_url = self._expect("zmq_url=")
            self.web_url = self._expect("web_url=")
        except BaseException:
            self.stop()
            raise

    def _expect(self, prefix: str) -> str:
        deadline = time.monotonic() + SERVER_START_TIMEOUT
        while True:
            try:
                line = self._lines.get(timeout=max(deadline - time.monotonic(), 0.0))
            except queue.Empty:
                raise ViewerError(f"the meshcat server did not start within "
                                f"{SERVER_START_TIMEOUT:g} s") from None
            if line is None:
                self.proc.wait(timeout=5)
                # its stderr read to the end first: the last messages may come after stdout's
                self._threads[1].join(timeout=5)
                detail = " | ".join(list(self._errors)[-3:]) or "no message"
                raise ViewerError(f"the meshcat server exited at start (status "
                                f"{self.proc.returncode}): {detail}")
            if line.startswith(prefix):
                return line[len(prefix):].strip()

    def alive(self) -> bool:
        """Whether the server process is still running."""
        return self.proc.poll() is None

    def stop(self) -> None:
        """Terminate the server (SIGTERM, then SIGKILL after 5 s) and reap it. Idempotent."""
        proc = self.proc
        if proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                proc.terminate()
            try:
                proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                with contextlib.suppress(ProcessLookupError):
                    proc.kill()
                proc.wait()
        for thread in self._threads:
            thread.join(timeout=2)
        for stream in (proc.stdout, proc.stderr):
            if stream is not None:
                with contextlib.suppress(OSError):
                    stream.close()


def client_window(meshcat: ModuleType, zmq: ModuleType, zmq_url: str, web_url: str) -> Any:
    """A client of the server: meshcat's ViewerWindow with one socket that times out.

    Its socket waits at most :data:`SERVER_REPLY_TIMEOUT` seconds to send and to receive
    (``zmq.ZMQError`` then, which a viewer turns into :class:`ViewerError`); pass it as
    ``meshcat.Visualizer(window=...)``.

    ``ViewerWindow(start_server=False)`` would ask the server for the URL we already have, open
    a second socket (leaking the first) and print the URL; its replies would have no timeout.
    """

    class Window(meshcat.visualizer.ViewerWindow):
        def __init__(self) -> None:  # no super().__init__(): see above
            self.server_proc = None
            self.zmq_url, self.web_url = zmq_url, web_url
            self.connect_zmq()

        def connect_zmq(self) -> None:
            self.zmq_socket = self.context.socket(zmq.REQ)
            timeout = int(SERVER_REPLY_TIMEOUT * 1000)
            for option, value in ((zmq.RCVTIMEO, timeout), (zmq.SNDTIMEO, timeout),
                                  (zmq.LINGER, 0)):
                self.zmq_socket.setsockopt(option, value)
            self.zmq_socket.connect(self.zmq_url)

    return Window()


def shutdown(server: MeshcatServer, sockets: list) -> None:
    """Close the client sockets, then stop the server (the viewer's finalizer)."""
    for socket in sockets:
        with contextlib.suppress(Exception):
            socket.close(linger=0)
    sockets.clear()
    server.stop()


def can_open_a_browser() -> bool:
    """Whether a graphical browser can be expected (no console browser taking the terminal)."""
    if sys.platform in ("win32", "darwin"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def check_host(host: object) -> str:
    """``host`` stripped, if it can be an interface address or name, else :class:`ViewerError`.

    E.g. ``127.0.0.1`` (this machine only), ``::1``, ``0.0.0.0`` (every interface).
    """
    if not isinstance(host, str) or not host.strip() or len(host) > 255:
        raise ViewerError(f"host must be an interface address or name, e.g. 127.0.0.1 (this "
                          f"machine only) or 0.0.0.0 (all); got {shown(host)}")
    return host.strip()


def page_html(static_html: str, title: str, controls: bool = True) -> str:
    """Meshcat's static page (``Visualizer.static_html()``) with a title, optionally bare.

    Args:
        static_html: the page meshcat gives (JavaScript inlined, animation included).
        title: the page's title (HTML-escaped here).
        controls: keep meshcat's control panel (scene tree, animation play / pause); without
            it the page shows the scene only (e.g. for screenshots).
    """
    escaped = str(title).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
    text = static_html.replace("<title>MeshCat</title>", f"<title>{escaped}</title>", 1)
    if not controls:
        text = text.replace("</head>", "<style>.dg { display: none !important; }</style>"
                            "</head>", 1)
    return text
