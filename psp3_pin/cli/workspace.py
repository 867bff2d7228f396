"""``psp3 workspace``: reachability, joint-limit margins and conditioning over a grid."""

from __future__ import annotations

import argparse
import math

import numpy as np

from .._io import short, write_csv
from ..errors import UsageError
from ._common import Progress, integer, number, outputs, overwrite_options, param_option
from ._common import params as cli_params

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the command to the ``psp3`` parser's subcommands; returns its parser."""
    ws = sub.add_parser("workspace", help="where the robot may be driven: reachability, "
                        "limit margins, conditioning",
                        description="Sample the workspace over (z, theta, phi) or over the "
                        "actuator positions: which samples the robot reaches within its joint "
                        "limits, how far each is from the nearest limit (a fraction of that "
                        "limit's half-range, negative beyond it) and the condition number of "
                        "the velocity map. Samples where the robot cannot even be assembled "
                        "have margin -inf and condition inf in the CSV.")
    ws.add_argument("--space", choices=("task", "actuator"), default="task",
                    help="grid over (z, theta, phi) or over (a1, a2, a3) (default task)")
    ws.add_argument("--resolution", type=integer(2, 101), default=21,
                    help="samples per axis, in [2, 101] (default 21)")
    ws.add_argument("--tilt-max", type=number(0.0, 90.0, low_open=True, high_open=True,
                                              unit="deg"), default=40.0,
                    help="task grid: tilts in [-tilt_max, tilt_max] [deg] (default 40)")
    ws.add_argument("--plot", help="PNG of the map (task space)")
    ws.add_argument("--output", "-o", help="CSV with one row per sample")
    param_option(ws)
    overwrite_options(ws)
    ws.set_defaults(func=run)
    return ws


def run(args: argparse.Namespace) -> None:
    """Sample the workspace: reachability, joint-limit margins, conditioning."""
    from ..viz import plots
    from ..viz.workspace import workspace_figure
    from ..workspace import actuator_space_map, task_space_map

    params = cli_params(args.param)
    paths = outputs({}, {"--output": args.output, "--plot": args.plot}, args.force,
                    images=("--plot",))
    csv_path, png_path = paths["--output"], paths["--plot"]
    if png_path is not None and args.space != "task":
        raise UsageError("--plot draws task-space maps: use --space task")
    n = args.resolution**3
    progress = Progress(n + (n if csv_path else 0), "workspace", not args.quiet)
    try:
        if args.space == "task":
            ws = task_space_map(params, resolution=args.resolution,
                                tilt_max=math.radians(args.tilt_max), progress=progress)
        else:
            ws = actuator_space_map(params, resolution=args.resolution, progress=progress)
        written = []
        if csv_path is not None:
            mesh = np.meshgrid(*ws.axes, indexing="ij")
            cols = {name: m.reshape(-1) for name, m in zip(ws.names, mesh, strict=True)}
            cols["reachable"] = ws.reachable.reshape(-1).astype(float)
            cols["margin"] = ws.margin.reshape(-1)
            cols["condition"] = ws.condition.reshape(-1)
            write_csv(csv_path, cols, overwrite=args.force, progress=progress)
            written.append(csv_path)
        if png_path is not None:
            plots.save(workspace_figure(ws), png_path, overwrite=args.force)
            written.append(png_path)
    finally:
        progress.close()
    print(ws.summary())
    if written:
        print("wrote " + ", ".join(short(p) for p in written))
