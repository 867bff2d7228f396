"""``psp3 view``: the Meshcat viewer from the command line, for a pose or a trajectory.

Without ``--html`` the command serves the live viewer, prints its address and waits until
Ctrl-C (or SIGTERM), then stops the meshcat server. With ``--html`` it writes a self-contained
page that opens offline (the animation included) and exits. Either way no server process is
left running. Angles are in degrees on the command line, lengths in metres, forces in newtons.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence

import numpy as np

import noc
from noc.cli.view import viewer_outputs
from noc.errors import shown

from .._io import short
from ..errors import UsageError
from ..model import CUTS
from ..viz._meshcat_server import LOOPBACK
from ._common import load_trajectory, number, outputs, param_option, terminate_as_interrupt
from ._common import params as cli_params

__all__ = ["register", "run"]

USAGE = """\
psp3 view [--pose A1 A2 A3 | --task Z THETA_DEG PHI_DEG | --trajectory seed|aggressive|FILE.csv]
                 [--speed S] [--fps F] [--show-forces] [--show-frames] [--cut CUT]
                 [--param NAME=VALUE ...] [--html out.html [--force]] [--no-browser]
                 [--host ADDRESS]"""
HELP = "show a pose or animate a trajectory in a Meshcat viewer (browser)"
DESCRIPTION = """\
Show the robot in a Meshcat viewer: at home, at a pose (--pose: actuated positions a1 a2 a3
[m]; --task: z [m], theta, phi [deg]), or playing a trajectory (--trajectory seed | aggressive |
FILE.csv with columns t, a1, a2, a3 [s, m]) in real time times --speed. --show-forces draws the
actuator force on each slider (inverse dynamics; 5 mm/N along +z), --show-frames the platform
frame (x red, y green, z blue).

Without --html: serves the live viewer, prints its URL and waits until Ctrl-C, then stops the
server. It listens on 127.0.0.1 (this machine only) unless --host says otherwise. With --html:
writes a self-contained HTML file (opens offline, animation included) and exits."""


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``view`` command to the ``psp3`` parser's subparsers; returns its parser."""
    p = subparsers.add_parser("view", help=HELP, description=DESCRIPTION, usage=USAGE,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    what = p.add_argument_group("what to show (one of; default: the home pose)")
    what.add_argument("--pose", nargs="+", metavar="A",
                      help="three actuated positions a1 a2 a3 [m], e.g. --pose 0.52 0.47 0.50")
    what.add_argument("--task", nargs="+", metavar="V",
                      help="three values Z THETA PHI: height of P [m] and tilts [deg], e.g. "
                           "--task 0.5 15 -10")
    what.add_argument("--trajectory", "-t", metavar="NAME",
                      help="seed | aggressive | FILE.csv: animate it")
    p.add_argument("--speed", type=number(0.0, 1e3, low_open=True), default=None,
                   help="playback rate of --trajectory in (0, 1000]: 1 = real time (default), "
                   "0.25 = slow")
    p.add_argument("--fps", type=number(0.0, 240.0, low_open=True), default=None,
                   help="frames per second of the animation, in (0, 240] (default 30)")
    p.add_argument("--show-forces", action="store_true",
                   help="draw the actuator forces (inverse dynamics; static for a pose)")
    p.add_argument("--show-frames", action="store_true", help="draw the platform frame {T}")
    p.add_argument("--cut", choices=CUTS, default="spherical",
                   help="which tree of the robot to draw (default spherical; all look alike)")
    param_option(p, "robot parameter override (repeatable), e.g. rail_radius=0.2")
    viewer_outputs(p, "FILE", "write a self-contained HTML file and exit (no live server)")
    p.set_defaults(func=run)
    return p


# ------------------------------------------------------------------------------ input


def _three_numbers(option: str, values: Sequence[str], names: str) -> np.ndarray:
    if len(values) != 3:
        raise UsageError(f"{option} expects 3 values ({names}); got {len(values)}: "
                         + " ".join(values))
    out = []
    for text in values:
        try:
            number = float(text)
        except ValueError:
            raise UsageError(f"{option}: {shown(text)} is not a number") from None
        if not math.isfinite(number):
            raise UsageError(f"{option}: {shown(text)} is not a finite number")
        out.append(number)
    return np.array(out)


def _check_args(args: argparse.Namespace) -> None:
    given = [opt for opt, value in (("--pose", args.pose), ("--task", args.task),
                                    ("--trajectory", args.trajectory)) if value is not None]
    if len(given) > 1:
        raise UsageError(f"give one of --pose, --task, --trajectory; got {' and '.join(given)}")
    if args.trajectory is None and (args.speed is not None or args.fps is not None):
        raise UsageError("--speed and --fps apply to --trajectory only")
    if args.force and args.html is None:
        raise UsageError("--force applies to --html (overwrite the output file)")
    if args.html is not None and args.host != LOOPBACK:
        raise UsageError("--host applies to the live viewer, not to --html")


# ------------------------------------------------------------------------------ run


def run(args: argparse.Namespace) -> None:
    """Run ``psp3 view``: validate everything, then show, export or serve."""
    from ..robot import Psp3
    from ..viz.viewer import Psp3Viewer

    _check_args(args)
    robot = Psp3(cli_params(args.param))
    robot.built(args.cut)
    html = outputs({"--trajectory": args.trajectory}, {"--html": args.html}, args.force,
                   suffixes={"--html": (".html", ".htm")})["--html"]

    traj, a, forces = None, None, None
    if args.trajectory is not None:
        traj = load_trajectory(args.trajectory, robot.params, None)
        robot.configuration(traj.a, args.cut)  # outside the workspace: the error names the sample
        if args.show_forces:
            forces = noc.inverse_dynamics(robot.chain(args.cut), traj.a, traj.da, traj.dda)
        what = (f"trajectory {traj.name}, {traj.duration:g} s at {args.speed or 1.0:g}x real "
                "time")
    else:
        if args.pose is not None:
            a = _three_numbers("--pose", args.pose, "A1 A2 A3 [m]")
        elif args.task is not None:
            z, theta, phi = _three_numbers("--task", args.task, "Z [m] THETA PHI [deg]")
            a = robot.inverse_kinematics(z, math.radians(theta), math.radians(phi)).a
        else:
            a = np.array(robot.params.home_a, dtype=float)
        robot.configuration(a, args.cut)  # WorkspaceError before a server starts
        if args.show_forces:
            zero = np.zeros(3)
            forces = noc.inverse_dynamics(robot.chain(args.cut), a, zero, zero)
        what = "pose a = [" + ", ".join(f"{v:.4f}" for v in a) + "] m"

    host = args.host.strip()
    if html is None and host not in (LOOPBACK, "localhost", "::1"):
        print(f"psp3 view: warning: the viewer listens on {short(host)}: anyone who can reach "
              "this machine on that interface can open it", file=sys.stderr)
    with Psp3Viewer(robot, args.cut, host=host) as viewer:
        if traj is not None:
            frames = viewer.animate(traj, speed=args.speed or 1.0, fps=args.fps or 30.0,
                                    forces=forces, show_frames=args.show_frames)
            what += f", {frames} frames"
        else:
            viewer.display(a, forces=forces, show_frames=args.show_frames)
        if html is not None:
            viewer.export_html(html, overwrite=args.force)
            print(f"wrote {short(html)} ({what})")
            return
        with terminate_as_interrupt(KeyboardInterrupt):
            viewer.serve(what, browser=not args.no_browser)


