"""The geometry a viewer shows: a URDF's visuals, or a skeleton of the chain.

The loaders keep only the kinematic and inertial model of a file (:class:`noc.ClosedChain`
holds no geometry), so a viewer's geometry comes from:

- :func:`urdf_visual_model`: the ``<visual>`` elements of the URDF the chain was loaded from,
  read again safely (:func:`noc.read_urdf`) and attached to the chain's model;
- :func:`mjcf_visual_model`: the ``<geom>`` elements of the MJCF file the chain was loaded
  from (screened by :func:`noc.loaders.read_mjcf` first);
- :func:`skeleton_model`: for any chain, also one whose file has no visuals: a capsule per
  segment from each joint (the base included) to each of its child joints and to each closure
  frame on it (none for a joint coupling, which has no frames; a joint with neither gets a
  segment to its centre of mass, if it is away from the joint), and a sphere at each joint.
  Sizes follow the chain's span at its reference pose.

Both return a ``pin.GeometryModel`` of ``GeometryType.VISUAL`` objects whose parent joints are
those of ``chain.model``; placements are in the parent joint's frame [m].
"""

from __future__ import annotations

import os
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin

from ..errors import InvalidFile, ShapeError
from ..loaders import read_mjcf, read_urdf
from ..model.chain import ClosedChain, check_chain

__all__ = ["mjcf_visual_model", "skeleton_model", "urdf_visual_model"]

#: Colours of the segments (RGBA in [0, 1]), by joint depth; the joints' spheres are grey.
_SEGMENT_COLORS = ((0.20, 0.45, 0.85, 1.0), (0.90, 0.45, 0.10, 1.0), (0.15, 0.65, 0.30, 1.0),
                   (0.75, 0.20, 0.55, 1.0), (0.85, 0.75, 0.10, 1.0))
_JOINT_COLOR = (0.35, 0.35, 0.40, 1.0)
_SHORTEST = 1e-9  # segments shorter than this are not drawn [m]


def _rotation_z_to(d: np.ndarray) -> np.ndarray:
    """A rotation (3, 3) taking +z to the unit vector ``d`` (3,)."""
    z = np.array([0.0, 0.0, 1.0])
    if float(d @ z) < -1.0 + 1e-12:
        return np.diag([1.0, -1.0, -1.0])
    return pin.Quaternion.FromTwoVectors(z, d).toRotationMatrix()


def _joint_frame(model: pin.Model, joint: int) -> int:
    """The frame of joint ``joint`` (0 for the universe)."""
    name = model.names[joint]
    if joint and model.existFrame(name, pin.FrameType.JOINT):
        return model.getFrameId(name, pin.FrameType.JOINT)
    return 0


def _segment_ends(chain: ClosedChain) -> list[list[np.ndarray]]:
    """Per joint, the far ends (3,) of its segments in the joint's frame [m]."""
    model = chain.model
    ends: list[list[np.ndarray]] = [[] for _ in range(model.njoints)]
    for j in range(1, model.njoints):
        ends[model.parents[j]].append(np.array(model.jointPlacements[j].translation))
    for c, (f1, f2) in zip(chain.closures, chain.closure_frames, strict=True):
        if c.kind == "coupling":  # a joint coupling has no frames to reach
            continue
        for f in (f1, f2):
            frame = model.frames[f]
            ends[frame.parentJoint].append(np.array(frame.placement.translation))
    for j in range(1, model.njoints):
        lever = np.array(model.inertias[j].lever)
        if not ends[j] and np.linalg.norm(lever) > _SHORTEST:
            ends[j].append(lever)
    return ends


def _span(chain: ClosedChain, ends: list[list[np.ndarray]]) -> float:
    """The largest extent of the joints and segment ends at the reference pose [m]."""
    model = chain.model
    data = model.createData()
    pin.forwardKinematics(model, data, chain.q_reference)
    points = [np.zeros(3)]
    for j in range(model.njoints):
        m = data.oMi[j]
        points.append(np.array(m.translation))
        points += [m.act(p) for p in ends[j]]
    pts = np.array(points)
    return float(np.max(pts.max(axis=0) - pts.min(axis=0)))


def skeleton_model(chain: ClosedChain, radius: float | None = None) -> pin.GeometryModel:
    """A stick figure of the chain: capsules between its joints, spheres at the joints.

    Args:
        chain: the chain (:class:`noc.ClosedChain`).
        radius: the capsules' radius [m] (the spheres' is 1.6 times it); default 1.5 % of the
            chain's span at ``chain.q_reference`` (1 mm if it has no extent).

    Returns:
        the visual geometry, one ``noc_segment_<joint>_<k>`` capsule per segment and one
        ``noc_joint_<joint>`` sphere per joint (not the base), on ``chain.model``'s joints.

    Raises:
        InvalidChain: ``chain`` is not a :class:`noc.ClosedChain`.
        ShapeError: ``radius`` is not a positive finite number.
    """
    chain = check_chain(chain)
    model = chain.model
    ends = _segment_ends(chain)
    if radius is None:
        span = _span(chain, ends)
        radius = 0.015 * span if span > 1e-6 else 1e-3
    try:
        radius = float(radius)
    except (TypeError, ValueError):
        raise ShapeError("radius", "a positive finite number [m]", radius) from None
    if not (np.isfinite(radius) and radius > 0.0):
        raise ShapeError("radius", "a positive finite number [m]", radius)
    geometry = pin.GeometryModel()
    for j in range(model.njoints):
        frame = _joint_frame(model, j)
        color = np.array(_SEGMENT_COLORS[(j - 1) % len(_SEGMENT_COLORS)] if j else _JOINT_COLOR)
        for k, end in enumerate(ends[j]):
            length = float(np.linalg.norm(end))
            if length < _SHORTEST:
                continue
            placement = pin.SE3(_rotation_z_to(end / length), 0.5 * end)
            obj = pin.GeometryObject(f"noc_segment_{model.names[j]}_{k}", j, frame, placement,
                                     coal.Capsule(radius, length))
            obj.meshColor = color
            geometry.addGeometryObject(obj)
        if j:
            obj = pin.GeometryObject(f"noc_joint_{model.names[j]}", j, frame, pin.SE3.Identity(),
                                     coal.Sphere(1.6 * radius))
            obj.meshColor = np.array(_JOINT_COLOR)
            geometry.addGeometryObject(obj)
    return geometry


def urdf_visual_model(chain: ClosedChain, source: str | os.PathLike,
                      package_dirs: list[str] | None = None) -> pin.GeometryModel:
    """The ``<visual>`` elements of the URDF a chain was loaded from, on the chain's model.

    Args:
        chain: the chain (e.g. from :func:`noc.chain_from_urdf` of ``source``).
        source: the URDF file (or its text), read safely by :func:`noc.read_urdf`.
        package_dirs: folders to look for meshes in; default the URDF's folder.

    Returns:
        the visual geometry (empty if the file has no ``<visual>``).

    Raises:
        InvalidChain: ``chain`` is not a :class:`noc.ClosedChain`.
        InvalidFile: the file cannot be read (as :func:`noc.read_urdf`), or its visuals do not
            fit the chain's model (another robot's file) or name meshes that cannot be loaded.
    """
    chain = check_chain(chain)
    _, text = read_urdf(source)
    is_text = isinstance(source, str) and source.lstrip().startswith("<")
    name = "<string>" if is_text else str(source)
    if package_dirs is None:
        package_dirs = [] if is_text else [str(Path(source).resolve().parent)]
    try:
        return pin.buildGeomFromUrdfString(chain.model, text, pin.GeometryType.VISUAL,
                                           package_dirs=package_dirs)
    except (RuntimeError, ValueError, OSError) as exc:
        raise InvalidFile(name, f"its visuals cannot be attached to the chain's model: {exc}; "
                          "give the URDF the chain was loaded from") from None


def mjcf_visual_model(chain: ClosedChain, path: str | os.PathLike) -> pin.GeometryModel:
    """The geometry (``<geom>``) of the MJCF file a chain was loaded from, on the chain's model.

    Args:
        chain: the chain (e.g. from :func:`noc.chain_from_mjcf` of ``path``).
        path: the ``.xml`` file; it is screened by :func:`noc.loaders.read_mjcf` before
            Pinocchio reads its geometry.

    Returns:
        the visual geometry (MuJoCo's colours kept).

    Raises:
        InvalidChain: ``chain`` is not a :class:`noc.ClosedChain`.
        InvalidFile: the file cannot be read (as :func:`noc.loaders.read_mjcf`), or its
            geometry does not fit the chain's model (another robot's file).
    """
    chain = check_chain(chain)
    read_mjcf(path)  # the same screening as the loader's: size, XML safety, no <include>
    try:
        return pin.buildGeomFromMJCF(chain.model, os.fspath(path), pin.GeometryType.VISUAL)
    except (RuntimeError, ValueError, OSError) as exc:
        raise InvalidFile(str(path), f"its geometry cannot be attached to the chain's model: "
                          f"{exc}; give the MJCF file the chain was loaded from") from None
