"""``psp3 campaign``: a Monte Carlo of computed-torque simulations on a Dask cluster.

Draws the true robots, start errors and force disturbances of a TOML file
(:mod:`psp3_pin.sweep.campaign_config`), simulates each run (:mod:`psp3_pin.sweep.campaign`)
in chunks, writes ``DIR/parts/``, ``DIR/results.parquet`` and ``DIR/histograms.png``, and
prints the median and worst outcomes. Options as ``psp3 sweep``.
"""

from __future__ import annotations

import argparse

from .sweep import add_command, launch

__all__ = ["register", "run"]

DESCRIPTION = """\
Simulate computed-torque control (nominal model) of robots drawn from distributions
of payload, slider mass and friction, with start errors and a force disturbance, in
chunks on a Dask cluster; write DIR/results.parquet and DIR/histograms.png.
"""

EXAMPLES = """\
examples:
  psp3 campaign --config examples/campaign.toml --output campaign-out
  psp3 campaign --config examples/campaign.toml --output campaign-out --resume
"""


def register(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the command to the ``psp3`` parser's subcommands; returns its parser."""
    return add_command(sub, "campaign", "Monte Carlo of computed-torque simulations on a Dask "
                       "cluster: tracking error, peak force, energy residual", DESCRIPTION,
                       EXAMPLES, "examples/campaign.toml", run)


def run(args: argparse.Namespace) -> None:
    """Run the campaign of ``--config`` into ``--output``."""
    from ..sweep import report
    from ..sweep.campaign import campaign
    from ..sweep.campaign_config import load_campaign
    from ..sweep.engine import chunks

    config = load_campaign(args.config)
    launch(args, config, campaign, len(chunks(config.runs, config.chunk_size)), "campaign",
           report.histograms, "histograms.png", report.campaign_summary)
