"""``psp3 optimise``: the least-force point-to-point motion against the quintic baseline."""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

from .._io import short, write_csv
from ..errors import UsageError
from ._common import (
    LENGTH,
    CheckFailed,
    Progress,
    integer,
    number,
    outputs,
    overwrite_options,
    param_option,
)
from ._common import params as cli_params

__all__ = ["register", "run"]

#: The violation (beyond the un-narrowed limits, at the optimiser's samples) that fails the run.
VIOLATION_TOL = 1e-9


def _pose(p: argparse.ArgumentParser, which: str) -> None:
    group = p.add_mutually_exclusive_group(required=True)
    group.add_argument(f"--{which}", nargs=3, type=LENGTH, metavar=("A1", "A2", "A3"),
                       help=f"{which} actuator heights [m]")
    group.add_argument(f"--{which}-task", nargs=3, metavar=("Z", "THETA", "PHI"),
                       type=number(-1e3, 1e3),
                       help=f"{which} task pose: z [m], theta and phi [deg] (inverse "
                            "kinematics)")


def register(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the command to the ``psp3`` parser's subcommands; returns its parser."""
    from ..optimisation import MAX_BASIS, MAX_SAMPLES, OBJECTIVES

    op = sub.add_parser("optimise", help="least-force point-to-point motion against the "
                        "quintic baseline",
                        description="Optimise a rest-to-rest motion between two poses in a "
                        "given time: each actuated height is the quintic plus smooth bumps "
                        "that keep the boundary conditions; SLSQP minimises the integral of "
                        "the squared actuator forces (energy) or the peak force (peak), with "
                        "exact gradients, within the joint, speed and force limits and the "
                        "workspace (enforced at the samples). Prints the result against the "
                        "quintic; a result that breaks a limit at a sample, or an optimiser "
                        "that did not converge, is exit status 1.")
    _pose(op, "start")
    _pose(op, "goal")
    op.add_argument("--duration", type=number(0.0, 60.0, low_open=True, unit="s"), default=0.5,
                    help="time of the motion, in (0, 60] [s] (default 0.5)")
    op.add_argument("--objective", choices=OBJECTIVES, default="energy",
                    help="integral of the squared forces, or the peak force (default energy)")
    op.add_argument("--basis", type=integer(1, MAX_BASIS), default=6,
                    help=f"bumps per joint, in [1, {MAX_BASIS}] (default 6)")
    op.add_argument("--samples", type=integer(5, MAX_SAMPLES), default=61,
                    help=f"time samples, odd, in [5, {MAX_SAMPLES}] (default 61)")
    op.add_argument("--force-limit", type=number(0.0, 1e6, low_open=True, unit="N"),
                    help="bound on |F_i|, in (0, 1e6] [N] (default: actuator_effort)")
    op.add_argument("--velocity-limit", type=number(0.0, 1e3, low_open=True, unit="m/s"),
                    help="bound on |da_i|, in (0, 1000] [m/s] (default: actuator_velocity)")
    op.add_argument("--maxiter", type=integer(1, 10000), default=200,
                    help="SLSQP iterations, in [1, 10000] (default 200)")
    op.add_argument("--output", "-o", help="CSV of the optimised trajectory: t, a1..3, "
                    "da1..3, dda1..3, tau1..3 at the samples")
    op.add_argument("--plot", help="figure: forces and motion against the quintic")
    param_option(op)
    overwrite_options(op)
    op.set_defaults(func=run)
    return op


def _actuators(params, args: argparse.Namespace, which: str) -> np.ndarray:
    from ..optimisation import actuators_at

    task = getattr(args, f"{which}_task")
    if task is None:
        return np.array(getattr(args, which))
    z, theta, phi = task
    if not (abs(theta) < 90.0 and abs(phi) < 90.0):
        raise UsageError(f"--{which}-task: theta and phi must be within (-90, 90) deg")
    return actuators_at(params, z, math.radians(theta), math.radians(phi))


def _table(result) -> str:
    base, opt = result.tau_baseline, result.tau
    w = result.problem.weights
    T = result.problem.duration
    lines = [f"{'':28s}{'leg 1':>12s}{'leg 2':>12s}{'leg 3':>12s}"]
    for label, f in (("quintic", base), ("optimised", opt)):
        lines.append(f"{'peak |force| [N], ' + label:28s}"
                     + "".join(f"{v:12.6g}" for v in np.abs(f).max(axis=0)))
    for label, f in (("quintic", base), ("optimised", opt)):
        rms = np.sqrt(w @ f**2 / T)
        lines.append(f"{'RMS force [N], ' + label:28s}" + "".join(f"{v:12.6g}" for v in rms))
    lines.append(result.summary())
    return "\n".join(lines)


def run(args: argparse.Namespace) -> None:
    """Optimise the motion, print it against the quintic, write the CSV and the figure."""
    from ..optimisation import optimise

    params = cli_params(args.param)
    if args.samples % 2 == 0:
        raise UsageError(f"--samples {args.samples}: expected an odd number (Simpson's rule)")
    paths = outputs({}, {"--output": args.output, "--plot": args.plot}, args.force,
                    images=("--plot",), suffixes={"--output": (".csv",)})
    start, goal = _actuators(params, args, "start"), _actuators(params, args, "goal")
    progress = Progress(args.maxiter, "optimise", not args.quiet, unit="iteration")
    try:
        result = optimise(start, goal, args.duration, params=params, objective=args.objective,
                          basis=args.basis, samples=args.samples, force_limit=args.force_limit,
                          velocity_limit=args.velocity_limit, maxiter=args.maxiter,
                          progress=progress)
    finally:
        progress.close()
    print(f"from a = {np.array2string(start, precision=6)} m to "
          f"{np.array2string(goal, precision=6)} m in {args.duration:g} s, {args.objective}, "
          f"{args.basis} bumps per joint, {args.samples} samples")
    print(_table(result))
    written = []
    if paths["--output"] is not None:
        tr = result.motion.evaluate(result.t)
        cols = {"t": tr.t}
        for name, arr in (("a", tr.a), ("da", tr.da), ("dda", tr.dda), ("tau", result.tau)):
            cols.update({f"{name}{i + 1}": arr[:, i] for i in range(3)})
        written.append(write_csv(paths["--output"], cols, overwrite=args.force))
    if paths["--plot"] is not None:
        from ..optimisation import comparison_figure
        from ..viz.plots import save

        save(comparison_figure(result), paths["--plot"], overwrite=args.force)
        written.append(paths["--plot"])
    if written:
        print("wrote " + ", ".join(short(p) for p in written))
    broken = {k: v for k, v in result.violation(1).items() if v > VIOLATION_TOL}
    if broken:
        raise CheckFailed("the optimised motion breaks a limit at a sample: " + ", ".join(
            f"{k} by {v:.3g}" for k, v in broken.items()))
    if not result.success:
        print(f"psp3 optimise: warning: SLSQP did not converge: {result.message}",
              file=sys.stderr)
        raise CheckFailed(f"the optimiser did not converge ({result.message}); try more "
                          "--maxiter, fewer --basis or a longer --duration")
