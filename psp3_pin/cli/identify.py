"""``psp3 identify``: the base parameters of the robot from measured positions and forces."""

from __future__ import annotations

import argparse
import sys

import numpy as np

from .._io import short
from ..model import CUTS
from ._common import number, outputs
from ._common import params as cli_params
from ._forces import smoothing

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the command to the ``psp3`` parser's subcommands; returns its parser."""
    ide = sub.add_parser("identify", help="identify the base parameters from measurements",
                         description="Identify the robot's base inertial parameters (and with "
                         "--friction the rails' viscous and Coulomb friction) from a CSV of "
                         "measurements: columns t, a1..a3, tau1..tau3 [s, m, N], optionally "
                         "all of da1..3, dda1..3 [m/s, m/s^2] (else the derivatives come from a "
                         "smoothing spline of the positions). Weighted least squares (two "
                         "passes, weights from each leg's residual); prints each base "
                         "parameter's estimate, standard deviation and nominal value and the "
                         "fit's RMS per leg, a warning when the excitation is weak, and the "
                         "held-out prediction RMS of the base estimate, the consistent model "
                         "and the nominal model (k-fold over time blocks); writes a model file "
                         "(the base parameters with their information matrix, a physically "
                         "consistent standard set fitted in the data's metric, the identified "
                         "ranges) that psp3 inverse-dynamics --model reads.")
    ide.add_argument("--data", "-d", required=True, help="CSV of measurements")
    ide.add_argument("--output", "-o", required=True, help="model file to write (.json)")
    ide.add_argument("--friction", action="store_true",
                     help="identify viscous and Coulomb friction of the three rails too")
    ide.add_argument("--smoothing", metavar="LAM|gcv",
                     help="without derivative columns: the smoothing spline's lam >= 0, or "
                     "'gcv' (default) to choose it by generalized cross-validation")
    ide.add_argument("--reversal-window", type=number(0.0, 10.0, unit="s"), metavar="S",
                     help="time left out of the fit on each side of a rail's velocity reversal "
                     "[s], in [0, 10] (default 0.03 with --friction and spline derivatives, "
                     "where Coulomb friction's jump of the acceleration biases the spline; "
                     "else 0)")
    ide.add_argument("--cut", choices=CUTS, default="floating",
                     help="the chain whose standard parameters are identified (default "
                     "floating: sliders, collars and platform only)")
    ide.add_argument("--folds", type=_folds, default=5, metavar="K",
                     help="time blocks of the held-out validation, an integer >= 2, or 0 to "
                     "skip it (default 5)")
    ide.add_argument("--prior", type=number(0.0, 1e6), default=None, metavar="MU",
                     help="weight of the consistent set's pull toward the nominal robot, for "
                     "the directions the data leave open (default 0.01; 0 for none)")
    ide.add_argument("--param", action="append", metavar="NAME=VALUE",
                     help="robot parameter override of the nominal robot (repeatable)")
    ide.add_argument("--force", action="store_true", help="overwrite an existing output file")
    ide.set_defaults(func=run)
    return ide


def _folds(text: str) -> int:
    word = text.strip()
    value = int(word) if word.isdigit() else -1
    if value != 0 and value < 2:
        raise argparse.ArgumentTypeError(f"{text[:40]!r}: expected 0 or an integer >= 2")
    return value


_folds.__name__ = "folds"  # argparse names the type in its messages

def run(args: argparse.Namespace) -> None:
    """Identify, print the table, write the model file."""
    import noc

    from ..identification import read_measurements
    from ..identification.model_file import write_model
    from ..identification.table import nominal_base, table
    from ..robot import Psp3

    params = cli_params(args.param)
    paths = outputs({"--data": args.data}, {"--output": args.output}, args.force,
                    suffixes={"--output": (".json",)})
    lam = smoothing(args.smoothing)
    data = read_measurements(args.data)
    if lam is not None and data.da is not None:
        from ..errors import UsageError

        raise UsageError("--smoothing applies to data without the derivative columns (the "
                         "file has da1..3, dda1..3, used as given)")
    robot = Psp3(params)
    chain = robot.chain(args.cut)
    options = dict(t=data.t, dqa=data.da, ddqa=data.dda, friction=args.friction,
                   smoothing=lam, reversal_window=args.reversal_window)
    prior = noc.identification.consistent.PRIOR if args.prior is None else args.prior
    ident, validation, note = noc.identification.identify_and_validate(
        chain, data.a, data.tau, folds=args.folds, prior=prior, **options)
    if note:
        print(f"psp3 identify: note: {note}", file=sys.stderr)
    consistent = ident.consistent(prior=prior)
    derivatives = "as given" if data.da is not None else (
        "from a smoothing spline (" + ("GCV" if lam in (None, "gcv") else f"lam {lam:g}") + ")")
    print(f"Identification from {short(args.data)}: {len(data.t)} samples over "
          f"{data.t[-1] - data.t[0]:.6g} s, {args.cut} cut"
          + (", friction" if args.friction else "") + f"; derivatives {derivatives}")
    window = args.reversal_window
    if window is None:
        window = noc.identification.REVERSAL_WINDOW if args.friction and data.da is None else 0.0
    left_out = (["the first and last 10 % of the time (the spline's end effects)"]
                if data.da is None else [])
    if window > 0:
        left_out.append(f"{window * 1e3:g} ms on each side of every velocity reversal "
                        "(--reversal-window)")
    if left_out:
        print(f"left out of the fit: {'; '.join(left_out)}: {len(data.t) - ident.samples} "
              "samples")
    print("")
    print(table(ident, nominal_base(chain, ident.base)))
    err = float(abs(consistent.base_error).max()) if len(consistent.base_error) else 0.0
    match = ("every base value matched within its tolerance (3 std)" if consistent.ok else
             f"NOT matched within 3 std: {', '.join(consistent.mismatched)} (the set is the "
             "nearest consistent one)")
    print(f"consistent standard set (positive masses and inertias, triangle inequality), "
          f"fitted in the data's metric (prior weight {prior:g}): largest base error "
          f"{err:.3g}; {match}; distance to the base estimate {consistent.distance:.3g} "
          f"(Mahalanobis, {ident.base.rank} base parameters)")
    if validation is not None:
        print("")
        print(f"held-out validation ({validation.folds} time blocks, each predicted by the "
              "models fitted on the others):")
        print(validation.table(["leg 1", "leg 2", "leg 3"]))
        best = ("base", "consistent", "nominal")[int(np.argmin(validation.rms.mean(axis=1)))]
        print(f"best on held-out data: the {best} model")
    weak = ident.weak_excitation()
    written = write_model(paths["--output"], ident, consistent, params, args.cut,
                          overwrite=args.force)
    print("")
    print(f"wrote {short(written)}")
    if weak is not None:
        print(f"psp3 identify: warning: {weak}; record an optimised excitation (psp3 excite) "
              "and identify again", file=sys.stderr)
