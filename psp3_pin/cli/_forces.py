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

from noc.errors import shown

from .._io import short, write_csv
from ..actuators import MIN_EFFICIENCY, MIN_LEAD
from ..errors import InvalidParameter, UsageError
from ..model import CUTS
from ..report import METHODS
from ._common import CheckFailed, Progress, load_trajectory, number, samples_option
from ._overrides import parse_number

__all__ = ["add_dynamics_options", "model_checks", "run_and_write", "run_with_model",
           "smoothing"]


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
        raise UsageError(f"--smoothing expects a number >= 0 or 'gcv'; got {shown(text)}") from None
    if not value >= 0.0:
        raise UsageError(f"--smoothing expects a number >= 0 or 'gcv'; got {shown(text)}")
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
    from ..report import planned_work, run_inverse_dynamics
    from ..robot import Psp3
    from ..viz import plots

    if args.cut is None:
        args.cut = "spherical"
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
    p.add_argument("--cut", choices=CUTS, default=None,
                   help="the chain of the generic checks (all cuts give the same forces; "
                   "default spherical, or with --model the cut the model was identified on)")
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


#: The threshold of the --model checks (relative to the largest force, at least 1 N).
MODEL_CHECK_TOL = 1e-9
#: The samples of the --model checks (constraintDynamics, the other form).
MODEL_CHECKED = 101


def model_checks(chain, traj, tau: np.ndarray, method: str, friction) -> list[tuple[str, float]]:
    """The independent checks of forces computed with an identified model.

    At up to :data:`MODEL_CHECKED` samples: Pinocchio's constraintDynamics on the identified
    chain, driven by the forces (friction included), gives the motion back; the other form of
    the generic layer (the paper's literal eq. 30, or L^T rnea) gives the same forces.

    Returns:
        (text, relative residual) of each check.
    """
    import noc

    from ..report import evenly_spaced

    pick = evenly_spaced(len(traj.t), MODEL_CHECKED)
    a, da, dda = traj.a[pick], traj.da[pick], traj.dda[pick]
    cd = noc.check_constraint_dynamics(chain, a, da, dda, tau_a=tau[pick], friction=friction)
    other = "noc" if method == "rnea" else "fast"
    tau_other = noc.inverse_dynamics(chain, a, da, dda, method=other, friction=friction)
    scale = max(float(np.abs(tau[pick]).max()), 1.0)
    return [("constraintDynamics reproduces the motion",
             float(max(cd.acceleration_error.max(), cd.force_error.max()))),
            ("literal NOC form (eq. 30) = reported forces" if method == "rnea"
             else "L^T rnea = reported forces",
             float(np.abs(tau_other - tau[pick]).max() / scale))]


def model_std(model, chain, traj) -> np.ndarray:
    """The forces' standard deviations (N, 3) [N] from an identified model's covariance.

    The covariance of the consistent set's base values when the file has it, else that of
    the base estimate (diagonal in a file without the information matrix).
    """
    import noc

    ident = model.identification
    base = ident.base
    cov = model.covariance if model.covariance is not None else ident.covariance
    w, V = np.linalg.eigh(0.5 * (cov + cov.T))
    factor = V * np.sqrt(np.maximum(w, 0.0))
    out = np.empty((len(traj.t), 3))
    for start in range(0, len(traj.t), 200):
        sl = slice(start, min(start + 200, len(traj.t)))
        Y = noc.regressor(chain, traj.a[sl], traj.da[sl], traj.dda[sl], friction=base.friction)
        out[sl] = np.sqrt(np.sum((base.regressor(Y) @ factor) ** 2, axis=-1))
    return out


def run_with_model(args, name: str, params, smoothing, csv_path: Path, png_path: Path | None,
                   parasitic_path: Path | None, title_of: Callable[[object], str]) -> None:
    """Inverse dynamics with an identified model (``--model``): forces, checks, outputs.

    The forces are those of the consistent standard set of the model file on the generic
    layer (``--method rnea`` or ``noc``; ``compiled`` cannot take arbitrary inertias and falls
    back to ``rnea``, which is printed), friction included.
    """
    import noc

    from ..actuators import sizing
    from ..energy import CHUNK, chunk_pose
    from ..identification.model_file import model_cut, read_model
    from ..robot import Psp3
    from ..viz import plots

    robot = Psp3(params)
    if args.cut is None:  # the model's own cut (an unreadable file is reported below)
        args.cut = model_cut(args.model) or "spherical"
    model = read_model(args.model, params, args.cut, robot.chain(args.cut))
    chain = model.chain(robot.chain(args.cut))
    method = "rnea" if args.method in ("compiled", "fast") else args.method
    notes = []
    if args.method == "compiled":
        notes.append("--model: the compiled method holds the nominal inertias only; the forces "
                     "come from the generic noc layer (--method rnea) with the identified model")
    traj = load_trajectory(name, params, args.samples, smoothing)
    n = len(traj.t)
    screw = _screw(args)
    progress = Progress(2 * n, "inverse dynamics", not args.quiet, unit="sample")
    parasitic = np.empty((n, 3))
    tau = np.empty((n, 3))
    try:
        for start in range(0, n, CHUNK):
            sl = slice(start, min(start + CHUNK, n))
            parasitic[sl] = chunk_pose(robot.params, traj.a, sl).parasitic
            progress(sl.stop - sl.start)
        for start in range(0, n, 200):
            sl = slice(start, min(start + 200, n))
            tau[sl] = noc.inverse_dynamics(chain, traj.a[sl], traj.da[sl], traj.dda[sl],
                                           method="fast" if method == "rnea" else "noc",
                                           friction=model.friction)
            progress(sl.stop - sl.start)
        checks = [] if args.no_check else model_checks(chain, traj, tau, method,
                                                       model.friction)
        std = model_std(model, robot.chain(args.cut), traj)
        torque = None if screw is None else screw.motor_torque(tau, traj.dda)
        cols = traj.as_columns()
        cols.update({f"tau{i + 1}": tau[:, i] for i in range(3)})
        cols.update({f"tau{i + 1}_std": std[:, i] for i in range(3)})
        if torque is not None:
            cols.update({f"motor_torque{i + 1}": torque[:, i] for i in range(3)})
        over_force = np.abs(tau).max(axis=1) > params.actuator_effort
        over_speed = np.abs(traj.da).max(axis=1) > params.actuator_velocity
        cols["over_force"], cols["over_speed"] = over_force.astype(float), over_speed.astype(float)
        write_csv(csv_path, cols, overwrite=args.force)
        written = [csv_path]
        title = title_of(traj) + ", identified model"
        if png_path is not None:
            plots.save(plots.forces_figure(traj.t, tau, traj.a, title=title, torque=torque),
                       png_path, overwrite=args.force)
            written.append(png_path)
        if parasitic_path is not None:
            plots.save(plots.parasitic_figure(traj.t, parasitic, trajectory=traj.name),
                       parasitic_path, overwrite=args.force)
            written.append(parasitic_path)
    finally:
        progress.close()
    notes += [f"--model {short(model.path)}: {note}" for note in model.notes]
    for note in notes:
        print(f"psp3 {args.command}: note: {note}", file=sys.stderr)
    fr = model.friction
    friction_text = "no friction" if fr is None else "friction " + ", ".join(
        f"{j}: fv {fr.viscous.get(j, 0.0):.4g} N s/m, fc {fr.coulomb.get(j, 0.0):.4g} N"
        for j in ("a1", "a2", "a3"))
    print(title)
    print(f"model {short(model.path)}: {len(model.names)} base parameters identified on the "
          f"{model.cut} cut, the consistent standard set, {friction_text}; method {method}")
    print("")
    print(sizing(traj.t, tau, traj.da, traj.dda, screw=screw).table())
    print("")
    if checks:
        print(f"checks (at {min(MODEL_CHECKED, n)} samples, on the identified model):")
        print(f"  {'':<44s} {'residual':>9s} {'threshold':>9s}")
        for text, value in checks:
            verdict = "PASS" if value <= MODEL_CHECK_TOL else "FAIL"
            print(f"  {text:<44s} {value:9.2e} {MODEL_CHECK_TOL:9.1e}  {verdict}")
    else:
        print("checks: not run (--no-check)")
    print("")
    print("wrote " + ", ".join(short(p) for p in written))
    print(f"standard deviation of the forces from the model's covariance (tau1_std..tau3_std): "
          f"up to {std.max():.3g} N, RMS {np.sqrt(np.mean(std ** 2)):.3g} N")
    beyond = model.identification.extrapolation(traj.a, traj.da, traj.dda, ["m"] * 3)
    if beyond:
        print(f"psp3 {args.command}: warning: extrapolation: the motion leaves the range the "
              f"model was identified on: {'; '.join(beyond)}; its forces there rest on what "
              "the data barely excited (identify on a motion that covers this one)",
              file=sys.stderr)
    n_force, n_speed = int(over_force.sum()), int(over_speed.sum())
    if n_force or n_speed:
        print(f"psp3 {args.command}: warning: {n_force} sample(s) beyond the force limit, "
              f"{n_speed} beyond the speed limit", file=sys.stderr)
    failed = [(t, v) for t, v in checks if not v <= MODEL_CHECK_TOL]
    if failed:
        raise CheckFailed(f"{len(failed)} check(s) FAILED: " + ", ".join(
            f"{t} ({v:.2e} > {MODEL_CHECK_TOL:.1e})" for t, v in failed)
            + "; the forces are not trustworthy (use --debug to investigate)")
