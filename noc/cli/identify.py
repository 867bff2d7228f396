"""``noc identify``: the base parameters of any chain from measured positions and forces.

The data file is a CSV with the columns ``t`` [s], one per actuated joint named after it [m or
rad], ``tau_<joint>`` per actuated joint [N or N m] (the columns ``noc inverse-dynamics``
writes), and optionally all of ``d<joint>``, ``dd<joint>`` (used as given; else the
derivatives come from a smoothing spline of the positions, :func:`noc.identify`). The command
prints the base parameters with their standard deviations and nominal values, the fit's
residual, the consistent set fitted in the data's metric, the held-out prediction RMS of the
base, consistent and nominal models (k-fold over time blocks) and a warning when the
excitation is weak; it writes a model file (:mod:`noc.cli._model`) that
``noc inverse-dynamics --model`` reads.
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

import noc

from ._common import UsageError, add_robot, inputs, joint_unit, load_robot, parse_q_guess, warn
from ._model import write_model
from ._trajectory import read_trajectory
from .inverse_dynamics import assembly_line
from .output import check_distinct, check_writable, short
from .resources import check_memory

__all__ = ["register", "run"]

#: Memory per sample and actuated joint of a run [bytes]: the regressor's base columns (b
#: doubles per joint, b <= 10 per body), the derivatives and the fit's copies; the estimate
#: takes 4 kB per joint (a chain of up to 40 base parameters per joint).
BYTES_PER_SAMPLE = 4_000


def _lam(text: str | None) -> float | None:
    if text is None or text == "gcv":
        return None
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value >= 0.0):
        raise UsageError(f"--smoothing expects a number >= 0 or 'gcv'; got {text!r}")
    return value


def _count(text: str) -> int:
    word = text.strip()
    value = int(word) if word.isdigit() else -1
    if value != 0 and value < 2:
        raise argparse.ArgumentTypeError(f"{text[:40]!r}: expected 0 or an integer >= 2")
    return value


_count.__name__ = "folds"


def _nonneg(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and 0.0 <= value <= 1e6):
        raise argparse.ArgumentTypeError(f"{text[:40]!r}: expected a number in [0, 1e6]")
    return value


_nonneg.__name__ = "number"


def register(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the command's parser."""
    p = sub.add_parser("identify", help="the base parameters [SI] from measured positions and "
                       "forces, a consistent model, its held-out validation; writes a model "
                       "file for noc inverse-dynamics --model")
    add_robot(p)
    p.add_argument("--data", metavar="FILE.csv", required=True,
                   help="columns t [s], one per actuated joint [m or rad], tau_<joint> [N or "
                        "N m], optionally all of d<joint>, dd<joint>")
    p.add_argument("--output", "-o", metavar="MODEL.json", required=True,
                   help="the model file to write")
    p.add_argument("--friction", action="store_true",
                   help="identify viscous and Coulomb friction of the actuated joints too")
    p.add_argument("--smoothing", metavar="LAM|gcv",
                   help="without derivative columns: the smoothing spline's lam >= 0, or 'gcv' "
                        "(default)")
    p.add_argument("--reversal-window", type=_nonneg, metavar="S",
                   help="time left out on each side of a velocity reversal [s] (default 0.03 "
                        "with --friction and spline derivatives, else 0)")
    p.add_argument("--folds", type=_count, default=5, metavar="K",
                   help="time blocks of the held-out validation, >= 2, or 0 to skip (default 5)")
    p.add_argument("--prior", type=_nonneg, default=None, metavar="MU",
                   help="weight of the consistent set's pull toward the robot file's inertias "
                        "(default 0.01; 0 for none)")
    p.add_argument("--force", action="store_true", help="replace an existing output")
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> None:
    """Run ``noc identify``."""
    out = check_writable(args.output, args.force)
    check_distinct({**inputs(args), "--data": args.data}, {"--output": out})
    if not str(out).endswith(".json"):
        raise UsageError(f"--output {short(out)}: a model file ends in .json")
    chain = load_robot(args)
    q_guess = parse_q_guess(args.q_guess, chain)
    joints = list(chain.actuated)
    per_sample = BYTES_PER_SAMPLE * max(1, chain.na)
    data = read_trajectory(args.data, joints, extra=[f"tau_{j}" for j in joints],
                           before=lambda rows: check_memory(rows, per_sample, "samples"))
    tau = np.column_stack([data.extra[f"tau_{j}"] for j in joints])
    lam = _lam(args.smoothing)
    if args.smoothing is not None and data.given:
        raise UsageError("--smoothing applies to data without the derivative columns (the "
                         "file has them, used as given)")
    options = dict(t=data.t, dqa=data.dqa if data.given else None,
                   ddqa=data.ddqa if data.given else None, friction=args.friction,
                   smoothing=lam, reversal_window=args.reversal_window, q_guess=q_guess)
    prior = noc.identification.consistent.PRIOR if args.prior is None else args.prior
    ident, validation, note = noc.identification.identify_and_validate(
        chain, data.qa, tau, folds=args.folds, prior=prior, **options)
    if note:
        print(f"noc identify: note: {note}", file=sys.stderr)
    consistent = ident.consistent(prior=prior)
    units = [joint_unit(chain.model, j) for j in joints]
    print(f"Identification from {short(args.data)}: {len(data.t)} samples over "
          f"{data.t[-1] - data.t[0]:.6g} s, {ident.samples} used; derivatives "
          + ("as given" if data.given else "from a smoothing spline")
          + (", friction" if args.friction else ""))
    print(assembly_line(chain, noc.assemble(chain, data.qa[0], q_guess), float(data.t[0]),
                        q_guess))
    print("")
    nominal = ident.base.base(noc.parameters(chain, friction=noc.Friction() if args.friction
                                             else None))
    width = min(46, max(len(n) for n in ident.base.names))
    print(f"{'base parameter':<{width}s} {'estimate':>12s} {'std':>10s} {'nominal':>12s}")
    for name, est, std, nom in zip(ident.base.names, ident.estimate, ident.std, nominal,
                                   strict=True):
        label = name if len(name) <= width else name[:width - 3] + "..."
        print(f"{label:<{width}s} {est:12.6g} {std:10.3g} {nom:12.6g}")
    print("")
    print("fit RMS residual: " + ", ".join(f"{j} {v:.4g} {u}" for j, v, u in
                                           zip(joints, ident.rms, units, strict=True)))
    print(f"{ident.base.rank} base parameters, condition number of the weighted regressor "
          f"{ident.condition:.4g}")
    match = "every base value matched within 3 std" if consistent.ok else \
        f"NOT matched within 3 std: {', '.join(consistent.mismatched)}"
    print(f"consistent standard set fitted in the data's metric (prior weight {prior:g}): "
          f"{match}; distance to the base estimate {consistent.distance:.3g} (Mahalanobis)")
    if validation is not None:
        print("")
        print(f"held-out validation ({validation.folds} time blocks, each predicted by the "
              "models fitted on the others):")
        print(validation.table(joints, "N or N m" if len(set(units)) > 1 else units[0]))
    written = write_model(out, ident, consistent, args.urdf or args.mjcf, overwrite=args.force)
    print("")
    print(f"wrote {short(written)}")
    sys.stdout.flush()
    weak = ident.weak_excitation()
    if weak is not None:
        warn(args.command, f"{weak}; record a motion with more amplitude, speed and "
             "acceleration, and other poses, and identify again")
