"""``psp3 kinematics``: the closed-form direct and inverse kinematics, parasitic motion included."""

from __future__ import annotations

import argparse
import math

import numpy as np

from ._common import ANGLE, LENGTH, param_option
from ._common import params as cli_params

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the command to the ``psp3`` parser's subcommands; returns its parser."""
    kin = sub.add_parser("kinematics", help="closed-form direct / inverse kinematics",
                         description="Closed-form kinematics; prints the pose including the "
                         "parasitic motion (x, y, lambda).")
    param_option(kin)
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
    kin.set_defaults(func=run)
    return kin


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


def run(args: argparse.Namespace) -> None:
    """Closed-form direct and inverse kinematics."""
    from ..robot import Psp3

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
