"""The ``noc`` command line: the NOC dynamics of any robot given as files.

::

    noc info ROBOT
    noc inverse-dynamics ROBOT --trajectory motion.csv --output forces.csv|- [--q-guess Q]
                         [--model model.json] [--no-check] [--force] [--quiet]
    noc identify ROBOT --data log.csv --output model.json [--friction] [--smoothing LAM|gcv]
                 [--reversal-window S] [--folds K] [--prior MU] [--q-guess Q] [--force]
    noc view ROBOT [--trajectory motion.csv] [--q-guess Q] [--html OUT [--force]]
             [--no-browser] [--host ADDRESS]
    noc modes ROBOT --qa A1,A2,... [--starts N]

    ROBOT:  --urdf FILE [--closures FILE.yaml] [--onshape-kind point|frame] [--actuated J,J]
         |  --mjcf FILE [--actuated J,J]

One module per command, each with ``register(subparsers)`` and ``run(args)``; the shared
rules are in :mod:`noc.cli._common`. The output files and the signals follow one mechanism,
shared with the ``psp3`` command: :mod:`noc.cli.output` (regular files only, never an input,
replaced only with ``--force``, written to a temporary file and renamed, with the umask's
mode), :mod:`noc.cli.signals` (SIGTERM and SIGHUP unwind like Ctrl-C), and
:mod:`noc.cli.resources` (progress bars, memory estimates).

Errors are one line on stderr, ``noc <command>: error: ...``, exit status 2 (``--debug``
shows the traceback); a failed check is status 1, Ctrl-C 130, SIGTERM or SIGHUP 143.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

import noc
from noc.errors import one_line

from . import identify, info, inverse_dynamics, modes, view
from ._common import CheckFailed, Parser, UsageError, joint_unit
from .output import short
from .signals import INTERRUPTED, TERMINATED, Terminated, terminate_as_interrupt

# UsageError and CheckFailed stay importable from here (noc.cli.UsageError), but are not
# listed: psp3_pin has errors of the same names, and the API pages would then have two
# targets for one short name.
__all__ = ["get_argument_parser", "joint_unit", "main"]

#: The command modules, in the order of ``noc --help``.
COMMANDS = (info, inverse_dynamics, identify, view, modes)


def get_argument_parser() -> argparse.ArgumentParser:
    """The parser of the ``noc`` command."""
    parser = Parser(prog="noc", description="Closed-chain dynamics of any robot by the "
                    "Natural Orthogonal Complement, on Pinocchio.")
    parser.add_argument("--debug", action="store_true", help="show the traceback on errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    for module in COMMANDS:
        module.register(sub)
    parser.commands = tuple(sub.choices)
    return parser


def _message(exc: BaseException) -> str:
    text = str(exc) if isinstance(exc, noc.NocError) or not isinstance(exc, OSError) else \
        f"{exc.strerror or exc} ({short(exc.filename or '')})"
    return one_line(text)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``noc`` command; returns the exit status.

    0 on success; 1 when a check failed; 2 on an error (one line on stderr; ``--debug``
    raises it instead); 130 after Ctrl-C and 143 after SIGTERM or SIGHUP (temporary files
    removed either way); 141 when the standard output was closed early (a pipe into
    ``head``).
    """
    parser = get_argument_parser()
    words = list(sys.argv[1:] if argv is None else argv)
    command = next((w for w in words if w in parser.commands), None)
    prog = f"noc{' ' + command if command else ''}"
    try:
        args = parser.parse_args(words)
    except UsageError as exc:
        print(f"{prog}: error: {_message(exc)}", file=sys.stderr)
        return 2
    if args.command is None:
        parser.print_help()
        return 2
    try:
        with terminate_as_interrupt():
            args.func(args)
            sys.stdout.flush()
    except BrokenPipeError:  # the reader went away (e.g. | head): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except CheckFailed as exc:
        print(f"{prog}: error: {_message(exc)}", file=sys.stderr)
        return 1
    except (noc.NocError, OSError) as exc:
        if getattr(args, "debug", False):
            raise
        print(f"{prog}: error: {_message(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return INTERRUPTED
    except Terminated:
        print(f"{prog}: terminated", file=sys.stderr)
        return TERMINATED
    return 0
