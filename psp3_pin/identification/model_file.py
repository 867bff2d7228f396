"""Identified models of the 3-PSP as JSON files (``psp3 identify --output model.json``).

A model file holds what identifies the robot it came from and what the forces need:

- ``format`` (:data:`FORMAT`) and ``version`` (:data:`VERSION`);
- ``robot``: the :class:`~psp3_pin.Psp3Params` of the nominal robot (SI, radians) and ``cut``;
- ``identification``: :meth:`noc.Identification.to_dict` (base parameter names, estimates,
  standard deviations, the regrouping, the standard names, the friction flag, the
  information matrix and the identified ranges of a1..3, their velocities and accelerations);
- ``consistent``: a physically consistent standard parameter set (``theta`` over
  ``standard_names``, Pinocchio's per-body order) and, with friction, the viscous and Coulomb
  coefficients of each actuated joint (:class:`noc.Friction`), and the covariance of its base
  values (``covariance``, b x b).

Files written before the information matrix, the ranges and the covariance were kept (issue
25) still load: :attr:`IdentifiedModel.notes` then says what they lack (the standard
deviations ignore the correlations; no extrapolation check).

:func:`read_model` refuses, in one line, a file that is not such a model, a model of another
robot (another geometry or gravity) or of another cut.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

import noc
from noc.errors import shown

from .._io import short, write_atomic
from ..errors import Psp3Error
from ..model import CUTS, Psp3Params

__all__ = ["FORMAT", "GEOMETRY", "MAX_MODEL_BYTES", "VERSION", "IdentifiedModel",
           "ModelFileError", "model_cut", "model_dict", "read_model", "write_model"]

FORMAT = "psp3-identified-model"
VERSION = 1
#: The fields of :class:`~psp3_pin.Psp3Params` that make two robots the same mechanism.
GEOMETRY = ("rail_radii", "rail_angles", "arm_angles", "gravity")


class ModelFileError(Psp3Error, ValueError):
    """A model file is unreadable, malformed, or of another robot or cut."""


@dataclass(frozen=True, eq=False)
class IdentifiedModel:
    """An identified model read from a file.

    Attributes:
        path: the file.
        params: the nominal robot it was identified on.
        cut: the chain's cut.
        names: the base parameters' names, (b,).
        estimate: their estimates, (b,) [SI].
        std: their standard deviations, (b,).
        standard_names: the standard parameters' names, (p,).
        theta: the consistent standard set, (p,) [kg, kg m, kg m^2].
        friction: the identified friction, or ``None``.
        data: the whole file as read.
        identification: the :class:`noc.Identification` of the file (its information and
            ranges None in an older file).
        covariance: the covariance of the consistent set's base values, (b, b), or None in
            an older file.
        notes: what an older file lacks, one sentence each.
    """

    path: Path
    params: Psp3Params
    cut: str
    names: list[str]
    estimate: np.ndarray
    std: np.ndarray
    standard_names: list[str]
    theta: np.ndarray
    friction: noc.Friction | None
    data: dict
    identification: noc.Identification | None = None
    covariance: np.ndarray | None = None
    notes: tuple[str, ...] = ()

    def chain(self, chain: noc.ClosedChain) -> noc.ClosedChain:
        """``chain`` (the nominal one of the same cut) with the identified inertias."""
        return noc.with_parameters(chain, self.theta)


def model_dict(ident: noc.Identification, consistent: noc.ConsistentEstimate,
               params: Psp3Params, cut: str) -> dict:
    """The JSON-able content of a model file (see the module docstring)."""
    names = noc.parameter_names(ident.chain)  # inertial; the friction is kept apart
    friction = None
    if consistent.friction is not None:
        friction = {"viscous": dict(consistent.friction.viscous),
                    "coulomb": dict(consistent.friction.coulomb)}
    return {"format": FORMAT, "version": VERSION,
            "robot": {"params": _jsonable(asdict(params)), "cut": cut},
            "identification": _jsonable(ident.to_dict()),
            "consistent": {"standard_names": names,
                           "theta": [float(v) for v in consistent.theta[:len(names)]],
                           "friction": friction,
                           "covariance": None if consistent.covariance is None else
                           _jsonable(consistent.covariance)}}


def write_model(path: str | Path, ident: noc.Identification,
                consistent: noc.ConsistentEstimate, params: Psp3Params, cut: str, *,
                overwrite: bool = False) -> Path:
    """Write a model file atomically (see :func:`psp3_pin._io.write_atomic`)."""
    text = json.dumps(model_dict(ident, consistent, params, cut), indent=1, allow_nan=False)

    def write(tmp: Path) -> None:
        tmp.write_text(text + "\n", encoding="utf-8")

    return write_atomic(path, write, overwrite=overwrite)


def _jsonable(value: object) -> object:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        return value.item()
    return value


def _fail(path: Path, what: str) -> ModelFileError:
    return ModelFileError(f"--model {short(path)}: {what}")


def _numbers(path: Path, value: object, n: int, what: str) -> np.ndarray:
    ok = isinstance(value, list) and len(value) == n and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
        for v in value)
    if not ok:
        raise _fail(path, f"{what} must be a list of {n} finite numbers")
    return np.array(value, dtype=float)


#: The largest model file accepted [bytes] (one is a few kB).
MAX_MODEL_BYTES = 10_000_000


def _load_json(path: Path) -> object:
    """The JSON value of a model file.

    Raises:
        ModelFileError: larger than ``MAX_MODEL_BYTES``, unreadable, not UTF-8, not JSON, or
            nested too deeply for the parser (a hostile file: one line, not a traceback).
    """
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise _fail(path, f"cannot be read ({shown(str(exc), 200)})") from None
    if size > MAX_MODEL_BYTES:
        raise _fail(path, f"too large: {size} bytes; a model file is a few kB (at most "
                    f"{MAX_MODEL_BYTES} bytes are accepted)")
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise _fail(path, f"not a JSON file ({shown(str(exc), 200)})") from None
    except RecursionError:
        raise _fail(path, "not a model file: its JSON is nested too deeply (a model file is "
                    "nested 4 levels)") from None
    except MemoryError:
        raise _fail(path, "not a model file: its JSON does not fit in memory") from None


def model_cut(path: str | Path) -> str | None:
    """The cut a model file was identified on, or None if the file does not say.

    None for an unreadable file, one that is not JSON or has no such field: :func:`read_model`
    then reports what is wrong.
    """
    try:
        data = _load_json(Path(path))
        cut = data["robot"]["cut"]  # type: ignore[index]
    except (ModelFileError, KeyError, TypeError):
        return None
    return cut if isinstance(cut, str) and cut in CUTS else None


def read_model(path: str | Path, params: Psp3Params, cut: str,
               chain: noc.ClosedChain) -> IdentifiedModel:
    """Read and check a model file against the robot and the cut it is used with.

    Args:
        path: the file.
        params: the robot of the command (``--param``): its geometry must match the file's.
        cut: the cut of the command: it must be the file's.
        chain: the nominal chain of that cut (its standard parameter names must match).

    Raises:
        ModelFileError: the file is missing, not JSON, not a model file, malformed (names the
            field), of another robot (names the field that differs) or of another cut, larger
            than ``MAX_MODEL_BYTES`` or nested too deeply.
    """
    path = Path(path)
    if not path.is_file():
        raise _fail(path, "no such file" if not path.exists() else "not a regular file")
    data = _load_json(path)
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise _fail(path, f'not a model file of psp3 identify (no "format": "{FORMAT}")')
    if data.get("version") != VERSION:
        raise _fail(path, f"version {shown(data.get('version'))}; this psp3 reads version "
                    f"{VERSION}")
    try:
        robot, ident, cons = data["robot"], data["identification"], data["consistent"]
        file_params, file_cut = robot["params"], robot["cut"]
        names, std_names = ident["names"], cons["standard_names"]
    except (KeyError, TypeError) as exc:
        raise _fail(path, f"malformed: missing field {exc}") from None
    if file_cut != cut:
        raise _fail(path, f"identified on the {file_cut} cut; give --cut {file_cut} (the "
                    "standard parameters belong to that cut's bodies)")
    if not isinstance(file_params, dict):
        raise _fail(path, "malformed: robot.params must be an object")
    mine = asdict(params)
    for key in GEOMETRY:
        theirs = file_params.get(key)
        if theirs is None or not np.allclose(np.array(theirs, dtype=float),
                                             np.array(mine[key], dtype=float), rtol=0,
                                             atol=1e-12):
            raise _fail(path, f"a model of another robot: {key} is {theirs} in the file, "
                        f"{list(mine[key])} here (give the same --param)")
    expected = noc.parameter_names(chain)
    if not (isinstance(std_names, list) and std_names == expected):
        raise _fail(path, f"its standard parameters are not those of the {cut} cut of this "
                    "robot")
    if not (isinstance(names, list) and all(isinstance(n, str) for n in names)):
        raise _fail(path, "malformed: identification.names must be a list of strings")
    b = len(names)
    estimate = _numbers(path, ident.get("estimate"), b, "identification.estimate")
    std = _numbers(path, ident.get("std"), b, "identification.std")
    theta = _numbers(path, cons.get("theta"), len(expected), "consistent.theta")
    friction = None
    fr = cons.get("friction")
    if fr is not None:
        try:
            friction = noc.Friction(viscous={str(k): float(v) for k, v in fr["viscous"].items()},
                                    coulomb={str(k): float(v) for k, v in fr["coulomb"].items()})
            friction.coefficients(chain)
        except (KeyError, TypeError, AttributeError, ValueError, noc.NocError) as exc:
            raise _fail(path, f"malformed: consistent.friction ({exc})") from None
    identification, covariance, notes = _uncertainty(path, ident, cons, chain, friction)
    return IdentifiedModel(path, params, cut, list(names), estimate, std, list(std_names),
                           theta, friction, data, identification, covariance, notes)


def _uncertainty(path: Path, ident: dict, cons: dict, chain: noc.ClosedChain,
                 friction: noc.Friction | None):
    """The identification, the consistent covariance and the notes of what a file lacks."""
    try:
        identification = noc.Identification.from_dict(ident, chain)
    except noc.NocError as exc:
        raise _fail(path, f"malformed: identification ({exc})") from None
    b = identification.base.rank
    covariance = None
    if cons.get("covariance") is not None:
        rows = cons["covariance"]
        if not (isinstance(rows, list) and len(rows) == b):
            raise _fail(path, f"consistent.covariance must be a {b} x {b} matrix")
        covariance = np.array([_numbers(path, r, b, "a row of consistent.covariance")
                               for r in rows])
        if not np.allclose(covariance, covariance.T, rtol=1e-12, atol=0.0) or np.any(
                np.linalg.eigvalsh(0.5 * (covariance + covariance.T)) < -1e-9 * np.abs(
                    covariance).max()):
            raise _fail(path, "consistent.covariance must be symmetric positive semidefinite")
    notes = []
    if not identification.full_covariance:
        notes.append("it has no information matrix (written by an older psp3): the standard "
                     "deviations ignore the correlations of the base parameters")
    if identification.ranges is None:
        notes.append("it has no identified ranges (written by an older psp3): the "
                     "extrapolation check is skipped")
    if notes:
        notes[-1] += "; run psp3 identify again to have them"
    return identification, covariance, tuple(notes)
