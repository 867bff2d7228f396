"""``psp3 inverse-dynamics``: actuator forces for a named or CSV trajectory, with checks."""

from __future__ import annotations

import argparse

from ..errors import UsageError
from ._common import outputs
from ._common import params as cli_params
from ._forces import add_dynamics_options, run_and_write, run_with_model, smoothing

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the command to the ``psp3`` parser's subcommands; returns its parser."""
    inv = sub.add_parser("inverse-dynamics", help="actuator forces for a trajectory",
                         description="Actuator forces [N] (and motor torques with --lead) for a "
                         "trajectory: 'seed', 'aggressive' or a CSV file with columns t, a1, "
                         "a2, a3 [s, m] (optionally da1..3, dda1..3; else derivatives come from "
                         "a spline fit).")
    inv.add_argument("--trajectory", "-t", required=True,
                     help="seed | aggressive | FILE.csv")
    inv.add_argument("--output", "-o", required=True, help="CSV file to write")
    inv.add_argument("--plot", help="PNG of forces and positions against time")
    inv.add_argument("--parasitic-plot", help="PNG of the parasitic motion x, y, lambda")
    inv.add_argument("--param", action="append", metavar="NAME=VALUE",
                     help="robot parameter override (repeatable), e.g. slider_mass=0.7")
    inv.add_argument("--smoothing", metavar="LAM|gcv",
                     help="CSV without derivative columns: fit a smoothing spline (lam >= 0, or "
                     "'gcv' to choose it by cross-validation) instead of interpolating the "
                     "positions; use it for measured, noisy positions")
    inv.add_argument("--model", metavar="MODEL.json",
                     help="compute the forces with an identified model (psp3 identify "
                     "--output), friction included, on the generic noc layer (the compiled "
                     "method falls back to rnea); --cut must be the model's")
    add_dynamics_options(inv)
    inv.set_defaults(func=run)
    return inv


def run(args: argparse.Namespace) -> None:
    """Inverse dynamics of a named or CSV trajectory."""
    params = cli_params(args.param)
    paths = outputs({"--trajectory": args.trajectory, "--model": args.model},
                    {"--output": args.output, "--plot": args.plot,
                     "--parasitic-plot": args.parasitic_plot}, args.force,
                    images=("--plot", "--parasitic-plot"))
    if args.smoothing is not None and args.trajectory in ("seed", "aggressive"):
        raise UsageError("--smoothing applies to a CSV trajectory (the named ones are exact)")
    def title_of(traj) -> str:
        return f"Inverse dynamics: {traj.name}, {args.cut} cut"
    run = run_and_write if args.model is None else run_with_model
    run(args, args.trajectory, params, smoothing(args.smoothing), *paths.values(),
        title_of=title_of)
