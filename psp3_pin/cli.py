"""The ``psp3`` command line: the paper's example, inverse dynamics, kinematics, URDF export.

Every command prints what it did; every error is one line on stderr that says what is wrong and
what to do, with exit status 2 (``--debug`` shows the traceback). Outputs are written to a
temporary file and renamed, and an existing file is only replaced with ``--force``.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

import noc

from . import __version__
from ._cli_common import (
    Progress,
    Terminated,
    add_common,
    integer,
    load_trajectory,
    number,
    outputs,
    samples_option,
    terminate_as_interrupt,
)
from ._cli_common import params as cli_params
from ._io import short, write_atomic, write_csv
from .actuators import MIN_EFFICIENCY, MIN_LEAD
from .cli_simulate import register as _register_simulate
from .cli_view import register as _register_view
from .errors import InvalidParameter, UsageError
from .model import CUTS
from .params import ANGLE_FIELDS, PARAMETER_INFO, Psp3Params, parse_number
from .report import METHODS

#: argparse types of the plain numbers of the kinematics commands.
LENGTH = number(-1e3, 1e3, unit="m")
ANGLE = number(-360.0, 360.0, unit="deg")

__all__ = ["get_argument_parser", "main"]

EPILOG = """\
units: SI in files and in the Python API (m, s, N, rad); angles in DEGREES on the command line.
examples:
  psp3 demo                                   the paper's example: table, forces.csv, forces.png
  psp3 inverse-dynamics --trajectory aggressive --output forces.csv --plot forces.png
  psp3 inverse-dynamics --trajectory my_motion.csv --lead 0.005 --efficiency 0.9 -o f.csv
  psp3 kinematics direct 0.50 0.52 0.48       pose from actuated positions [m]
  psp3 kinematics inverse --z 0.5 --theta 10 --phi -5
  psp3 urdf --output robot.urdf --param slider_mass=0.7 --param rail_radius=0.2
  psp3 workspace --plot ws.png                reachable tilts and limit margins
  psp3 simulate --trajectory aggressive --perturb 0.005 --output sim.csv --plot sim.png
  psp3 view --task 0.5 15 -10 --html robot.html
"""


class _ArgumentError(Exception):
    """A usage error found by argparse (reported as one line, status 2)."""


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line with a hint to ``--help`` (not two lines)."""

    def error(self, message: str):  # noqa: D102 (argparse's hook)
        raise _ArgumentError(f"{message} (see {self.prog} --help)")


def _screw(args: argparse.Namespace):
    from .actuators import BallScrew

    if args.lead is None:
        if args.efficiency is not None:
            raise UsageError("--efficiency needs --lead (the ball-screw lead [m/rev])")
        return None
    return BallScrew(lead=args.lead, efficiency=0.9 if args.efficiency is None
                     else args.efficiency)


def _smoothing(text: str | None) -> float | str | None:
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


def _run_and_write(args, name: str, params, smoothing, csv_path: Path, png_path: Path | None,
                   parasitic_path: Path | None, title_of: Callable[[object], str]) -> None:
    """Load the trajectory, compute and check the forces, write the outputs, report.

    One progress bar covers all of it: sampling a named trajectory, the forces, the pose, the
    checks, the CSV and the figures (a CSV trajectory is read before the bar starts).
    """
    from . import plots, trajectories
    from .report import planned_work, run_inverse_dynamics
    from .robot import Psp3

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


class CheckFailed(UsageError):
    """An independent check of a run failed (exit status 1)."""


def cmd_demo(args: argparse.Namespace) -> None:
    """The paper's numerical example (Tables 1-3, Figure 3)."""
    params = Psp3Params()
    out = Path(args.output)
    if out.exists() and not out.is_dir():
        raise UsageError(f"--output {short(out)} exists and is not a directory")
    if not out.parent.is_dir():
        raise UsageError(f"the directory {short(out.parent)} does not exist; create it first")
    made = not out.exists()
    if made:
        out.mkdir()
    try:
        paths = outputs({}, {f"--output {name}": str(out / name)
                             for name in ("forces.csv", "forces.png", "parasitic.png")},
                        args.force, images=("--output forces.png", "--output parasitic.png"))
        title = ("The paper's example: Table 3 motion (cm from home), seed robot, "
                 f"{args.cut} cut")
        _run_and_write(args, "seed", params, None, *paths.values(),
                       title_of=lambda traj: title)
    except BaseException:
        if made and out.is_dir() and not any(out.iterdir()):
            out.rmdir()  # leave no empty directory behind a failed run
        raise


def cmd_inverse_dynamics(args: argparse.Namespace) -> None:
    """Inverse dynamics of a named or CSV trajectory."""
    params = cli_params(args.param)
    paths = outputs({"--trajectory": args.trajectory},
                    {"--output": args.output, "--plot": args.plot,
                     "--parasitic-plot": args.parasitic_plot}, args.force,
                    images=("--plot", "--parasitic-plot"))
    if args.smoothing is not None and args.trajectory in ("seed", "aggressive"):
        raise UsageError("--smoothing applies to a CSV trajectory (the named ones are exact)")
    _run_and_write(args, args.trajectory, params, _smoothing(args.smoothing), *paths.values(),
                   title_of=lambda traj: f"Inverse dynamics: {traj.name}, {args.cut} cut")


def cmd_params(args: argparse.Namespace) -> None:
    """List every robot parameter with its unit, default and valid range."""
    base = Psp3Params()
    print("robot parameters for --param NAME=VALUE (angles in degrees on the command line; "
          "vectors as comma lists):")
    print("")
    print(f"  {'name':<18s} {'unit':<8s} {'default':<34s} valid")
    for name, (unit, valid) in PARAMETER_INFO.items():
        value = base.rail_radii[0] if name == "rail_radius" else getattr(base, name)
        arr = np.asarray(value, dtype=float)
        if name in ANGLE_FIELDS:
            arr, unit = np.degrees(arr), "deg"
            valid = valid.replace("(0, 90) deg", "(0, 90)")
        if arr.ndim == 2 and np.all(arr == np.diag(np.diag(arr))):
            arr = np.diag(arr)
        text = ",".join(f"{v:.6g}" for v in np.atleast_1d(arr).ravel())
        print(f"  {name:<18s} {unit:<8s} {text:<34s} {valid}")


def _clean(values: np.ndarray, digits: int = 9) -> np.ndarray:
    """Round to the printed precision and drop negative zeros (-0.000000 reads as a sign)."""
    return np.round(np.asarray(values, dtype=float), digits) + 0.0


def _print_pose(pose) -> None:
    a = _clean(pose.a)
    P = _clean(pose.position)
    th, ph, la = _clean(pose.angles, 12)
    print(f"actuated a     [m]  : {a[0]:.9f} {a[1]:.9f} {a[2]:.9f}")
    print(f"platform P     [m]  : x={P[0]:+.9f} y={P[1]:+.9f} z={P[2]:.9f}")
    print(f"angles       [deg]  : theta={math.degrees(th):+.6f} phi={math.degrees(ph):+.6f} "
          f"lambda={math.degrees(la):+.6f}")
    b = _clean(pose.b)
    print(f"arms b         [m]  : {b[0]:.9f} {b[1]:.9f} {b[2]:.9f}")
    print(f"parasitic           : x={P[0] * 1e3:+.6f} mm, y={P[1] * 1e3:+.6f} mm, "
          f"lambda={math.degrees(la):+.6f} deg")


def cmd_kinematics(args: argparse.Namespace) -> None:
    """Closed-form direct and inverse kinematics."""
    from .robot import Psp3

    robot = Psp3(cli_params(args.param))
    if args.kind == "direct":
        _print_pose(robot.direct_kinematics(np.array(args.a, dtype=float)))
    elif args.kind == "inverse":
        _print_pose(robot.inverse_kinematics(args.z, math.radians(args.theta),
                                             math.radians(args.phi)))
    else:
        poses = robot.inverse_kinematics_position(args.x, args.y, args.z)
        print(f"{len(poses)} solution(s) inside the workspace")
        for k, pose in enumerate(poses):
            print(f"-- solution {k + 1}")
            _print_pose(pose)


def cmd_urdf(args: argparse.Namespace) -> None:
    """Write the URDF of a cut for custom parameters."""
    from ._urdf import urdf_string

    params = cli_params(args.param)
    path = outputs({}, {"--output": args.output}, args.force)["--output"]
    text = urdf_string(params, args.cut)
    write_atomic(path, lambda tmp: tmp.write_text(text), overwrite=args.force)
    print(f"wrote {short(path)} ({args.cut} cut)")


def cmd_workspace(args: argparse.Namespace) -> None:
    """Sample the workspace: reachability, joint-limit margins, conditioning."""
    from . import plots
    from .workspace import actuator_space_map, task_space_map, workspace_figure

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


def _add_dynamics_options(p: argparse.ArgumentParser) -> None:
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


def get_argument_parser() -> argparse.ArgumentParser:
    """The parser of the ``psp3`` command."""
    parser = _Parser(
        prog="psp3", formatter_class=argparse.RawDescriptionHelpFormatter, epilog=EPILOG,
        description="Dynamics of the 3-PSP parallel manipulator by the Natural Orthogonal "
                    "Complement, on Pinocchio. Every number printed comes with independent "
                    "checks.")
    parser.add_argument("--version", action="version", version=f"psp3-noc {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    demo = sub.add_parser("demo", help="the paper's numerical example (Tables 1-3, Figure 3)",
                          description="Run the paper's example: the seed robot (Tables 1-2) on "
                          "the Table 3 motion, read as centimetre displacements of the "
                          "actuators from home over 2 s. Prints peak/RMS forces and the checks; "
                          "writes forces.csv, forces.png and parasitic.png.")
    demo.add_argument("--output", "-o", default="psp3-demo",
                      help="output directory (default ./psp3-demo)")
    _add_dynamics_options(demo)
    demo.set_defaults(func=cmd_demo)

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
    _add_dynamics_options(inv)
    inv.set_defaults(func=cmd_inverse_dynamics)

    kin = sub.add_parser("kinematics", help="closed-form direct / inverse kinematics",
                         description="Closed-form kinematics; prints the pose including the "
                         "parasitic motion (x, y, lambda).")
    kin.add_argument("--param", action="append", metavar="NAME=VALUE",
                     help="robot parameter override (repeatable)")
    ksub = kin.add_subparsers(dest="kind", metavar="KIND", required=True)
    kd = ksub.add_parser("direct", help="pose from the actuated positions a1 a2 a3 [m]")
    kd.add_argument("a", nargs=3, type=LENGTH, metavar="A", help="a1 a2 a3 [m]")
    ki = ksub.add_parser("inverse", help="actuated positions from z [m], theta, phi [deg]")
    ki.add_argument("--z", type=LENGTH, required=True, help="height of P [m]")
    ki.add_argument("--theta", type=ANGLE, required=True, help="rotation about x [deg]")
    ki.add_argument("--phi", type=ANGLE, required=True, help="rotation about y [deg]")
    kp = ksub.add_parser("position", help="all poses with P at x, y, z [m] (the paper's 1st "
                         "formulation; several answers)")
    for axis in ("x", "y", "z"):
        kp.add_argument(f"--{axis}", type=LENGTH, required=True, help=f"{axis} of P [m]")
    kin.set_defaults(func=cmd_kinematics)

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
    ws.add_argument("--param", action="append", metavar="NAME=VALUE",
                    help="robot parameter override (repeatable)")
    ws.add_argument("--force", action="store_true", help="overwrite existing output files")
    ws.add_argument("--quiet", action="store_true", help="no progress bar")
    ws.set_defaults(func=cmd_workspace)

    urdf = sub.add_parser("urdf", help="write the URDF for custom parameters",
                          description="Write the URDF of a cut for the seed parameters with "
                          "overrides. Parameters: " + ", ".join(["rail_radius",
                                                                 *Psp3Params.field_names()])
                          + " (see psp3 params for units and ranges)")
    urdf.add_argument("--output", "-o", required=True, help="URDF file to write")
    urdf.add_argument("--cut", choices=CUTS, default="spherical",
                      help="which tree to write (default spherical)")
    urdf.add_argument("--param", action="append", metavar="NAME=VALUE",
                      help="parameter override (repeatable); vectors as comma lists, angles "
                      "in degrees")
    urdf.add_argument("--force", action="store_true", help="overwrite an existing file")
    urdf.set_defaults(func=cmd_urdf)
    par = sub.add_parser("params", help="list the robot parameters with units, defaults and "
                         "valid ranges", description="List every robot parameter that --param "
                         "NAME=VALUE accepts, with its unit, the seed robot's value and the "
                         "valid range. Angles are in degrees on the command line.")
    par.set_defaults(func=cmd_params)
    _register_simulate(sub)
    _register_view(sub)
    for command in sub.choices.values():
        add_common(command)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``psp3`` command; returns the exit status.

    0 on success; 1 when an independent check failed; 2 on bad input (one line on stderr,
    ``--debug`` for the traceback); 130 after Ctrl-C and 143 after SIGTERM or SIGHUP (the
    temporary files removed either way).
    """
    parser = get_argument_parser()
    try:
        args = parser.parse_args(argv)
    except _ArgumentError as exc:
        words = list(sys.argv[1:] if argv is None else argv)
        command = next((w for w in words if w in _COMMANDS), None)
        print(f"psp3{' ' + command if command else ''}: error: {exc}", file=sys.stderr)
        return 2
    if args.command is None:
        parser.print_help()
        return 2
    debug = getattr(args, "debug", False)
    try:
        with terminate_as_interrupt():
            args.func(args)
    except CheckFailed as exc:
        print(f"psp3 {args.command}: error: {exc}", file=sys.stderr)
        return 1
    except (noc.NocError, InvalidParameter, OSError) as exc:
        if debug:
            raise
        text = str(exc) if not isinstance(exc, OSError) or isinstance(exc, noc.NocError) \
            else f"{exc.strerror or exc} ({short(exc.filename or '')})"
        print(f"psp3 {args.command}: error: {text}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"psp3 {args.command}: interrupted", file=sys.stderr)
        return 130
    except Terminated:
        print(f"psp3 {args.command}: terminated", file=sys.stderr)
        return 143
    return 0


_COMMANDS = ("demo", "inverse-dynamics", "kinematics", "workspace", "urdf", "params",
             "simulate", "view")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
