"""A design sweep: every design of a grid on every trajectory, in chunks on a Dask cluster.

:func:`run` is ``psp3 sweep`` from Python. The table has one row per design and trajectory:
``design`` (its index), ``trajectory`` (its name, or the CSV file's name), the grid's
parameters (a triple ``rail_radii`` as ``rail_radii_1..3``), the metrics of
:mod:`psp3_pin.sweep.metrics` and ``status``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..trajectories import Trajectory, from_csv
from .config import SweepConfig, load_sweep
from .designs import Designs, column_names, flat
from .engine import chunks, run_job
from .metrics import METRICS, MetricOptions, design_rows

__all__ = ["SweepTask", "evaluate_chunk", "run", "sweep_task"]


@dataclass(frozen=True)
class SweepTask:
    """What every chunk of a sweep needs: plain data only (no robot or Pinocchio object).

    Attributes:
        designs: the designs (computed from their indices).
        sources: the trajectories: names, or sampled trajectories read from CSV.
        labels: the name of each trajectory in the table.
        options: how the metrics are computed.
    """

    designs: Designs
    sources: tuple[str | Trajectory, ...]
    labels: tuple[str, ...]
    options: MetricOptions

    @property
    def columns(self) -> list[str]:
        """The columns of the table, in order."""
        return ["design", "trajectory", *column_names(self.designs.axes), *METRICS, "status"]


def sweep_task(config: SweepConfig) -> SweepTask:
    """The task of a configuration (the CSV trajectories read here, on the client).

    Raises:
        InvalidParameter: a CSV trajectory cannot be read.
    """
    sources, labels = [], []
    for name in config.trajectories:
        if name.lower().endswith(".csv") or Path(name).is_file():
            sources.append(from_csv(name))
            labels.append(Path(name).name)
        else:
            sources.append(name)
            labels.append(name)
    options = MetricOptions(samples=config.samples, screw=config.screw,
                            coverage_resolution=config.coverage_resolution,
                            coverage_tilt=config.coverage_tilt)
    return SweepTask(Designs.from_config(config), tuple(sources), tuple(labels), options)


def evaluate_chunk(task: SweepTask, start: int, stop: int):
    """The rows of designs ``start .. stop - 1`` (run on a worker): a ``pandas.DataFrame``."""
    import pandas as pd

    records, cache = [], {}
    for k in range(start, stop):
        changes = task.designs.changes(k)
        params = {}
        for name, value in changes.items():
            params.update(flat(name, value))
        rows = design_rows(changes, task.sources, task.options, cache)
        for label, row in zip(task.labels, rows, strict=True):
            records.append({"design": k, "trajectory": label, **params, **row})
    return pd.DataFrame.from_records(records, columns=task.columns)


def run(config: SweepConfig | str | Path, client=None, *, output: str | Path | None = None,
        resume: bool = False, force: bool = False, scheduler: str | None = None,
        workers: int | None = None, progress: Callable[[int], None] | None = None,
        echo: Callable[[str], None] | None = None):
    """Run a design sweep; returns its table (a ``pandas.DataFrame``).

    Args:
        config: a :class:`SweepConfig` or the path of a TOML file.
        client: a ``distributed.Client`` to use (left open); default: one is made, on
            ``scheduler`` or on a local cluster of ``workers`` processes, and closed after.
        output: a folder for the parts and ``results.parquet`` (``None``: in memory only).
        resume: compute only the chunks missing from ``output`` (same configuration).
        force: replace an earlier run in ``output``.
        scheduler: ``tcp://HOST:PORT`` of an existing scheduler.
        workers: processes of the local cluster (default: the configuration's).
        progress: called with the number of chunks done: 1 after each chunk computed, and
            once with the count of those already on disk (e.g. ``tqdm(total=...).update``).
        echo: receives the dashboard line (``None``: silent).

    Returns:
        one row per design and trajectory; ``.attrs["computed_chunks"]`` lists the chunks
        computed by this call.

    Raises:
        ConfigError: an invalid configuration; UsageError: an output folder that exists
            without ``resume`` or ``force``; SchedulerUnreachable: before any work.
    """
    if not isinstance(config, SweepConfig):
        config = load_sweep(config)
    task = sweep_task(config)
    return run_job(evaluate_chunk, task, chunks(task.designs.count, config.chunk_size),
                   config.canonical(), csv=config.csv, workers=workers or config.workers,
                   client=client, output=output, resume=resume, force=force,
                   scheduler=scheduler, progress=progress, echo=echo, extra=("pareto.png",))
