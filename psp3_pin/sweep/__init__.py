"""Design sweeps and Monte Carlo campaigns of the 3-PSP on ``dask.distributed``.

- :func:`run`: every design of a grid (:mod:`.config`, :mod:`.designs`) on every trajectory,
  one row each (:mod:`.metrics`), returned as a ``pandas.DataFrame``;
- :func:`campaign`: computed-torque simulations of uncertain robots (:mod:`.campaign`,
  :mod:`.campaign_config`);
- :mod:`.engine`: the cluster (local on 127.0.0.1, or a scheduler), chunks as tasks, parts
  streamed to disk, resume;
- :mod:`.report`: the Pareto front and figure, summaries, histograms.

Needs the ``sweep`` extra: ``pip install "psp3-noc[sweep]"`` (dask.distributed, pandas,
pyarrow, bokeh for the dashboard).
"""

from __future__ import annotations

from ._toml import ConfigError
from .campaign import campaign
from .campaign_config import CampaignConfig, load_campaign
from .config import SweepConfig, load_sweep
from .engine import SchedulerUnreachable, connect
from .metrics import METRICS, MetricOptions
from .runner import run

__all__ = ["METRICS", "CampaignConfig", "ConfigError", "MetricOptions", "SchedulerUnreachable",
           "SweepConfig", "campaign", "connect", "load_campaign", "load_sweep", "run"]
