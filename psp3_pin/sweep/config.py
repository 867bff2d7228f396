"""The configuration of a design sweep: a TOML file read and validated before any work.

A sweep file has three tables (SI units throughout, angles in radians, as in the API)::

    [sweep]
    trajectories = ["seed", "aggressive", "my_motion.csv"]   # names or CSV files
    samples = 201            # time samples of each named trajectory
    seed = 0                 # of the Latin-hypercube sample
    chunk_size = 128         # designs per task (benchmarks/sweep.py: < 5 % overhead)
    workers = 2              # of the local cluster (without a scheduler)
    csv = false              # also write results.csv
    coverage_resolution = 5  # workspace coverage on a 5 x 5 x 5 (z, theta, phi) grid; 0: off
    coverage_tilt = 0.5236   # tilt range of that grid [rad]

    [grid]                   # keys: Psp3Params field names
    rail_radii = [0.16, 0.18, 0.20]          # a list: full factorial; a scalar sets all three
    slider_mass = {min = 0.3, max = 0.7, n = 8}   # a range: Latin hypercube (seeded)

    [screw]                  # optional: motor torques
    lead = 0.005
    efficiency = 0.9

The list axes are crossed with each other and with the points of one Latin hypercube over the
range axes (which must share one ``n``; a range of a triple field sets all three entries).
Each value is checked against :class:`~psp3_pin.model.params.Psp3Params` with the other
parameters at their seed values; a value refused there is an error before any work. A
combination that is only invalid together (e.g. ``home_a`` outside some ``a_limits``) is a
design with status ``invalid parameters``.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from noc.errors import shown

from .._io import short
from ..actuators import BallScrew
from ..errors import InvalidParameter
from ..model import Psp3Params
from ..trajectories import NAMES
from ._toml import Table, is_number, read

__all__ = ["MAX_DESIGNS", "Axis", "SweepConfig", "load_sweep", "parse_sweep"]

#: The largest sweep accepted (designs times trajectories).
MAX_DESIGNS = 100_000_000

_TRIPLES = ("rail_radii", "rail_angles", "arm_angles", "gravity", "home_a")
_PAIRS = ("a_limits", "b_limits")
_SWEEP_KEYS = ("trajectories", "samples", "seed", "chunk_size", "workers", "csv",
               "coverage_resolution", "coverage_tilt")


@dataclass(frozen=True)
class Axis:
    """One key of ``[grid]``.

    Attributes:
        name: a :class:`Psp3Params` field name.
        values: the values of a list axis, each as ``Psp3Params`` takes it (a float, or a
            tuple); empty for a range axis.
        low, high: the bounds of a range axis (NaN for a list axis).
        n: points of a range axis (0 for a list axis).
    """

    name: str
    values: tuple = ()
    low: float = float("nan")
    high: float = float("nan")
    n: int = 0

    @property
    def is_range(self) -> bool:
        """Whether the axis is a Latin-hypercube range."""
        return self.n > 0


@dataclass(frozen=True)
class SweepConfig:
    """A validated sweep configuration (see the module docstring for the file).

    Attributes:
        axes: the grid, in the file's order.
        trajectories: names (:data:`psp3_pin.trajectories.NAMES`) or CSV paths (resolved
            against the config's folder).
        samples: time samples of each named trajectory.
        seed: seed of the Latin hypercube.
        chunk_size: designs per task.
        workers: processes of the local cluster.
        csv: also write ``results.csv``.
        coverage_resolution: points per axis of the coverage grid (0: no coverage).
        coverage_tilt: tilt range of the coverage grid [rad].
        screw: the ball screw for motor torques, or ``None``.
    """

    axes: tuple[Axis, ...]
    trajectories: tuple[str, ...] = ("seed",)
    samples: int = 201
    seed: int = 0
    chunk_size: int = 128
    workers: int = 2
    csv: bool = False
    coverage_resolution: int = 5
    coverage_tilt: float = 0.5235987755982988
    screw: BallScrew | None = None

    def canonical(self) -> str:
        """The configuration as canonical JSON, to tell whether a resumed run is the same.

        ``workers`` and ``csv`` do not change the results and are left out.
        """
        data = dataclasses.asdict(self)
        del data["workers"], data["csv"]
        data["screw"] = None if self.screw is None else [self.screw.lead, self.screw.efficiency]
        return json.dumps(data, sort_keys=True, default=str)


def _shape_value(where: Table, name: str, value: object) -> object:
    """One grid value as ``Psp3Params`` takes it, or a ConfigError saying what to give."""
    if name in _TRIPLES:
        if is_number(value):
            return (float(value),) * 3
        if isinstance(value, list) and len(value) == 3 and all(map(is_number, value)):
            return tuple(float(v) for v in value)
        raise where.error(f"[grid] {name}: {shown(value)} is not a number (all three) or 3 numbers")
    if name in _PAIRS:
        if isinstance(value, list) and len(value) == 2 and all(map(is_number, value)):
            return tuple(float(v) for v in value)
        raise where.error(f"[grid] {name}: {shown(value)} is not a [lower, upper] pair")
    if name == "platform_inertia":
        flat = np.asarray(value, dtype=object).ravel().tolist() if isinstance(value, list) \
            else None
        if flat is not None and len(flat) in (3, 9) and all(map(is_number, flat)):
            arr = np.diag(flat) if len(flat) == 3 else np.reshape(flat, (3, 3))
            return tuple(tuple(float(v) for v in row) for row in arr.tolist())
        raise where.error(f"[grid] platform_inertia: {shown(value)} is not 3 (diagonal) or 3x3 "
                          "numbers [kg m^2]")
    if is_number(value):
        return float(value)
    raise where.error(f"[grid] {name}: {shown(value)} is not a number")


def _check_value(where: Table, name: str, value: object, label: str) -> None:
    """Refuse a value that ``Psp3Params`` refuses with the seed's other parameters."""
    try:
        Psp3Params(**{name: value})
    except InvalidParameter as exc:
        if name in exc.name.split("/"):
            raise where.error(f"[grid] {name} {label}: {exc}") from None
        # refused because of another parameter: decided design by design (status)


def _axis(where: Table, name: str, value: object) -> Axis:
    fields = Psp3Params.field_names()
    if name not in fields:
        raise where.error(f"[grid] has unknown parameter {shown(name)}; valid names: "
                          + ", ".join(fields))
    if isinstance(value, dict):
        keys = sorted(value)
        if keys != ["max", "min", "n"]:
            raise where.error(f"[grid] {name}: a range is {{min, max, n}}; got keys {keys}")
        if name not in _TRIPLES and getattr(Psp3Params(), name).__class__ is not float:
            raise where.error(f"[grid] {name}: a range needs a scalar or triple parameter; "
                              "give a list of values")
        low, high, n = value["min"], value["max"], value["n"]
        if not (is_number(low) and is_number(high) and low < high):
            raise where.error(f"[grid] {name}: min {shown(low)} and max {shown(high)} must be "
                              "numbers with min < max")
        if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_DESIGNS:
            raise where.error(f"[grid] {name}: n = {shown(n)} must be an integer in "
                              f"[1, {MAX_DESIGNS:,}]")
        for bound, label in ((low, "min"), (high, "max")):
            _check_value(where, name, _shape_value(where, name, bound), f"{label} = {shown(bound)}")
        return Axis(name, low=float(low), high=float(high), n=n)
    items = value if isinstance(value, list) and not (
        name in _PAIRS and len(value) == 2 and all(map(is_number, value))) else [value]
    if name == "platform_inertia" and isinstance(value, list) and value \
            and all(map(is_number, value)):
        items = [value]
    if not items:
        raise where.error(f"[grid] {name} is an empty list; give at least one value")
    values = tuple(_shape_value(where, name, v) for v in items)
    for k, v in enumerate(values):
        _check_value(where, name, v, f"value {k + 1} ({shown(items[k])})")
    return Axis(name, values=values)


def _screw(where: str, data: object) -> BallScrew | None:
    if data is None:
        return None
    table = Table(where, "screw", data, ("lead", "efficiency"))
    try:
        return BallScrew(lead=table.number("lead", None, unit="m/rev"),
                         efficiency=table.number("efficiency", 0.9))
    except InvalidParameter as exc:
        raise table.error(f"[screw] {exc}") from None


def _trajectories(table: Table, base: Path) -> tuple[str, ...]:
    out = []
    for name in table.strings("trajectories", ("seed",)):
        if name in NAMES:
            out.append(name)
            continue
        path = Path(name) if Path(name).is_absolute() else base / name
        if not path.is_file():
            raise table.error(f"[sweep] trajectory {shown(name)} is neither " + ", ".join(NAMES)
                              + f" nor a CSV file ({short(path)} does not exist)")
        out.append(str(path))
    return tuple(out)


def parse_sweep(data: dict, where: str = "config", base: Path | None = None) -> SweepConfig:
    """A :class:`SweepConfig` from parsed TOML.

    Args:
        data: the parsed file.
        where: the file's name, for messages.
        base: the folder that relative CSV paths are relative to (default: the current one).

    Raises:
        ConfigError: anything invalid, as one line naming the table, key and value.
    """
    top = Table(where, "top level", data, ("sweep", "grid", "screw"))
    if not isinstance(data.get("grid"), dict) or not data["grid"]:
        raise top.error("the [grid] table is missing or empty; give at least one parameter, "
                        "e.g. slider_mass = [0.4, 0.5]")
    grid = Table(where, "grid", data["grid"], list(data["grid"]))  # names: _axis
    axes = tuple(_axis(grid, k, v) for k, v in data["grid"].items())
    ranges = {a.n for a in axes if a.is_range}
    if len(ranges) > 1:
        raise grid.error("[grid] the ranges {min, max, n} form one Latin hypercube and must "
                         f"share one n; got n = {sorted(ranges)}")
    s = Table(where, "sweep", data.get("sweep"), _SWEEP_KEYS)
    config = SweepConfig(
        axes=axes, trajectories=_trajectories(s, base or Path.cwd()),
        samples=s.integer("samples", 201, 5, 1_000_000), seed=s.integer("seed", 0, 0, 2**32 - 1),
        chunk_size=s.integer("chunk_size", 128, 1, 1_000_000),
        workers=s.integer("workers", 2, 1, 1024), csv=s.boolean("csv", False),
        coverage_resolution=s.integer("coverage_resolution", 5, 0, 100),
        coverage_tilt=s.number("coverage_tilt", 0.5235987755982988, 0.0, 1.5),
        screw=_screw(where, data.get("screw")))
    count = designs_count(config) * len(config.trajectories)
    if count > MAX_DESIGNS:
        raise grid.error(f"the grid has {count:,} rows; at most {MAX_DESIGNS:,} are accepted")
    return config


def designs_count(config: SweepConfig) -> int:
    """The number of designs: the product of the list sizes times the hypercube's n."""
    n = 1
    for axis in config.axes:
        n *= axis.n if axis.is_range else len(axis.values)
    return n


def load_sweep(path: str | Path) -> SweepConfig:
    """Read and validate a sweep file (relative CSV paths are relative to its folder).

    Raises:
        ConfigError: the file is missing, not TOML, or invalid.
    """
    data, _ = read(path)
    return parse_sweep(data, short(path), Path(path).resolve().parent)
