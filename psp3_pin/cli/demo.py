"""``psp3 demo``: the paper's numerical example (Tables 1-3, Figure 3), with its checks."""

from __future__ import annotations

import argparse
from pathlib import Path

from .._io import short
from ..errors import UsageError
from ..model import Psp3Params
from ._common import outputs
from ._forces import add_dynamics_options, run_and_write

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the command to the ``psp3`` parser's subcommands; returns its parser."""
    demo = sub.add_parser("demo", help="the paper's numerical example (Tables 1-3, Figure 3)",
                          description="Run the paper's example: the seed robot (Tables 1-2) on "
                          "the Table 3 motion, read as centimetre displacements of the "
                          "actuators from home over 2 s. Prints peak/RMS forces and the checks; "
                          "writes forces.csv, forces.png and parasitic.png.")
    demo.add_argument("--output", "-o", default="psp3-demo",
                      help="output directory (default ./psp3-demo)")
    add_dynamics_options(demo)
    demo.set_defaults(func=run)
    return demo


def run(args: argparse.Namespace) -> None:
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
        # made when run_and_write asks for it, once it has set --cut's default
        run_and_write(args, "seed", params, None, *paths.values(),
                      title_of=lambda traj: "The paper's example: Table 3 motion (cm from "
                      f"home), seed robot, {args.cut} cut")
    except BaseException:
        if made and out.is_dir() and not any(out.iterdir()):
            out.rmdir()  # leave no empty directory behind a failed run
        raise
