"""The ``psp3`` command line: the paper's example, inverse dynamics, kinematics, URDF export.

Every command prints what it did; every error is one line on stderr that says what is wrong and
what to do, with exit status 2 (``--debug`` shows the traceback). Outputs are written to a
temporary file and renamed, and an existing file is only replaced with ``--force``.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

import noc

from . import __version__
from ._io import check_writable, write_atomic, write_csv
from .cli_simulate import register as _register_simulate
from .cli_view import register as _register_view
from .errors import InvalidParameter, UsageError
from .model import CUTS
from .params import Psp3Params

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


def _params(overrides: Sequence[str] | None) -> Psp3Params:
    pairs = {}
    for item in overrides or []:
        if "=" not in item:
            raise UsageError(f"--param expects name=value; got {item!r} (e.g. slider_mass=0.7)")
        key, value = item.split("=", 1)
        pairs[key.strip()] = value.strip()
    return Psp3Params.from_overrides(pairs)


def image_output(path: str | None, force: bool) -> Path | None:
    """A figure output: an image suffix, and writable (see :func:`check_writable`)."""
    if path is None:
        return None
    from .plots import check_image_path

    return check_writable(check_image_path(path), force)


def not_the_input(trajectory: str, *outputs: Path | None) -> None:
    """Refuse an output that is the input trajectory file (inputs are never modified)."""
    src = Path(trajectory)
    if not src.is_file():
        return
    for out in outputs:
        if out is not None and out.resolve() == src.resolve():
            raise UsageError(f"{out} is the input trajectory; choose another output (input "
                             "files are never modified)")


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
        value = float(text)
    except ValueError:
        raise UsageError(f"--smoothing expects a number >= 0 or 'gcv'; got {text!r}") from None
    if not value >= 0.0:
        raise UsageError(f"--smoothing expects a number >= 0 or 'gcv'; got {text!r}")
    return value


def _trajectory(name: str, params: Psp3Params, samples: int | None,
                smoothing: str | None = None):
    from . import trajectories

    if samples is not None and samples < 3:
        raise UsageError(f"--samples must be at least 3; got {samples}")
    if name in ("seed", "aggressive"):
        return trajectories.named(name, params).sample(samples or 2001)
    path = Path(name)
    if not path.exists():
        raise UsageError(f"--trajectory {name!r} is neither seed, aggressive nor an existing "
                         "CSV file")
    traj = trajectories.from_csv(path, smoothing=_smoothing(smoothing))
    if samples is not None:
        raise UsageError("--samples applies to seed and aggressive, not to a CSV file")
    return traj


class _Progress:
    def __init__(self, total: int, label: str, enabled: bool):
        self.bar = None
        if enabled:
            from tqdm import tqdm

            self.bar = tqdm(total=total, desc=label, unit="sample", file=sys.stderr,
                            disable=None, leave=False)

    def __call__(self, done: int) -> None:
        if self.bar is not None:
            self.bar.update(done)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _summary(run, title: str) -> str:
    lines = [title, ""]
    lines.append(run.sizing.table())
    lines.append("")
    lines.append(f"checks ({run.checks.checked_samples} samples for constraintDynamics and the "
                 "literal form; all samples otherwise):")
    for text, value in run.checks.rows():
        lines.append(f"  {text:<44s} {value:9.2e}")
    p = np.abs(run.parasitic)
    lines.append("")
    lines.append(f"parasitic motion: |x| <= {p[:, 0].max() * 1e3:.4f} mm, |y| <= "
                 f"{p[:, 1].max() * 1e3:.4f} mm, |lambda| <= {math.degrees(p[:, 2].max()):.4f} "
                 "deg")
    return "\n".join(lines)


def _run_and_write(args, traj, params, csv_path: Path, png_path: Path | None,
                   parasitic_path: Path | None, title: str) -> None:
    from . import plots
    from .report import run_inverse_dynamics
    from .robot import Psp3

    robot = Psp3(params)
    screw = _screw(args)
    progress = _Progress(len(traj.t), "inverse dynamics", not args.quiet)
    try:
        run = run_inverse_dynamics(robot, traj, cut=args.cut, method=args.method, screw=screw,
                                   progress=progress)
    finally:
        progress.close()
    write_csv(csv_path, run.columns())
    written = [csv_path]
    if png_path is not None:
        plots.save(plots.forces_figure(traj.t, run.tau, traj.a, title=title,
                                       torque=run.motor_torque), png_path)
        written.append(png_path)
    if parasitic_path is not None:
        plots.save(plots.parasitic_figure(traj.t, run.parasitic), parasitic_path)
        written.append(parasitic_path)
    print(_summary(run, title))
    print("")
    print("wrote " + ", ".join(str(p) for p in written))


def cmd_demo(args: argparse.Namespace) -> None:
    """The paper's numerical example (Tables 1-3, Figure 3)."""
    params = Psp3Params()
    out = Path(args.output)
    if out.exists() and not out.is_dir():
        raise UsageError(f"--output {out} exists and is not a directory")
    out.mkdir(parents=True, exist_ok=True)
    paths = [check_writable(out / n, args.force)
             for n in ("forces.csv", "forces.png", "parasitic.png")]
    traj = _trajectory("seed", params, args.samples)
    title = ("The paper's example: Table 3 motion (cm from home), seed robot, "
             f"{args.cut} cut")
    _run_and_write(args, traj, params, *paths, title=title)


def cmd_inverse_dynamics(args: argparse.Namespace) -> None:
    """Inverse dynamics of a named or CSV trajectory."""
    params = _params(args.param)
    csv_path = check_writable(args.output, args.force)
    png = image_output(args.plot, args.force)
    par = image_output(args.parasitic_plot, args.force)
    not_the_input(args.trajectory, csv_path, png, par)
    if args.smoothing is not None and args.trajectory in ("seed", "aggressive"):
        raise UsageError("--smoothing applies to a CSV trajectory (the named ones are exact)")
    traj = _trajectory(args.trajectory, params, args.samples, args.smoothing)
    _run_and_write(args, traj, params, csv_path, png, par,
                   title=f"Inverse dynamics: {args.trajectory}, {args.cut} cut")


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

    robot = Psp3(_params(args.param))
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

    params = _params(args.param)
    path = check_writable(args.output, args.force)
    text = urdf_string(params, args.cut)
    write_atomic(path, lambda tmp: tmp.write_text(text))
    print(f"wrote {path} ({args.cut} cut)")


def cmd_workspace(args: argparse.Namespace) -> None:
    """Sample the workspace: reachability, joint-limit margins, conditioning."""
    from . import plots
    from .workspace import actuator_space_map, task_space_map, workspace_figure

    params = _params(args.param)
    if args.resolution < 2 or args.resolution > 101:
        raise UsageError(f"--resolution must be in [2, 101]; got {args.resolution}")
    if not 0.0 < args.tilt_max < 90.0:
        raise UsageError(f"--tilt-max must be in (0, 90) deg; got {args.tilt_max:g}")
    csv_path = check_writable(args.output, args.force) if args.output else None
    png_path = image_output(args.plot, args.force)
    if png_path is not None and args.space != "task":
        raise UsageError("--plot draws task-space maps: use --space task")
    if args.space == "task":
        ws = task_space_map(params, resolution=args.resolution,
                            tilt_max=math.radians(args.tilt_max))
    else:
        ws = actuator_space_map(params, resolution=args.resolution)
    print(ws.summary())
    written = []
    if csv_path is not None:
        mesh = np.meshgrid(*ws.axes, indexing="ij")
        cols = {name: m.reshape(-1) for name, m in zip(ws.names, mesh, strict=True)}
        cols["reachable"] = ws.reachable.reshape(-1).astype(float)
        cols["margin"] = ws.margin.reshape(-1)
        cols["condition"] = ws.condition.reshape(-1)
        write_csv(csv_path, cols)
        written.append(csv_path)
    if png_path is not None:
        plots.save(workspace_figure(ws), png_path)
        written.append(png_path)
    if written:
        print("wrote " + ", ".join(str(p) for p in written))


def _add_dynamics_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--cut", choices=CUTS, default="spherical",
                   help="how the loops are opened (all give the same forces; default spherical)")
    p.add_argument("--method", choices=("fast", "noc"), default="fast",
                   help="fast: L^T rnea; noc: the paper's literal T^T(M t' + Omega M t - w_g)")
    p.add_argument("--lead", type=float, help="ball-screw lead [m/rev]: adds motor torques")
    p.add_argument("--efficiency", type=float,
                   help="ball-screw efficiency in (0, 1] (default 0.9, an example value)")
    p.add_argument("--samples", type=int,
                   help="number of time samples for seed/aggressive (default 2001 over 2 s)")
    p.add_argument("--force", action="store_true", help="overwrite existing output files")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def get_argument_parser() -> argparse.ArgumentParser:
    """The parser of the ``psp3`` command."""
    parser = argparse.ArgumentParser(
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
    kd.add_argument("a", nargs=3, type=float, metavar="A", help="a1 a2 a3 [m]")
    ki = ksub.add_parser("inverse", help="actuated positions from z [m], theta, phi [deg]")
    ki.add_argument("--z", type=float, required=True, help="height of P [m]")
    ki.add_argument("--theta", type=float, required=True, help="rotation about x [deg]")
    ki.add_argument("--phi", type=float, required=True, help="rotation about y [deg]")
    kp = ksub.add_parser("position", help="all poses with P at x, y, z [m] (the paper's 1st "
                         "formulation; several answers)")
    for axis in ("x", "y", "z"):
        kp.add_argument(f"--{axis}", type=float, required=True, help=f"{axis} of P [m]")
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
    ws.add_argument("--resolution", type=int, default=21, help="samples per axis (default 21)")
    ws.add_argument("--tilt-max", type=float, default=40.0,
                    help="task grid: tilts in [-tilt_max, tilt_max] [deg] (default 40)")
    ws.add_argument("--plot", help="PNG of the map (task space)")
    ws.add_argument("--output", "-o", help="CSV with one row per sample")
    ws.add_argument("--param", action="append", metavar="NAME=VALUE",
                    help="robot parameter override (repeatable)")
    ws.add_argument("--force", action="store_true", help="overwrite existing output files")
    ws.set_defaults(func=cmd_workspace)

    urdf = sub.add_parser("urdf", help="write the URDF for custom parameters",
                          description="Write the URDF of a cut for the seed parameters with "
                          "overrides. Parameters: " + ", ".join(["rail_radius",
                                                                 *Psp3Params.field_names()]))
    urdf.add_argument("--output", "-o", required=True, help="URDF file to write")
    urdf.add_argument("--cut", choices=CUTS, default="spherical",
                      help="which tree to write (default spherical)")
    urdf.add_argument("--param", action="append", metavar="NAME=VALUE",
                      help="parameter override (repeatable); vectors as comma lists")
    urdf.add_argument("--force", action="store_true", help="overwrite an existing file")
    urdf.set_defaults(func=cmd_urdf)
    _register_simulate(sub)
    _register_view(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``psp3`` command; returns the exit status (0, or 2 on bad input)."""
    parser = get_argument_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    try:
        args.func(args)
    except (noc.NocError, InvalidParameter, OSError) as exc:
        if args.debug:
            raise
        print(f"psp3 {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"psp3 {args.command}: interrupted", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
