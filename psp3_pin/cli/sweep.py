"""``psp3 sweep``: a design sweep on a Dask cluster (a local one by default).

Reads the grid of designs from a TOML file (:mod:`psp3_pin.sweep.config`), evaluates every
design on every trajectory (:mod:`psp3_pin.sweep.metrics`) in chunks, writes the chunks to
``DIR/parts/`` as they complete, then ``DIR/results.parquet`` (and ``results.csv`` with
``--csv``) and ``DIR/pareto.png``, and prints the best designs. The options and the run are
shared with ``psp3 campaign`` (:func:`add_options`, :func:`launch`).
"""

from __future__ import annotations

import argparse
import dataclasses
from collections.abc import Callable

from .._io import short
from ._common import CheckFailed, Progress, integer, number

__all__ = ["add_options", "launch", "register", "run"]

DESCRIPTION = """\
Evaluate every design of a grid (full factorial and Latin hypercube over Psp3Params
fields) on every trajectory, in chunks on a Dask cluster; stream the chunks to
DIR/parts/, write DIR/results.parquet and DIR/pareto.png, print the best designs.
A design that fails is a row with its reason as status.
"""

EXAMPLES = """\
examples:
  psp3 sweep --config examples/sweep.toml --output sweep-out
  psp3 sweep --config examples/sweep.toml --output sweep-out --resume     (after a kill)
  psp3 sweep --config big.toml --output big --scheduler tcp://10.0.0.5:8786
"""


def add_options(p: argparse.ArgumentParser, what: str, example: str) -> None:
    """The options of ``psp3 sweep`` and ``psp3 campaign``."""
    p.add_argument("--config", "-c", required=True, metavar="FILE.toml",
                   help=f"the {what} (TOML; see {example})")
    p.add_argument("--output", "-o", required=True, metavar="DIR",
                   help="folder for parts/, results.parquet and the figure")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="an existing Dask scheduler (default: a local cluster on 127.0.0.1)")
    p.add_argument("--workers", type=integer(1, 1024),
                   help="processes of the local cluster, in [1, 1024] (default: the config's)")
    p.add_argument("--timeout", type=number(0.0, 600.0, low_open=True, unit="s"), default=5.0,
                   help="seconds to wait for --scheduler, in (0, 600] (default 5)")
    p.add_argument("--csv", action="store_true", help="also write results.csv")
    again = p.add_mutually_exclusive_group()
    again.add_argument("--resume", action="store_true",
                       help="finish the run in DIR: compute only its missing chunks (same "
                            "config)")
    again.add_argument("--force", action="store_true",
                       help="replace the run in DIR (only the files a run writes)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def launch(args: argparse.Namespace, config, entry: Callable, chunks: int, label: str,
           figure: Callable, figure_name: str, summary: Callable[[object], str]) -> None:
    """Check the folder, connect, run ``entry``, print the summary and write the figure.

    Each error (the folder, then the scheduler) is one line before any work. A run in which
    every row failed writes its results, then raises ``CheckFailed`` (exit status 1).
    """
    from ..sweep.engine import OutputDir, connect
    from ..sweep.report import all_failed
    from ..viz.plots import save

    if args.csv:
        config = dataclasses.replace(config, csv=True)
    OutputDir(args.output, config.canonical(), resume=args.resume, force=args.force)
    bar = Progress(chunks, label, not args.quiet, unit="chunk")
    try:
        with connect(args.scheduler, args.workers or config.workers, timeout=args.timeout,
                     echo=print, scratch=args.output) as client:
            table = entry(config, client, output=args.output, resume=args.resume,
                          force=args.force, progress=bar)
    finally:
        bar.close()
    done = len(table.attrs.get("computed_chunks", []))
    print(f"{done} of {chunks} chunks computed now"
          + ("" if done == chunks else f", {chunks - done} were on disk"))
    print(summary(table))
    written = list(table.attrs.get("written", []))
    path = f"{args.output}/{figure_name}"
    save(figure(table), path, overwrite=True)
    written.append(path)
    print("wrote " + ", ".join(short(p) for p in written))
    failed = all_failed(table, "runs" if label == "campaign" else "rows")
    if failed is not None:  # the results are written: they say why
        raise CheckFailed(failed)


def register(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the command to the ``psp3`` parser's subcommands; returns its parser."""
    sw = sub.add_parser("sweep", help="design sweep on a Dask cluster: forces, power, motor "
                        "torque, conditioning, parasitic motion, workspace coverage",
                        formatter_class=argparse.RawDescriptionHelpFormatter, epilog=EXAMPLES,
                        description=DESCRIPTION)
    add_options(sw, "sweep", "examples/sweep.toml")
    sw.set_defaults(func=run)
    return sw


def run(args: argparse.Namespace) -> None:
    """Run the sweep of ``--config`` into ``--output``."""
    from ..sweep import report
    from ..sweep.config import load_sweep
    from ..sweep.designs import count
    from ..sweep.engine import chunks
    from ..sweep.runner import run as sweep_run

    config = load_sweep(args.config)
    n = len(chunks(count(config), config.chunk_size))
    launch(args, config, sweep_run, n, "sweep",
           lambda table: report.pareto_figure(report.by_design(table)), "pareto.png",
           report.summary)
