"""Seeing any closed chain: a Meshcat viewer in a safe server, with offline HTML export.

- :mod:`noc.viewer.server`: the meshcat server process (loopback by default, a watchdog, reply
  timeouts, always stopped), shared by every viewer built on noc;
- :mod:`noc.viewer.skeleton`: the geometry shown: a URDF's ``<visual>`` or an MJCF file's
  ``<geom>`` elements, or a skeleton (a capsule per segment from a joint to its child joints
  and closure frames) for models without visuals;
- :mod:`noc.viewer.lifecycle`: :class:`MeshcatViewer`, the lifecycle every viewer shares (start,
  serve on localhost, the frames of an animation, stop, HTML export);
- :mod:`noc.viewer.chain_viewer`: :class:`ChainViewer`, a view of a :class:`noc.ClosedChain`.

Importing this package does not import meshcat; a viewer does, when it is made.
"""

from .chain_viewer import MAX_FRAMES, ChainViewer
from .lifecycle import MeshcatViewer
from .server import LOOPBACK, MESHCAT_MISSING, ViewerError
from .skeleton import mjcf_visual_model, skeleton_model, urdf_visual_model

__all__ = ["LOOPBACK", "MAX_FRAMES", "MESHCAT_MISSING", "ChainViewer", "MeshcatViewer",
           "ViewerError", "mjcf_visual_model", "skeleton_model", "urdf_visual_model"]
