"""Identified models of any chain as JSON files (private).

``noc identify --output`` writes them, ``noc inverse-dynamics --model`` reads them.

A file holds ``format`` (:data:`FORMAT`), ``version``, ``robot`` (the actuated joints and the
standard parameter names it was identified on, the robot file's name), ``identification``
(:meth:`noc.Identification.to_dict`: the base parameters, estimate, information matrix and
identified ranges) and ``consistent`` (the consistent standard set ``theta``, its friction
and the covariance of its base values). Reading checks it against the chain it is used with:
the same actuated joints and standard parameters (else one line names what differs).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import noc

from ._common import UsageError
from .output import short, write_atomic

__all__ = ["FORMAT", "MAX_MODEL_BYTES", "VERSION", "Model", "read_model", "write_model"]

FORMAT = "noc-identified-model"
VERSION = 1
#: The largest model file read [bytes] (a model of 100 bodies with friction is about 2 MB).
MAX_MODEL_BYTES = 50_000_000


@dataclass(frozen=True, eq=False)
class Model:
    """An identified model read back.

    Attributes:
        identification: the :class:`noc.Identification` on the chain given.
        theta: the consistent standard set, (p,) (inertial parameters only).
        friction: its friction, or None.
        covariance: the covariance of its base values, (b, b).
    """

    identification: noc.Identification
    theta: np.ndarray
    friction: noc.Friction | None
    covariance: np.ndarray

    def chain(self, chain: noc.ClosedChain) -> noc.ClosedChain:
        """``chain`` with the identified inertias."""
        return noc.with_parameters(chain, self.theta)

    def std(self, chain: noc.ClosedChain, qa: np.ndarray, dqa: np.ndarray, ddqa: np.ndarray,
            q_guess: np.ndarray | None = None) -> np.ndarray:
        """The forces' standard deviations (N, na) from the covariance [N or N m]."""
        base = self.identification.base
        Y = base.regressor(noc.regressor(chain, qa, dqa, ddqa, friction=base.friction,
                                         q_guess=q_guess))
        w, V = np.linalg.eigh(0.5 * (self.covariance + self.covariance.T))
        return np.sqrt(np.sum((Y @ (V * np.sqrt(np.maximum(w, 0.0)))) ** 2, axis=-1))


def write_model(path: str | os.PathLike, ident: noc.Identification,
                consistent: noc.ConsistentEstimate, robot_file: str, *,
                overwrite: bool = False) -> Path:
    """Write a model file atomically (the umask's mode; replaced only with ``overwrite``)."""
    chain = ident.chain
    friction = None
    if consistent.friction is not None:
        friction = {"viscous": dict(consistent.friction.viscous),
                    "coulomb": dict(consistent.friction.coulomb)}
    names = noc.parameter_names(chain)
    data = {"format": FORMAT, "version": VERSION,
            "robot": {"file": os.path.basename(robot_file), "actuated": list(chain.actuated),
                      "standard_names": names},
            "identification": ident.to_dict(),
            "consistent": {"theta": [float(v) for v in consistent.theta[:len(names)]],
                           "friction": friction,
                           "covariance": np.asarray(consistent.covariance).tolist()}}
    text = json.dumps(data, indent=1, allow_nan=False)

    def write(tmp: Path) -> None:
        tmp.write_text(text + "\n", encoding="utf-8")

    return write_atomic(path, write, overwrite=overwrite)


def _fail(path: str, what: str) -> UsageError:
    return UsageError(f"--model {short(path)}: {what}")


def read_model(path: str, chain: noc.ClosedChain) -> Model:
    """Read and check a model file against the chain it is used with.

    Raises:
        UsageError: one line naming the file: missing, too large, not JSON, not a model of
            ``noc identify``, of another version, of other actuated joints or standard
            parameters, or a malformed field.
    """
    try:
        size = os.stat(path).st_size
        if size > MAX_MODEL_BYTES:
            raise _fail(path, f"{size} bytes; a model file has at most {MAX_MODEL_BYTES}")
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise _fail(path, f"cannot be read ({getattr(exc, 'strerror', None) or exc})") from None
    try:
        data = json.loads(text)
    except ValueError as exc:
        raise _fail(path, f"not a JSON file ({exc})") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise _fail(path, f'not a model file of noc identify (no "format": "{FORMAT}")')
    if data.get("version") != VERSION:
        raise _fail(path, f"version {data.get('version')!r}; this noc reads version {VERSION}")
    try:
        robot, ident, cons = data["robot"], data["identification"], data["consistent"]
        actuated, names = robot["actuated"], robot["standard_names"]
        theta, fr, cov = cons["theta"], cons["friction"], cons["covariance"]
    except (KeyError, TypeError) as exc:
        raise _fail(path, f"malformed: missing field {exc}") from None
    if actuated != list(chain.actuated):
        raise _fail(path, f"identified with the actuated joints {actuated}, not "
                    f"{list(chain.actuated)}; give the robot and --actuated it was identified "
                    "with")
    if names != noc.parameter_names(chain):
        raise _fail(path, "identified on another robot: its standard parameters are not this "
                    "robot's bodies'")
    try:
        identification = noc.Identification.from_dict(ident, chain)
        theta = np.array(theta, dtype=float)
        if theta.shape != (len(names),) or not np.all(np.isfinite(theta)):
            raise ValueError(f"consistent.theta must be {len(names)} finite numbers")
        b = identification.base.rank
        cov = np.array(cov, dtype=float)
        if cov.shape != (b, b) or not np.all(np.isfinite(cov)):
            raise ValueError(f"consistent.covariance must be a finite {b} x {b} matrix")
        friction = None
        if fr is not None:
            friction = noc.Friction(viscous={str(k): float(v) for k, v in fr["viscous"].items()},
                                    coulomb={str(k): float(v) for k, v in fr["coulomb"].items()})
            friction.coefficients(chain)
    except (noc.NocError, ValueError, TypeError, KeyError, AttributeError) as exc:
        raise _fail(path, f"malformed: {' '.join(str(exc).split())}") from None
    return Model(identification, theta, friction, cov)
