"""The printed table of an identification: base parameters against the nominal robot.

One row per base parameter: its name (a readable combination of standard parameters), the
estimate, its standard deviation, the nominal value (the same combination of the nominal
robot's parameters, zero friction), and the deviation in standard deviations. Then the fit's
RMS residual force per leg [N], the samples and the condition number.
"""

from __future__ import annotations

import numpy as np

import noc

__all__ = ["nominal_base", "table"]

#: The widest name printed whole; longer names are cut with "...".
NAME_WIDTH = 46


def nominal_base(chain: noc.ClosedChain, base: noc.BaseParameters) -> np.ndarray:
    """The base parameters of the chain's own (nominal) inertias, friction zero, (b,)."""
    friction = noc.Friction() if len(base.standard_names) > len(noc.parameter_names(chain)) \
        else None
    return base.base(noc.parameters(chain, friction=friction))


def _name(text: str) -> str:
    return text if len(text) <= NAME_WIDTH else text[:NAME_WIDTH - 3] + "..."


def table(ident: noc.Identification, nominal: np.ndarray) -> str:
    """The table of base parameters and the fit's RMS (see the module docstring).

    Args:
        ident: the identification.
        nominal: the nominal base parameters, (b,) (:func:`nominal_base`).

    Returns:
        the lines of the table, joined.
    """
    base = ident.base
    lines = [f"{'base parameter':<{NAME_WIDTH}s} {'estimate':>12s} {'std':>10s} "
             f"{'nominal':>12s} {'dev/std':>8s}"]
    for name, est, std, nom in zip(base.names, ident.estimate, ident.std, nominal,
                                   strict=True):
        dev = (est - nom) / std if std > 0 else np.inf
        lines.append(f"{_name(name):<{NAME_WIDTH}s} {est:12.6g} {std:10.3g} {nom:12.6g} "
                     f"{dev:8.2f}")
    if base.unidentifiable:
        lines.append(f"not identifiable (enter no base parameter): {len(base.unidentifiable)} "
                     "standard parameters")
    lines.append("")
    lines.append(f"{'':<24s}" + "".join(f"{f'leg {i + 1}':>12s}" for i in range(len(ident.rms))))
    lines.append(f"{'fit RMS residual [N]':<24s}" + "".join(f"{v:12.4g}" for v in ident.rms))
    lines.append(f"{'residual std sigma [N]':<24s}" + "".join(f"{v:12.4g}"
                                                               for v in ident.sigma))
    lines.append(f"{ident.samples} samples, {base.rank} base parameters, condition number of "
                 f"the weighted regressor {ident.condition:.4g}")
    return "\n".join(lines)
