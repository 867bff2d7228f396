"""The ``psp3`` command line: one module per command, the parser and ``main`` here.

Every command prints what it did; every error is one line on stderr that says what is wrong and
what to do, with exit status 2 (``--debug`` shows the traceback); a failed check is status 1.
Outputs are written to a temporary file and renamed, and an existing file is only replaced with
``--force`` (the rules are in :mod:`psp3_pin.cli._common` and :mod:`psp3_pin._io`).

Each command module has ``register(subparsers)``, which adds its parser, and ``run(args)``.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

import noc
from noc.errors import one_line

from .. import __version__
from .._io import short
from ..errors import InvalidParameter
from . import (
    campaign,
    demo,
    excite,
    identify,
    inverse_dynamics,
    kinematics,
    optimise,
    params,
    simulate,
    sweep,
    urdf,
    view,
    workspace,
)
from ._common import CheckFailed, Terminated, add_common, terminate_as_interrupt

__all__ = ["CheckFailed", "get_argument_parser", "main"]

#: The command modules, in the order of ``psp3 --help``.
COMMANDS = (demo, inverse_dynamics, kinematics, workspace, urdf, params, simulate, view, optimise,
            excite, identify, sweep, campaign)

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
  psp3 excite --output excite.csv             an exciting trajectory for identification
  psp3 identify --data measured.csv --friction --output model.json
  psp3 inverse-dynamics --trajectory excite.csv --model model.json -o f.csv
  psp3 sweep --config examples/sweep.toml --output sweep-out      designs on a Dask cluster
  psp3 campaign --config examples/campaign.toml --output camp-out  Monte Carlo of control
"""


class _ArgumentError(Exception):
    """A usage error found by argparse (reported as one line, status 2)."""


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line with a hint to ``--help`` (not two lines)."""

    def error(self, message: str):  # noqa: D102 (argparse's hook)
        raise _ArgumentError(f"{message} (see {self.prog} --help)")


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
    for module in COMMANDS:
        add_common(module.register(sub))
    parser.commands = tuple(sub.choices)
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
        command = next((w for w in words if w in parser.commands), None)
        print(f"psp3{' ' + command if command else ''}: error: {one_line(str(exc))}",
              file=sys.stderr)
        return 2
    if args.command is None:
        parser.print_help()
        return 2
    debug = getattr(args, "debug", False)
    try:
        with terminate_as_interrupt():
            args.func(args)
    except CheckFailed as exc:
        print(f"psp3 {args.command}: error: {one_line(str(exc))}", file=sys.stderr)
        return 1
    except (noc.NocError, InvalidParameter, OSError) as exc:
        if debug:
            raise
        text = str(exc) if not isinstance(exc, OSError) or isinstance(exc, noc.NocError) \
            else f"{exc.strerror or exc} ({short(exc.filename or '')})"
        print(f"psp3 {args.command}: error: {one_line(text)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"psp3 {args.command}: interrupted", file=sys.stderr)
        return 130
    except Terminated:
        print(f"psp3 {args.command}: terminated", file=sys.stderr)
        return 143
    return 0




if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
