"""What ``psp3 demo`` and ``psp3 inverse-dynamics`` share (private).

The dynamics options, one run of the forces with its checks, the outputs and the printed
summary.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .._io import short, write_csv
from ..actuators import MIN_EFFICIENCY, MIN_LEAD
from ..errors import InvalidParameter, UsageError
from ..model import CUTS
from ..report import METHODS
from ._common import CheckFailed, Progress, load_trajectory, number, samples_option
from ._overrides import parse_number

__all__ = ["add_dynamics_options", "run_and_write", "smoothing"]


def _screw(args: argparse.Namespace):
    from ..actuators import BallScrew

    if args.lead is None:
        if args.efficiency is not None:
            raise UsageError("--efficiency needs --lead (the ball-screw lead [m/rev])")
        return None
    return BallScrew(lead=args.lead, efficiency=0.9 if args.efficiency is None
                     else args.efficiency)


def smoothing(text: str | None) -> float | str | None:
    if text is None or text == "gcv":
        return text
    try:
        value = parse_number(text, "--smoothing")
    except InvalidParameter:
        raise UsageError(f"--smoothing expects a number >= 0 or 'gcv'; got {text!r}") from None
    if not value >= 0.0:
        raise UsageError(f"--smoothing expects a number >= 0 or 'gcv'; got {text!r}")
    return value


def _summary(run, title: str) -> str:
    lines = [title, ""]
    lines.append(run.sizing.table())
    lines.append("")
    checks = run.checks
    if not checks.ran:
        lines.append(f"checks: not run ({checks.power_note})")
    else:
        n = len(run.trajectory.t)
        lines.append(f"checks (constraintDynamics, the other cut and the literal form at "
                     f"{checks.checked_samples} samples, the power at {checks.power_samples}, "
                     f"the work over all {n}):")
        lines.append(f"  {'':<44s} {'residual':>9s} {'threshold':>9s}")
        for c in checks.items():
            value = f"{c.residual:9.2e}" if c.ran else f"{'-':>9s}"
            limit = f"{c.threshold:9.1e}" if np.isfinite(c.threshold) else f"{'-':>9s}"
            lines.append(f"  {c.text:<44s} {value} {limit}  {c.verdict}"
                         + ("" if c.ran or not c.note else f" ({c.note})"))
    p = np.abs(run.parasitic)
    lines.append("")
    lines.append(f"parasitic motion: |x| <= {p[:, 0].max() * 1e3:.4f} mm, |y| <= "
                 f"{p[:, 1].max() * 1e3:.4f} mm, |lambda| <= {math.degrees(p[:, 2].max()):.4f} "
                 "deg")
    return "\n".join(lines)


def run_and_write(args, name: str, params, smoothing, csv_path: Path, png_path: Path | None,
                   parasitic_path: Path | None, title_of: Callable[[object], str]) -> None:
    """Load the trajectory, compute and check the forces, write the outputs, report.

    One progress bar covers all of it: sampling a named trajectory, the forces, the pose, the
    checks, the CSV and the figures (a CSV trajectory is read before the bar starts).
    """
    from .. import trajectories
    from ..model.robot import Psp3
    from ..report import planned_work, run_inverse_dynamics
    from ..viz import plots

    robot = Psp3(params)
    screw = _screw(args)
    check = not args.no_check
    named = name in trajectories.NAMES
    traj = None if named else load_trajectory(name, params, args.samples, smoothing)
    n = (args.samples or 2001) if named else len(traj.t)
    figures = (png_path is not None) + (parasitic_path is not None)
    total = (planned_work(n, method=args.method, check=check) + n * (2 if named else 1)
             + figures * max(n // 10, 1))
    progress = Progress(total, "inverse dynamics", not args.quiet, unit="step")
    try:
        if named:
            traj = load_trajectory(name, params, args.samples, progress=progress)
        title = title_of(traj)
        run = run_inverse_dynamics(robot, traj, cut=args.cut, method=args.method, screw=screw,
                                   check=check, progress=progress)
        write_csv(csv_path, run.columns(), overwrite=args.force, progress=progress)
        written = [csv_path]
        if png_path is not None:
            plots.save(plots.forces_figure(traj.t, run.tau, traj.a, title=title,
                                           torque=run.motor_torque), png_path,
                       overwrite=args.force)
            progress(max(n // 10, 1))
            written.append(png_path)
        if parasitic_path is not None:
            plots.save(plots.parasitic_figure(traj.t, run.parasitic, trajectory=traj.name),
                       parasitic_path, overwrite=args.force)
            progress(max(n // 10, 1))
            written.append(parasitic_path)
    finally:
        progress.close()
    print(_summary(run, title))
    print("")
    print("wrote " + ", ".join(short(p) for p in written))
    warning = run.limit_warning()
    if warning is not None:
        print(f"psp3 {args.command}: warning: {warning}", file=sys.stderr)
    failed = run.checks.failed()
    if failed:
        names = ", ".join(f"{c.text} ({c.residual:.2e} > {c.threshold:.1e})" for c in failed)
        raise CheckFailed(f"{len(failed)} check(s) FAILED: {names}; the forces are not "
                          "trustworthy (use --debug to investigate, --no-check to skip the "
                          "checks)")


def add_dynamics_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--cut", choices=CUTS, default="spherical",
                   help="the chain of the generic checks (all cuts give the same forces; "
                   "default spherical)")
    p.add_argument("--method", choices=(*METHODS, "fast"), default="compiled",
                   help="how the forces are computed: compiled (default; the exact compiled "
                   "3-PSP dynamics, FastDynamics), rnea (the generic noc layer, L^T rnea; "
                   "'fast' is its old name) or noc (the generic layer in the paper's literal "
                   "form T^T(M t' + Omega M t - w_g)); every method is checked against the "
                   "others")
    p.add_argument("--lead", type=number(MIN_LEAD, 1.0, unit="m/rev"),
                   help=f"ball-screw lead in [{MIN_LEAD:g}, 1] m/rev: adds motor torques")
    p.add_argument("--efficiency", type=number(MIN_EFFICIENCY, 1.0),
                   help=f"ball-screw efficiency in [{MIN_EFFICIENCY:g}, 1] (default 0.9, an "
                   "example value)")
    samples_option(p, "seed/aggressive only; default 2001 over 2 s")
    p.add_argument("--no-check", action="store_true",
                   help="skip the independent checks (by default a failed check exits with "
                   "status 1)")
    p.add_argument("--force", action="store_true", help="overwrite existing output files")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
