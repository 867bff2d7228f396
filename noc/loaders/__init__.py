"""Closed chains from model files: URDF with its closures, and MJCF.

One module per format or convention:

- :mod:`~noc.loaders.urdf`: URDF files read safely and checked (:func:`read_urdf`), and
  :func:`chain_from_urdf`, whose closures come from a closure file, a list of closures, or the
  frame names;
- :mod:`~noc.loaders.closure_file`: the example-parallel-robots YAML (``robot.yaml``:
  ``closed_loop``, ``type``, ``name_mot``, ``joint_name`` / ``joint_type``; and our ``axis``,
  ``axis2``, ``length`` for the closure kinds);
- :mod:`~noc.loaders.conventions`: the frame-name conventions (ours ``loop_<id>_<kind>_{1,2}``,
  onshape-to-robot's ``closing_<name>_{1,2}``);
- :mod:`~noc.loaders.mjcf`: MJCF files with ``<equality>`` constraints (connect, weld, joint
  couplings) and ``<actuator>`` (:func:`chain_from_mjcf`).

Where the file's pose does not close the loops, every loader takes as the reference pose
the closed pose nearest to it, every joint free
(:func:`noc.model.reference.closest_closed_pose`), or names the closures that no pose
closes. The limits below apply to every format; every loader reads them (and
:class:`~noc.chain.ClosedChain`) from this package at call time, so that setting
``noc.loaders.MAX_FILE_BYTES`` changes it everywhere.
"""

# pin and ClosedChain are attributes of the package: the loaders look ClosedChain up here
import pinocchio as pin  # noqa: F401

from ..model.chain import ClosedChain  # noqa: F401
from .closure_file import JOINT_TYPES, ClosureFile, read_closure_file
from .conventions import ONSHAPE_FRAME_PATTERN, detect_closures, onshape_closures
from .mjcf import chain_from_mjcf, read_mjcf
from .urdf import INERTIA_RTOL, chain_from_urdf, read_urdf

__all__ = ["INERTIA_RTOL", "JOINT_TYPES", "MAX_BODIES", "MAX_CHAIN_NV", "MAX_CLOSURES",
           "MAX_DEPTH", "MAX_ELEMENTS", "MAX_FILE_BYTES", "MAX_JOINTS", "MAX_YAML_BYTES",
           "MAX_YAML_DEPTH", "MAX_YAML_NODES", "ONSHAPE_FRAME_PATTERN", "ClosureFile",
           "chain_from_mjcf", "chain_from_urdf", "detect_closures", "onshape_closures",
           "read_closure_file", "read_mjcf", "read_urdf"]

# The limits below were measured on Pinocchio 4.1's parsers (benchmarks/hostile.py, each file
# parsed in a subprocess under a memory limit): its MJCF parser takes memory cubic in the
# velocity coordinates (200 hinges 0.36 GB, 300 0.97 GB, 999 24 GB), and both parsers recurse
# through the tree (a URDF chain of 4,000 links, an MJCF of 10,000 nested bodies crash the
# process). Every limit is checked before Pinocchio reads the file, in a pass that does not
# recurse.

#: The most joints a file may have (URDF ``<joint>``, fixed ones included; MJCF ``<joint>``
#: and ``<freejoint>``).
MAX_JOINTS = 1000

#: The most bodies a file may have (URDF ``<link>``, MJCF ``<body>``).
MAX_BODIES = 1001

#: The deepest nesting accepted: of the elements of an XML file (an MJCF body inside its
#: parent is one level), and of the links of a URDF's tree (a chain of joints from the root).
#: Pinocchio's parsers crash at about 4,000 (URDF) and 10,000 (MJCF).
MAX_DEPTH = 1000

#: The most XML elements of a file (visuals, geoms, sites and materials included): the parsed
#: tree and its line records take about 0.5 kB per element (100 MB at the limit).
MAX_ELEMENTS = 200_000

#: The most closures of a chain (MJCF ``<connect>`` and ``<weld>``, the pairs of a closure
#: file, the frame pairs of a URDF); more closures than velocity coordinates
#: (``MAX_CHAIN_NV``) cannot all close a loop.
MAX_CLOSURES = 200

#: The most velocity coordinates (``model.nv``) of a chain made by a loader: the chain's
#: ``pin.Data`` takes about 64 nv^3 bytes (0.5 GB at 200). An MJCF file's joints are counted
#: before Pinocchio parses it, as its MJCF parser takes about as much.
MAX_CHAIN_NV = 200

#: The largest file accepted, in bytes (or characters of URDF text).
MAX_FILE_BYTES = 50_000_000

#: The largest closure file (YAML) accepted [bytes]: a closure file holds a few lines per
#: closure, and the YAML parser reads about 1 MB/s.
MAX_YAML_BYTES = 1_000_000

#: The most values (YAML nodes) of a closure file, counted with its aliases expanded; a
#: file of nested aliases that expands beyond it is refused as soon as it passes it.
MAX_YAML_NODES = 10_000

#: The deepest nesting of a closure file (it is a mapping of lists of names: 3 levels).
MAX_YAML_DEPTH = 20
