"""The configuration of a Monte Carlo campaign of computed-torque simulations (TOML).

SI units; a distribution is a number (fixed), ``{normal = [mean, std]}`` or
``{uniform = [min, max]}``, drawn per run with numpy's seeded generator::

    [campaign]
    runs = 100               # simulations
    seed = 1
    trajectory = "aggressive"   # a name or a CSV file (relative to this file)
    duration = 0.5           # simulated time [s], within the trajectory
    outputs = 101            # output samples of each run
    rtol = 1e-8              # integrator tolerances
    atol = 1e-10
    chunk_size = 4           # runs per task
    workers = 2              # local cluster (without a scheduler)
    csv = false

    [controller]             # computed torque on the nominal (seed) model
    kp = 400.0               # [1/s^2]
    kd = 40.0                # [1/s]

    [true]                   # the true robot
    payload_mass = {uniform = [0.0, 0.3]}    # a point mass [kg] ...
    payload_offset_x = {normal = [0.0, 0.01]}   # ... at this offset from P in {T} [m]
    payload_offset_y = 0.0
    payload_offset_z = 0.0
    slider_mass = {normal = [0.5, 0.02]}     # each slider [kg]
    viscous = {uniform = [0.0, 2.0]}         # friction of each actuated joint [N s/m]
    coulomb = {uniform = [0.0, 0.5]}         # [N]
    coulomb_velocity = 1e-4                  # c_c tanh(v / this) [m/s] (a number, > 0)

    [errors]
    initial = {normal = [0.0, 0.002]}        # start error of each actuated joint [m]
    force_noise = 0.1                        # RMS force disturbance on each leg [N]
    noise_bandwidth = 20.0                   # its highest frequency [Hz]
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from noc.errors import shown

from .._io import short
from ..trajectories import NAMES
from ._toml import Table, is_number, read

__all__ = ["TRUE_KEYS", "CampaignConfig", "Distribution", "load_campaign", "parse_campaign"]

#: The default velocity of the Coulomb friction's tanh [m/s] (``[true] coulomb_velocity``).
COULOMB_VELOCITY = 1e-4

#: The keys of ``[true]`` and their defaults (the nominal robot: no payload, no friction).
TRUE_KEYS = {"payload_mass": 0.0, "payload_offset_x": 0.0, "payload_offset_y": 0.0,
             "payload_offset_z": 0.0, "slider_mass": 0.5, "viscous": 0.0, "coulomb": 0.0}


@dataclass(frozen=True)
class Distribution:
    """A scalar distribution: ``fixed`` (a, a), ``normal`` (mean, std) or ``uniform`` (min, max)."""

    kind: str
    a: float
    b: float

    def draw(self, rng: np.random.Generator, size: int) -> np.ndarray:
        """``size`` values, shape (size,)."""
        if self.kind == "normal":
            return rng.normal(self.a, self.b, size)
        if self.kind == "uniform":
            return rng.uniform(self.a, self.b, size)
        return np.full(size, self.a)


@dataclass(frozen=True)
class CampaignConfig:
    """A validated campaign configuration (see the module docstring for the file).

    Attributes:
        runs, seed, trajectory, duration, outputs, rtol, atol, chunk_size, workers, csv: as
            ``[campaign]``.
        kp, kd: the controller's gains.
        true: ``[true]`` key -> distribution.
        initial: the start error of each actuated joint.
        force_noise, noise_bandwidth: the force disturbance [N], [Hz].
        coulomb_velocity: the true robot's Coulomb friction is c_c tanh(v / coulomb_velocity)
            [m/s] (:class:`noc.Friction`; an integrator cannot step through the exact sign).
    """

    runs: int = 4
    seed: int = 1
    trajectory: str = "aggressive"
    duration: float = 0.2
    outputs: int = 51
    rtol: float = 1e-8
    atol: float = 1e-10
    chunk_size: int = 4
    workers: int = 2
    csv: bool = False
    kp: float = 400.0
    kd: float = 40.0
    true: tuple[tuple[str, Distribution], ...] = ()
    initial: Distribution = Distribution("fixed", 0.0, 0.0)
    force_noise: float = 0.0
    noise_bandwidth: float = 20.0
    coulomb_velocity: float = 1e-4

    def canonical(self) -> str:
        """The configuration as canonical JSON (for ``--resume``).

        ``workers`` and ``csv`` do not change the results and are left out.
        """
        data = dataclasses.asdict(self)
        del data["workers"], data["csv"]
        return json.dumps(data, sort_keys=True, default=str)

    def distribution(self, key: str) -> Distribution:
        """The distribution of a ``[true]`` key (its default when not given)."""
        return dict(self.true).get(key, Distribution("fixed", TRUE_KEYS[key], TRUE_KEYS[key]))


def _distribution(table: Table, key: str, default: float) -> Distribution:
    value = table.data.get(key, default)
    if is_number(value):
        return Distribution("fixed", float(value), float(value))
    if isinstance(value, dict) and len(value) == 1:
        (kind, pair), = value.items()
        if kind in ("normal", "uniform") and isinstance(pair, list) and len(pair) == 2 \
                and all(map(is_number, pair)):
            a, b = map(float, pair)
            if kind == "normal" and b < 0.0:
                raise table.error(f"[{table.name}] {key}: the std {b:g} must be >= 0")
            if kind == "uniform" and not a <= b:
                raise table.error(f"[{table.name}] {key}: uniform needs min <= max")
            return Distribution(kind, a, b)
    raise table.error(f"[{table.name}] {key} = {shown(value)}: expected a number, "
                      "{normal = [mean, std]} or {uniform = [min, max]}")


def parse_campaign(data: dict, where: str = "config", base: Path | None = None
                   ) -> CampaignConfig:
    """A :class:`CampaignConfig` from parsed TOML.

    Raises:
        ConfigError: anything invalid, as one line naming the table, key and value.
    """
    Table(where, "top level", data, ("campaign", "controller", "true", "errors"))
    c = Table(where, "campaign", data.get("campaign"),
              ("runs", "seed", "trajectory", "duration", "outputs", "rtol", "atol",
               "chunk_size", "workers", "csv"))
    name = c.data.get("trajectory", "aggressive")
    if not isinstance(name, str) or not name.strip():
        raise c.error(f"[campaign] trajectory = {shown(name)}: expected a name or a CSV file")
    if name not in NAMES:
        path = Path(name) if Path(name).is_absolute() else (base or Path.cwd()) / name
        if not path.is_file():
            raise c.error(f"[campaign] trajectory {shown(name)} is neither " + ", ".join(NAMES)
                          + f" nor a CSV file ({short(path)} does not exist)")
        name = str(path)
    ctrl = Table(where, "controller", data.get("controller"), ("kp", "kd"))
    true = Table(where, "true", data.get("true"), (*TRUE_KEYS, "coulomb_velocity"))
    err = Table(where, "errors", data.get("errors"), ("initial", "force_noise",
                                                      "noise_bandwidth"))
    return CampaignConfig(
        runs=c.integer("runs", 4, 1, 10_000_000), seed=c.integer("seed", 1, 0, 2**32 - 1),
        trajectory=name, duration=c.number("duration", 0.2, 0.0, 3600.0, low_open=True,
                                           unit="s"),
        outputs=c.integer("outputs", 51, 3, 100_000),
        rtol=c.number("rtol", 1e-8, 1e-13, 1e-2), atol=c.number("atol", 1e-10, 1e-15, 1e-2),
        chunk_size=c.integer("chunk_size", 4, 1, 100_000),
        workers=c.integer("workers", 2, 1, 1024), csv=c.boolean("csv", False),
        kp=ctrl.number("kp", 400.0, 0.0, 1e8, unit="1/s^2"),
        kd=ctrl.number("kd", 40.0, 0.0, 1e5, unit="1/s"),
        true=tuple((k, _distribution(true, k, d)) for k, d in TRUE_KEYS.items()
                   if true.has(k)),
        coulomb_velocity=true.number("coulomb_velocity", COULOMB_VELOCITY, 0.0, 1.0,
                                     low_open=True, unit="m/s"),
        initial=_distribution(err, "initial", 0.0),
        force_noise=err.number("force_noise", 0.0, 0.0, 1e6, unit="N"),
        noise_bandwidth=err.number("noise_bandwidth", 20.0, 0.0, 1e4, low_open=True,
                                   unit="Hz"))


def load_campaign(path: str | Path) -> CampaignConfig:
    """Read and validate a campaign file.

    Raises:
        ConfigError: the file is missing, not TOML, or invalid.
    """
    data, _ = read(path)
    return parse_campaign(data, short(path), Path(path).resolve().parent)

