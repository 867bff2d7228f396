"""The meshcat server of the viewer (private): :mod:`noc.viewer.server`, with psp3's errors.

The server management is generic and lives in :mod:`noc.viewer.server` (a subprocess running
meshcat's own server, its web page on 127.0.0.1 unless told otherwise, a watchdog that makes it
exit when its parent process is gone, drained pipes, replies awaited with a timeout). This
module gives :class:`psp3_pin.viz.viewer.Psp3Viewer` the names it uses, with every error of
the server turned into :class:`psp3_pin.errors.Psp3Error` (same message).
"""

from __future__ import annotations

from types import ModuleType

from noc.viewer import server as _noc_server
from noc.viewer.server import (
    LOOPBACK,
    MESHCAT_MISSING,
    SERVER_REPLY_TIMEOUT,
    SERVER_START_TIMEOUT,
    MeshcatServer,
    ViewerError,
)
from noc.viewer.server import can_open_a_browser as _can_open_a_browser
from noc.viewer.server import client_window as _window
from noc.viewer.server import shutdown as _shutdown

from ..errors import Psp3Error

__all__ = ["LOOPBACK", "MESHCAT_MISSING", "SERVER_REPLY_TIMEOUT", "SERVER_START_TIMEOUT",
           "_Server", "_can_open_a_browser", "_import_meshcat", "_shutdown", "_window"]


def _import_meshcat() -> tuple[ModuleType, ModuleType, type]:
    """The meshcat modules and pinocchio's MeshcatVisualizer; Psp3Error if meshcat is missing."""
    try:
        return _noc_server.import_meshcat()
    except ViewerError as exc:
        raise Psp3Error(MESHCAT_MISSING) from exc.__cause__


class _Server(MeshcatServer):
    """:class:`noc.viewer.server.MeshcatServer`, raising :class:`Psp3Error` if it cannot start."""

    def __init__(self, meshcat_module: ModuleType, host: str = LOOPBACK) -> None:
        try:
            super().__init__(meshcat_module, host)
        except ViewerError as exc:
            raise Psp3Error(str(exc)) from None
