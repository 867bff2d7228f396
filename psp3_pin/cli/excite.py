"""``psp3 excite``: an optimised exciting trajectory for identification, as a CSV trajectory."""

from __future__ import annotations

import argparse
import math

import numpy as np

from .._io import short, write_csv
from ..model import CUTS
from ._common import (
    CheckFailed,
    Progress,
    check_memory,
    integer,
    number,
    outputs,
    overwrite_options,
    param_option,
)
from ._common import params as cli_params

__all__ = ["register", "run"]

#: The most rows of the CSV.
MAX_ROWS = 10_000_000


def register(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the command to the ``psp3`` parser's subcommands; returns its parser."""
    ex = sub.add_parser("excite", help="an exciting trajectory for parameter identification",
                        description="Optimise a periodic exciting trajectory: per actuated "
                        "joint a Fourier series of --harmonics harmonics of --period around "
                        "the home pose, whose base regressor (column-scaled, stacked over "
                        "--samples times of one period) has the least condition number "
                        "(SLSQP), within the joint and speed limits and the workspace "
                        "(assemblable, passive joints and tilts within their limits) on a "
                        "check grid, re-checked on a grid ten times finer. Writes t, a1..3, "
                        "da1..3, dda1..3 (exact derivatives), a CSV trajectory of psp3 "
                        "inverse-dynamics. A motion that breaks a limit, or an optimiser that "
                        "did not converge, is exit status 1.")
    ex.add_argument("--output", "-o", required=True, help="CSV file to write")
    ex.add_argument("--period", type=number(0.1, 100.0, unit="s"), default=2.0,
                    help="fundamental period in [0.1, 100] s (default 2)")
    ex.add_argument("--harmonics", type=integer(1, 10), default=3,
                    help="harmonics per joint in [1, 10] (default 3)")
    ex.add_argument("--samples", type=integer(11, 2001), default=41,
                    help="times of one period at which the regressor is stacked, in [11, "
                    "2001] (default 41)")
    ex.add_argument("--seed", type=integer(0, 2**32 - 1), default=0,
                    help="seed of the random start (default 0); the result is deterministic")
    ex.add_argument("--friction", action="store_true",
                    help="include the viscous and Coulomb friction columns of the actuators")
    ex.add_argument("--cut", choices=CUTS, default="floating",
                    help="the chain whose base parameters are excited (default floating: "
                    "sliders, collars and platform only)")
    ex.add_argument("--maxiter", type=integer(1, 10000), default=200,
                    help="SLSQP iterations in [1, 10000] (default 200)")
    ex.add_argument("--periods", type=integer(1, 1000), default=1,
                    help="whole periods written to the CSV, in [1, 1000] (default 1)")
    ex.add_argument("--rate", type=number(1.0, 1e6, unit="Hz"), default=1000.0,
                    help="sampling rate of the CSV in [1, 1e6] Hz (default 1000)")
    param_option(ex)
    overwrite_options(ex, "an existing output file")
    ex.set_defaults(func=run)
    return ex


def _ranges(result) -> str:
    from .. import kinematics as kin

    tr = result.motion.evaluate(np.linspace(0.0, result.motion.period, 2001))
    pose = kin.direct_kinematics(result.params, tr.a, check_limits=False)
    p = result.params
    return (f"a in [{tr.a.min():.4f}, {tr.a.max():.4f}] m (limits {p.a_limits[0]:g}, "
            f"{p.a_limits[1]:g}), peak |da| {np.abs(tr.da).max():.4g} m/s (limit "
            f"{p.actuator_velocity:g}), peak |dda| {np.abs(tr.dda).max():.4g} m/s^2\n"
            f"peak |theta|, |phi|, |lambda| "
            + ", ".join(f"{math.degrees(v):.3g}" for v in np.abs(pose.angles).max(axis=0))
            + f" deg (limit {math.degrees(p.angle_limit):g}), b in [{pose.b.min():.4f}, "
            f"{pose.b.max():.4f}] m (limits {p.b_limits[0]:g}, {p.b_limits[1]:g})")


def run(args: argparse.Namespace) -> None:
    """Optimise the excitation, print it against the plain sinusoid, write the CSV."""
    from ..identification import optimise_excitation

    params = cli_params(args.param)
    paths = outputs({}, {"--output": args.output}, args.force,
                    suffixes={"--output": (".csv",)})
    rows = int(round(args.periods * args.period * args.rate)) + 1
    if rows > MAX_ROWS:
        from ..errors import UsageError

        raise UsageError(f"--periods {args.periods} at --rate {args.rate:g} Hz is {rows:,} "
                         f"rows; at most {MAX_ROWS:,}")
    check_memory(rows, 200, "rows")
    progress = Progress(args.maxiter, "excite", not args.quiet, unit="iteration")
    try:
        result = optimise_excitation(params, harmonics=args.harmonics, period=args.period,
                                     samples=args.samples, friction=args.friction,
                                     seed=args.seed, cut=args.cut, maxiter=args.maxiter,
                                     progress=progress)
    finally:
        progress.close()
    print(result.summary())
    print(_ranges(result))
    violation = result.violation()
    t = np.linspace(0.0, args.periods * args.period, rows)
    tr = result.motion.evaluate(t)
    write_csv(paths["--output"], tr.as_columns(), overwrite=args.force)
    print(f"wrote {short(paths['--output'])} ({rows:,} samples over {args.periods} "
          f"period{'s' if args.periods > 1 else ''}, {args.rate:g} Hz)")
    broken = {k: v for k, v in violation.items() if v > 0.0}
    if broken:
        raise CheckFailed("the exciting motion breaks a limit on the fine grid: " + ", ".join(
            f"{k} by {v:.3g}" for k, v in broken.items()))
    if not result.success:
        raise CheckFailed(f"the optimiser did not converge ({result.message}); try more "
                          "--maxiter or another --seed")
