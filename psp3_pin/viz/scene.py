"""The viewer's scene: floor, lights, camera, and the overlays (force arrows, frames).

It is a base class of :class:`psp3_pin.viz.viewer.Psp3Viewer` (the platform frame {T} and the
actuator forces are the overlays).

Everything here draws into meshcat through the viewer's visualizer (``self._viz``) and knows
nothing of the server; the viewer holds the lifecycle, the public display and animation, and
the HTML export.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from noc.errors import ShapeError
from noc.validation import as_float_array, as_vector, check_finite

from ..errors import Psp3Error
from ..validation import finite_number

_ROOT = "psp3"  # the robot's node under meshcat's /meshcat
_BACKGROUND = ((0.97, 0.98, 1.0), (0.80, 0.83, 0.88))  # top, bottom (RGB in [0, 1])
_ARROW_COLOR = 0xCC00CC
_AXIS_COLORS = (0xE02020, 0x20B020, 0x2050E0)
_ARROW_SHAFT_RADIUS = 0.004  # [m]
_ARROW_HEAD = (0.02, 0.0095)  # length, radius [m]
_ARROW_SIDE_OFFSET = 0.045  # arrow beside the slider, tangent to the rail circle [m]
_AXIS_SIZE = (0.10, 0.0095)  # length, radius [m] (thicker than the platform arms)
_TINY = 1e-6  # scale of an invisible (zero-length) part
_FLOOR_STEP = 0.1  # grid spacing of the floor [m]
_FLOOR_THICKNESS = 0.004  # [m]
_FLOOR_COLOR = 0xE2E5EA
_FLOOR_LINE_COLOR = 0xAEB4BE
_FLOOR_LINE_WIDTH = 0.0025  # [m]

# meshcat cylinders are along their local y axis: these rotations put y along x, y, z of {B}
_Y_TO_X = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
_Y_TO_Z = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])

# ---------------------------------------------------------------------------- helpers


def _number(name: str, value: object, low: float, high: float, *, closed: bool = True) -> float:
    """``value`` as a float in (low, high] (or (low, high) unless ``closed``)."""
    return finite_number(name, value, low, high, low_open=True, high_open=not closed)


def _translation(p: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, 3] = p
    return out


def _transform(rotation: np.ndarray, p: np.ndarray, scale=(1.0, 1.0, 1.0)) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = rotation @ np.diag(scale)
    out[:3, 3] = p
    return out


def _local_corners(geometry) -> np.ndarray:
    """Corners of the bounding box of a coal primitive in its own frame, (8, 3) [m]."""
    if hasattr(geometry, "halfSide"):
        half = np.asarray(geometry.halfSide, dtype=float)
    elif hasattr(geometry, "halfLength") and hasattr(geometry, "radius"):  # cylinder, cone
        half = np.array([geometry.radius, geometry.radius, geometry.halfLength])
    elif hasattr(geometry, "radius"):
        half = np.full(3, float(geometry.radius))
    else:  # unknown shape: its origin only
        half = np.zeros(3)
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    return signs * half


def _grid_mesh(half: float, step: float, z: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (V, 3) and triangles (T, 3) of flat bars every ``step`` over [-half, half]^2."""
    vertices, faces = [], []
    w = 0.5 * _FLOOR_LINE_WIDTH
    n = int(round(half / step))
    for k in range(-n, n + 1):
        c = k * step
        for x0, x1, y0, y1 in ((c - w, c + w, -half, half), (-half, half, c - w, c + w)):
            base = len(vertices)
            vertices += [[x0, y0, z], [x1, y0, z], [x1, y1, z], [x0, y1, z]]
            faces += [[base, base + 1, base + 2], [base, base + 2, base + 3]]
    return np.array(vertices, dtype=np.float32), np.array(faces, dtype=np.uint32)


def _arrow(length: float, head: tuple[float, float]) -> tuple[float, float, float, float]:
    """Shaft length, shaft centre, head scale and head centre of an arrow along +-z [m]."""
    size = abs(length)
    sign = 1.0 if length >= 0.0 else -1.0
    head_length = head[0]
    shaft = max(size - head_length, 0.0)
    k = min(1.0, size / head_length) if head_length > 0 else 1.0
    return shaft, sign * 0.5 * shaft, max(k, _TINY), sign * (shaft + 0.5 * k * head_length)


# ---------------------------------------------------------------------------- the viewer


class _Scene:
    """Drawing of the scene and the overlays.

    The viewer's ``__init__`` sets the attributes used here (``_viz``, ``_meshcat``,
    ``_model``, ``robot``, ``cut``, ``force_scale``).
    """

    def _node(self, path: str):
        return self._viz.viewer[path]

    def _set_visible(self, path: str, visible: bool) -> None:
        # Only on change: the server keeps every property message it gets.
        if self._visible.get(path) != visible:
            self._node(path).set_property("visible", bool(visible))
            self._visible[path] = visible

    def _build_scene(self, lo: np.ndarray, hi: np.ndarray) -> None:
        mg = self._meshcat.geometry
        top, bottom = _BACKGROUND
        self._node("/Background").set_property("top_color", list(top))
        self._node("/Background").set_property("bottom_color", list(bottom))
        # meshcat's axes would sit at the robot's centre (see frame_camera), and its grid of
        # 1-pixel lines is drawn unreliably by software WebGL: a floor of our own instead.
        self._node("/Axes").set_property("visible", False)
        self._node("/Grid").set_property("visible", False)
        half = math.ceil((float(np.max(np.abs(np.r_[lo[:2], hi[:2]]))) + 0.2) / _FLOOR_STEP)
        half *= _FLOOR_STEP
        floor = f"{_ROOT}/floor"
        self._node(f"{floor}/plate").set_object(
            mg.Box([2 * half, 2 * half, _FLOOR_THICKNESS]),
            mg.MeshPhongMaterial(color=_FLOOR_COLOR))
        self._node(f"{floor}/plate").set_transform(
            _translation([0.0, 0.0, lo[2] - 0.5 * _FLOOR_THICKNESS]))
        self._node(f"{floor}/lines").set_object(
            mg.TriangularMeshGeometry(*_grid_mesh(half, _FLOOR_STEP, lo[2] + 0.0005)),
            mg.MeshBasicMaterial(color=_FLOOR_LINE_COLOR))
        # force arrows: a group per leg (placed beside the slider), a unit shaft and a head
        arrow = mg.MeshPhongMaterial(color=_ARROW_COLOR)
        length, radius = _ARROW_HEAD
        for i in (1, 2, 3):
            base = f"{_ROOT}/forces/leg{i}"
            self._node(f"{base}/shaft").set_object(mg.Cylinder(1.0, _ARROW_SHAFT_RADIUS), arrow)
            self._node(f"{base}/head").set_object(
                mg.Cylinder(length, radiusTop=0.0, radiusBottom=radius), arrow)
        self._set_visible(f"{_ROOT}/forces", False)
        # platform frame {T}: x, y, z axes as red, green, blue cylinders
        length, radius = _AXIS_SIZE
        for axis, (name, rot) in enumerate((("x", _Y_TO_X), ("y", np.eye(3)), ("z", _Y_TO_Z))):
            node = self._node(f"{_ROOT}/frame/{name}")
            node.set_object(mg.Cylinder(length, radius),
                            mg.MeshPhongMaterial(color=_AXIS_COLORS[axis]))
            node.set_transform(_transform(rot, 0.5 * length * np.eye(3)[axis]))
        self._set_visible(f"{_ROOT}/frame", False)

    def _visual_nodes(self) -> list[tuple[int, str, np.ndarray]]:
        return [(k, self._viz.getViewerNodeName(g, pin.GeometryType.VISUAL),
                 np.asarray(g.meshScale, dtype=float))
                for k, g in enumerate(self._visual_model.geometryObjects)]

    def _points(self, visual_data) -> np.ndarray:
        """Corners of the bounding boxes of every visual, in {B}, (8 n, 3) [m]."""
        points = []
        for k, g in enumerate(self._visual_model.geometryObjects):
            m = visual_data.oMg[k]
            points.append(_local_corners(g.geometry) * np.asarray(g.meshScale) @ m.rotation.T
                          + m.translation)
        return np.vstack(points)

    def _bounds(self, visual_data) -> tuple[np.ndarray, np.ndarray]:
        points = self._points(visual_data)
        return points.min(axis=0), points.max(axis=0)

    def frame_camera(self, *, azimuth: float = math.radians(45.0),
                     elevation: float = math.radians(25.0), fov: float = math.radians(35.0),
                     fill: float = 0.95, aspect: float = 4.0 / 3.0) -> None:
        """Point the camera at the robot so that it fills most of the view.

        The centre of the robot's bounding box (at the pose last displayed) is put at the centre
        of the image, and the camera is set back along the view direction until the corners of
        every part are inside ``fill`` of the image.

        Args:
            azimuth: direction of the camera from the robot, about z of {B} from +x [rad]; the
                default 45 deg gives a 3/4 view that shows both tilts.
            elevation: height of the camera above the horizontal plane [rad].
            fov: vertical field of view [rad], in (0, pi).
            fill: fraction of the half image the robot may reach, in (0, 1].
            aspect: the width / height of the expected window (800 x 600 by default).

        Raises:
            InvalidParameter: a value out of its range.
        """
        _number("azimuth", azimuth, -math.inf, math.inf, closed=False)
        _number("elevation", elevation, -0.5 * math.pi, 0.5 * math.pi, closed=False)
        _number("fov", fov, 0.0, math.pi, closed=False)
        _number("fill", fill, 0.0, 1.0)
        _number("aspect", aspect, 0.0, math.inf, closed=False)
        points = self._points(self._viz.visual_data)
        centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
        back = np.array([math.cos(elevation) * math.cos(azimuth),
                         math.cos(elevation) * math.sin(azimuth), math.sin(elevation)])
        forward = -back
        right = np.cross(forward, [0.0, 0.0, 1.0])
        right /= np.linalg.norm(right)
        up = np.cross(right, forward)
        tan_v = math.tan(0.5 * fov) * fill
        tan_h = tan_v * aspect
        corners = points - centre
        distance = float(np.max(np.maximum(corners @ back + np.abs(corners @ up) / tan_v,
                                           corners @ back + np.abs(corners @ right) / tan_h)))
        eye = max(distance, 0.05) * back
        with self._talking():
            shift = _translation(-centre)  # meshcat's orbit looks at its origin: move the robot
            self._node(_ROOT).set_transform(shift)
            self._node("/Grid").set_transform(shift)
            self._node("/Cameras/default").set_transform(np.eye(4))
            camera = self._node("/Cameras/default/rotated/<object>")
            camera.set_property("position", [float(eye[0]), float(eye[2]), float(-eye[1])])
            camera.set_property("fov", math.degrees(fov))
            camera.set_property("zoom", 1.0)

    # ------------------------------------------------------------------ poses

    def _actuated(self, a: object, task: object) -> np.ndarray:
        if a is not None and task is not None:
            raise Psp3Error("give either a (actuated positions) or task=(z, theta, phi), "
                            "not both")
        if task is not None:
            z, theta, phi = as_vector(task, 3, "task")
            return np.asarray(self.robot.inverse_kinematics(z, theta, phi).a, dtype=float)
        if a is None:
            return np.array(self.robot.params.home_a, dtype=float)
        return as_vector(a, 3, "a")

    def _forces(self, forces: object, n: int | None) -> np.ndarray | None:
        """Forces as (3,) or, for n samples, (n, 3) [N]; None stays None."""
        if forces is None:
            return None
        arr = as_float_array(forces, "forces")
        if n is None or arr.shape == (3,):
            arr = as_vector(arr, 3, "forces")
            return arr if n is None else np.tile(arr, (n, 1))
        if arr.shape != (n, 3):
            raise ShapeError("forces", f"of shape (3,) or ({n}, 3), one row per trajectory "
                             "sample", arr.shape)
        check_finite(arr, "forces", f"of shape ({n}, 3)")
        return arr

    def _overlay_poses(self, data, visual_data, forces: np.ndarray | None):
        """Per overlay node: (rotation, position, scale) for the current kinematics."""
        poses: dict[str, tuple[np.ndarray, np.ndarray, tuple[float, float, float]]] = {}
        if self._platform_frame is not None:
            m = data.oMf[self._platform_frame]
            poses[f"{_ROOT}/frame"] = (m.rotation, m.translation, (1.0, 1.0, 1.0))
        if forces is None:
            return poses
        for i in range(3):
            k = self._slider_geoms[i]
            centre = (visual_data.oMg[k].translation if k is not None
                      else data.oMf[self._slider_frames[i]].translation)
            radial = np.array([centre[0], centre[1], 0.0])
            norm = np.linalg.norm(radial)
            radial = radial / norm if norm > 1e-9 else np.array([1.0, 0.0, 0.0])
            side = np.cross([0.0, 0.0, 1.0], radial)
            base = f"{_ROOT}/forces/leg{i + 1}"
            poses[base] = (np.eye(3), centre + _ARROW_SIDE_OFFSET * side, (1.0, 1.0, 1.0))
            shaft, shaft_at, k_head, head_at = _arrow(self.force_scale * float(forces[i]),
                                                      _ARROW_HEAD)
            sign = 1.0 if forces[i] >= 0 else -1.0
            poses[f"{base}/shaft"] = (_Y_TO_Z, np.array([0.0, 0.0, shaft_at]),
                                      (1.0, max(shaft, _TINY), 1.0))
            poses[f"{base}/head"] = (_Y_TO_Z, np.array([0.0, 0.0, head_at]),
                                     (k_head, sign * k_head, k_head))
        return poses

    def _kinematics(self, q: np.ndarray, data, visual_data) -> None:
        pin.forwardKinematics(self._model, data, q)
        pin.updateFramePlacements(self._model, data)
        pin.updateGeometryPlacements(self._model, data, self._visual_model, visual_data)

    def _show(self, a: np.ndarray, forces: np.ndarray | None, show_frames: bool) -> None:
        q = self.robot.configuration(a, self.cut)
        with self._talking():
            self._viz.display(q)
            pin.updateFramePlacements(self._model, self._viz.data)
            for path, (rot, p, scale) in self._overlay_poses(
                    self._viz.data, self._viz.visual_data, forces).items():
                self._node(path).set_transform(_transform(rot, p, scale))
            self._set_visible(f"{_ROOT}/forces", forces is not None)
            self._set_visible(f"{_ROOT}/frame", bool(show_frames))
