"""``psp3 params``: every robot parameter with its unit, default and valid range."""

from __future__ import annotations

import argparse

import numpy as np

from ..model import ANGLE_FIELDS, PARAMETER_INFO, Psp3Params

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the command to the ``psp3`` parser's subcommands; returns its parser."""
    par = sub.add_parser("params", help="list the robot parameters with units, defaults and "
                         "valid ranges", description="List every robot parameter that --param "
                         "NAME=VALUE accepts, with its unit, the seed robot's value and the "
                         "valid range. Angles are in degrees on the command line.")
    par.set_defaults(func=run)
    return par


def run(args: argparse.Namespace) -> None:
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
