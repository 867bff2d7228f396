"""``psp3 urdf``: the URDF of a cut for custom parameters."""

from __future__ import annotations

import argparse

from .._io import short, write_atomic
from ..model import CUTS, Psp3Params
from ._common import outputs, param_option
from ._common import params as cli_params

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the command to the ``psp3`` parser's subcommands; returns its parser."""
    urdf = sub.add_parser("urdf", help="write the URDF for custom parameters",
                          description="Write the URDF of a cut for the seed parameters with "
                          "overrides. Parameters: " + ", ".join(["rail_radius",
                                                                 *Psp3Params.field_names()])
                          + " (see psp3 params for units and ranges)")
    urdf.add_argument("--output", "-o", required=True, help="URDF file to write")
    urdf.add_argument("--cut", choices=CUTS, default="spherical",
                      help="which tree to write (default spherical)")
    param_option(urdf, "parameter override (repeatable); vectors as comma lists, angles "
                      "in degrees")
    urdf.add_argument("--force", action="store_true", help="overwrite an existing file")
    urdf.set_defaults(func=run)
    return urdf


def run(args: argparse.Namespace) -> None:
    """Write the URDF of a cut for custom parameters."""
    from ..model._urdf import urdf_string

    params = cli_params(args.param)
    path = outputs({}, {"--output": args.output}, args.force)["--output"]
    text = urdf_string(params, args.cut)
    write_atomic(path, lambda tmp: tmp.write_text(text), overwrite=args.force)
    print(f"wrote {short(path)} ({args.cut} cut)")
