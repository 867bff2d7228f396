"""The designs of a sweep: a full-factorial grid crossed with a Latin-hypercube sample.

Design ``k`` (0 <= k < :func:`count`) is never stored as an object: it is computed from its
index, so that a chunk of designs is sent to a worker as a range ``[start, stop)`` with the
small :class:`Designs` table, whatever the size of the sweep. The Latin hypercube is
:class:`scipy.stats.qmc.LatinHypercube`, seeded, scaled to the ranges; index ``k`` takes
hypercube point ``k % n`` and list value ``(k // n)`` in row-major (C) order over the lists.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.stats import qmc

from .config import Axis, SweepConfig, designs_count

__all__ = ["Designs", "column_names", "count", "flat"]

_TRIPLES = ("rail_radii", "rail_angles", "arm_angles", "gravity", "home_a")


@dataclass(frozen=True)
class Designs:
    """The designs of a sweep, computed from their indices (picklable, no robot objects).

    Attributes:
        axes: the grid's axes.
        points: the Latin-hypercube sample scaled to the range axes, shape (n, number of
            range axes) (n = 1 and no columns without ranges).
    """

    axes: tuple[Axis, ...]
    points: np.ndarray

    @classmethod
    def from_config(cls, config: SweepConfig) -> Designs:
        """The designs of a configuration (the hypercube drawn with its seed)."""
        ranges = [a for a in config.axes if a.is_range]
        if not ranges:
            return cls(config.axes, np.zeros((1, 0)))
        unit = qmc.LatinHypercube(d=len(ranges), seed=config.seed).random(ranges[0].n)
        points = qmc.scale(unit, [a.low for a in ranges], [a.high for a in ranges])
        return cls(config.axes, np.asarray(points, dtype=float))

    @property
    def count(self) -> int:
        """The number of designs."""
        n = self.points.shape[0]
        for axis in self.axes:
            if not axis.is_range:
                n *= len(axis.values)
        return n

    def changes(self, k: int) -> dict[str, object]:
        """Design ``k`` as ``Psp3Params`` keyword arguments (the grid's keys only)."""
        if not 0 <= k < self.count:
            raise IndexError(f"design {k} is not in [0, {self.count})")
        n = self.points.shape[0]
        point, rest = k % n, k // n
        lists = [a for a in self.axes if not a.is_range]
        sizes = [len(a.values) for a in lists]
        index = np.unravel_index(rest, sizes) if sizes else ()
        picked = {a.name: a.values[int(i)] for a, i in zip(lists, index, strict=True)}
        column = 0
        out: dict[str, object] = {}
        for axis in self.axes:
            if axis.is_range:
                v = float(self.points[point, column])
                column += 1
                out[axis.name] = (v,) * 3 if axis.name in _TRIPLES else v
            else:
                out[axis.name] = picked[axis.name]
        return out


def count(config: SweepConfig) -> int:
    """The number of designs of a configuration."""
    return designs_count(config)


def flat(name: str, value: object) -> dict[str, float]:
    """A parameter as table columns: ``name`` for a number, ``name_1..`` for a tuple."""
    if isinstance(value, float):
        return {name: value}
    entries = np.ravel(np.asarray(value, dtype=float)).tolist()
    return {f"{name}_{i + 1}": v for i, v in enumerate(entries)}


def column_names(axes: tuple[Axis, ...]) -> list[str]:
    """The parameter columns of the result table, in order."""
    names: list[str] = []
    for axis in axes:
        sample = axis.values[0] if axis.values else (
            (axis.low,) * 3 if axis.name in _TRIPLES else axis.low)
        names.extend(flat(axis.name, sample))
    return names
