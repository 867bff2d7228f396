"""Closed chains from model files: URDF with its closures, and MJCF.

One module per format or convention:

- :mod:`~noc.loaders.urdf`: URDF files read safely and checked (:func:`read_urdf`), and
  :func:`chain_from_urdf`, whose closures come from a closure file, a list of closures, or the
  frame names;
- :mod:`~noc.loaders.closure_file`: the example-parallel-robots YAML (``robot.yaml``:
  ``closed_loop``, ``type``, ``name_mot``, ``joint_name`` / ``joint_type``);
- :mod:`~noc.loaders.conventions`: the frame-name conventions (ours ``loop_<id>_<kind>_{1,2}``,
  onshape-to-robot's ``closing_<name>_{1,2}``);
- :mod:`~noc.loaders.mjcf`: MJCF files with ``<equality>`` constraints and ``<actuator>``
  (:func:`chain_from_mjcf`).

Every loader assembles the file's reference pose when it does not close the loops
(:func:`noc.assembly.assemble`). The limits below apply to every format; every loader reads
them (and :class:`~noc.chain.ClosedChain`) from this package at call time, so that setting
``noc.loaders.MAX_FILE_BYTES`` changes it everywhere.
"""

# pin and ClosedChain are attributes of the package: the loaders look ClosedChain up here
import pinocchio as pin  # noqa: F401

from ..model.chain import ClosedChain  # noqa: F401
from .closure_file import JOINT_TYPES, ClosureFile, read_closure_file
from .conventions import ONSHAPE_FRAME_PATTERN, detect_closures, onshape_closures
from .mjcf import chain_from_mjcf, read_mjcf
from .urdf import INERTIA_RTOL, chain_from_urdf, read_urdf

__all__ = ["INERTIA_RTOL", "JOINT_TYPES", "MAX_CHAIN_NV", "MAX_FILE_BYTES", "MAX_JOINTS",
           "ONSHAPE_FRAME_PATTERN", "ClosureFile", "chain_from_mjcf", "chain_from_urdf",
           "detect_closures", "onshape_closures", "read_closure_file", "read_mjcf",
           "read_urdf"]

#: The most joints a file may have (a URDF also at most ``MAX_JOINTS + 1`` links); larger
#: files are refused before Pinocchio parses them.
MAX_JOINTS = 1000

#: The most velocity coordinates (``model.nv``) of a chain made by a loader: the chain's
#: ``pin.Data`` takes about 64 nv^3 bytes (0.5 GB at 200).
MAX_CHAIN_NV = 200

#: The largest file accepted, in bytes (or characters of URDF text).
MAX_FILE_BYTES = 50_000_000
