"""The robot's URDF text: ``psp3.urdf.xacro`` expanded by xacrodoc for given parameters.

One xacro file describes every cut of the mechanism (see ``docs/architecture.md`` and
``urdf/README.md``); its ``cut`` argument chooses ``"spherical"`` (9 joints, two point closures),
``"platform"`` (15 joints, two weld closures) or ``"floating"`` (the platform on a URDF
``floating`` joint, which Pinocchio's parser turns into a free-flyer; 7 joints, nq = 13,
nv = 12, three point closures). All lengths are in metres, masses in kilograms, inertias in
kg m^2 about the platform centre P in {T}, angles in radians.

Numbers go to xacro as ``repr(float(x))``, the shortest text that reads back as the same double,
so the URDF holds the parameters exactly. The expansion contains no path, time or host name: the
committed files ``urdf/psp3_<cut>_cut.urdf`` are reproducible byte for byte with
:func:`regenerate`.
"""

from __future__ import annotations

import threading
from pathlib import Path

from xacrodoc import XacroDoc

from .cuts import CUTS, check_cut
from .params import Psp3Params

__all__ = [
    "CUTS",
    "committed_urdf_path",
    "regenerate",
    "urdf_string",
    "xacro_args",
    "xacro_path",
]

#: The ways of cutting the loops open, as accepted by the xacro's ``cut`` argument.
_XACRO_NAME = "psp3.urdf.xacro"
_PACKAGE_DIR = Path(__file__).resolve().parents[1]  # psp3_pin/
_REPO_URDF_DIR = _PACKAGE_DIR.parent / "urdf"
# xacro keeps its substitution arguments in module-level state: one expansion at a time.
_XACRO_LOCK = threading.Lock()


def xacro_path() -> Path:
    """The path of ``psp3.urdf.xacro``.

    An installed wheel carries a copy at ``psp3_pin/_data/psp3.urdf.xacro``, which is used first;
    otherwise (a source checkout) ``<repo>/urdf/psp3.urdf.xacro``.

    Raises:
        FileNotFoundError: neither file exists (a broken installation).
    """
    candidates = (_PACKAGE_DIR / "_data" / _XACRO_NAME, _REPO_URDF_DIR / _XACRO_NAME)
    for path in candidates:
        if path.is_file():
            return path
    raise FileNotFoundError(
        f"the robot description {_XACRO_NAME} was not found; looked at "
        + " and ".join(str(p) for p in candidates)
        + ". Reinstall psp3-noc, or run from a source checkout that has urdf/.")


def _num(value: float) -> str:
    return repr(float(value))


def xacro_args(params: Psp3Params) -> dict[str, str]:
    """The xacro arguments that put ``params`` into the URDF, as exact decimal text.

    Every field of :class:`~psp3_pin.model.params.Psp3Params` that a URDF can hold is mapped:
    ``rail_radii`` -> ``r1 r2 r3`` [m], ``rail_angles`` -> ``g1 g2 g3`` [rad], ``arm_angles`` ->
    ``alpha1 alpha2 alpha3`` [rad], ``slider_mass``, ``platform_mass`` [kg],
    ``platform_inertia`` -> ``ixx iyy izz ixy ixz iyz`` [kg m^2, about P in {T}], ``a_limits``
    -> ``a_lower a_upper`` [m], ``angle_limit`` [rad], ``b_limits`` -> ``b_lower b_upper`` [m],
    ``actuator_effort`` -> ``effort`` [N], ``actuator_velocity`` -> ``velocity`` [m/s].
    ``gravity`` and ``home_a`` have no place in a URDF: gravity is set on the Pinocchio model
    (:func:`psp3_pin.model.build_model`), the home pose is the caller's.

    Returns:
        a new dict, argument name -> value text (no ``cut``; :func:`urdf_string` adds it).
    """
    args: dict[str, str] = {}
    for i in range(3):
        args[f"r{i + 1}"] = _num(params.rail_radii[i])
        args[f"g{i + 1}"] = _num(params.rail_angles[i])
        args[f"alpha{i + 1}"] = _num(params.arm_angles[i])
    args["slider_mass"] = _num(params.slider_mass)
    args["platform_mass"] = _num(params.platform_mass)
    inertia = params.platform_inertia
    for name, (row, col) in (("ixx", (0, 0)), ("iyy", (1, 1)), ("izz", (2, 2)),
                             ("ixy", (0, 1)), ("ixz", (0, 2)), ("iyz", (1, 2))):
        args[name] = _num(inertia[row][col])
    args["a_lower"], args["a_upper"] = (_num(v) for v in params.a_limits)
    args["angle_limit"] = _num(params.angle_limit)
    args["b_lower"], args["b_upper"] = (_num(v) for v in params.b_limits)
    args["effort"] = _num(params.actuator_effort)
    args["velocity"] = _num(params.actuator_velocity)
    return args


def urdf_string(params: Psp3Params | None = None, cut: str = "spherical") -> str:
    """The URDF of the robot for ``params`` (the paper's example if ``None``), one cut.

    Args:
        params: the robot parameters; ``None`` uses the xacro's defaults, which equal
            ``Psp3Params()`` and give the committed files.
        cut: ``"spherical"``, ``"platform"`` or ``"floating"`` (see the module docstring).

    Returns:
        the URDF XML text.

    Raises:
        InvalidParameter: ``cut`` is not one of :data:`CUTS`.
        FileNotFoundError: the xacro file is missing (see :func:`xacro_path`).

    Thread-safe: expansions are serialised, since xacro keeps module-level state.
    """
    check_cut(cut)
    subargs = {} if params is None else xacro_args(params)
    subargs["cut"] = cut
    path = xacro_path()
    with _XACRO_LOCK:
        # walk_up=False: the file uses no ROS packages; walking up would register a new package
        # finder in xacrodoc's global list on every call.
        doc = XacroDoc.from_file(path, walk_up=False, subargs=subargs)
        return doc.to_urdf_string()


def committed_urdf_path(cut: str) -> Path:
    """The path of the committed URDF of a cut, ``<repo>/urdf/psp3_<cut>_cut.urdf``.

    Only a source checkout has these files; the path is returned whether or not it exists.

    Raises:
        InvalidParameter: ``cut`` is not one of :data:`CUTS`.
    """
    return _REPO_URDF_DIR / f"psp3_{check_cut(cut)}_cut.urdf"


def regenerate(directory: str | Path = _REPO_URDF_DIR) -> list[Path]:
    """Write ``psp3_<cut>_cut.urdf`` of every cut with the default parameters into a directory.

    Args:
        directory: where to write (created if missing); by default the repository's ``urdf/``.

    Returns:
        the paths written, in the order of :data:`CUTS` (spherical, platform, floating).
    """
    out_dir = Path(directory)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for cut in CUTS:
        path = out_dir / f"psp3_{cut}_cut.urdf"
        with open(path, "w", encoding="utf-8", newline="\n") as handle:
            handle.write(urdf_string(None, cut))
        written.append(path)
    return written
