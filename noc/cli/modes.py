"""``noc modes``: the assembly modes of a chain at given actuated coordinates, as a table.

The modes are :func:`noc.assembly_modes`'s: the reference pose's first (the one every other
command uses without ``--q-guess``), then the others by their distance from it. Each row gives
the mode's signature (the sign of det Phi_u), its distance from the reference pose, the
condition number of Phi_u and its configuration, in the order of the configuration names that
``noc info`` prints: any row can be given to ``--q-guess`` as it is.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

import noc

from ._common import UsageError, add_robot, configuration_names, load_robot, number
from .output import short

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the command's parser."""
    p = sub.add_parser("modes", help="the assembly modes (distinct closed configurations) at "
                       "given actuated coordinates, the reference pose's first")
    add_robot(p, q_guess=False)
    p.add_argument("--qa", metavar="A1,A2,...", required=True,
                   help="the actuated coordinates, one per actuated joint in the order of "
                        "--actuated / 'noc info' [m, rad]; write --qa=-0.5,... when the first "
                        "value is negative")
    p.add_argument("--starts", type=int, default=64,
                   help="seeded starts of the search (default 64)")
    p.set_defaults(func=run)
    return p


def parse_qa(text: str, chain: noc.ClosedChain) -> np.ndarray:
    """The ``--qa`` values (na,), else :class:`UsageError` naming the actuated joints."""
    words = [w.strip() for w in text.split(",")]
    if len(words) != chain.na:
        raise UsageError(f"--qa has {len(words)} values; give one per actuated joint "
                         f"({chain.na}: {short(', '.join(chain.actuated), 200)})")
    return np.array([number(w, f"--qa value {k + 1}") for k, w in enumerate(words)])


def run(args: argparse.Namespace) -> None:
    """Run ``noc modes``."""
    if not 1 <= args.starts <= 10_000:
        raise UsageError(f"--starts {args.starts}: give a number of starts from 1 to 10000")
    chain = load_robot(args)
    qa = parse_qa(args.qa, chain)
    modes = noc.assembly_modes(chain, qa, starts=args.starts)
    print(f"assembly modes at qa = ({', '.join(f'{v:.6g}' for v in qa)}): {len(modes)} found "
          f"from {args.starts} starts")
    if not modes:
        raise UsageError("the loops close nowhere at --qa: it is outside the workspace")
    names = configuration_names(chain.model)
    print(f"  {'mode':>4}  {'sign':>4}  {'distance':>10}  {'cond(Phi_u)':>11}  configuration "
          f"({', '.join(names)})")
    for k, m in enumerate(modes):
        sign = {1: "+", -1: "-"}.get(m.signature, "0")
        cond = "inf" if not math.isfinite(m.condition_number) else f"{m.condition_number:.3g}"
        label = f"{k + 1}" + ("*" if m.reference else "")
        print(f"  {label:>4}  {sign:>4}  {m.distance:10.6g}  {cond:>11}  "
              + ",".join(f"{v:.10g}" for v in m.q))
    if not modes[0].reference:
        print("* none: the reference pose's mode could not be continued to --qa")
    else:
        print("* the reference pose's mode, used without --q-guess; give a row as --q-guess "
              "to use another")
