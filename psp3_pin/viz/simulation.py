"""Plots of a simulation: tracking error and the energy balance (matplotlib, headless).

Like :mod:`psp3_pin.viz.plots`, each function takes plain arrays and returns a Figure; write it with
:func:`psp3_pin.viz.plots.save`.
"""

from __future__ import annotations

import math

import numpy as np

from .plots import _legend_above, _plain_ticks, _pyplot, _series, _time

__all__ = ["simulation_figure"]

#: Smallest error drawn on the log scale [m] (an exact zero has no logarithm).
ERROR_FLOOR = 1e-16

_PREFIXES = {-24: "y", -21: "z", -18: "a", -15: "f", -12: "p", -9: "n", -6: "\u00b5", -3: "m",
             0: "", 3: "k", 6: "M", 9: "G"}


def _si_scale(values: np.ndarray) -> tuple[float, str]:
    """A power of 1000 and its SI prefix that bring max |values| into [1, 1000)."""
    peak = float(np.max(np.abs(values))) if values.size else 0.0
    if not peak > 0.0:
        return 1.0, ""
    exponent = min(max(3 * math.floor(math.log10(peak) / 3), -24), 9)
    return 10.0 ** exponent, _PREFIXES[exponent]


def simulation_figure(t: np.ndarray, error: np.ndarray, energy: np.ndarray, work: np.ndarray,
                      *, dissipated: np.ndarray | None = None, title: str = ""):
    """Tracking error of each leg (log scale) and the energy balance against time.

    Args:
        t: time, (N,) [s].
        error: tracking error a - a_ref of each actuated joint, (N, 3) [m]; its magnitude is
            drawn on a log scale (floored at :data:`ERROR_FLOOR`).
        energy: total (kinetic + potential) energy, (N,) [J].
        work: actuator work from t[0], (N,) [J].
        dissipated: energy taken by friction from t[0], (N,) [J]; default none.
        title: figure title.

    Returns:
        the matplotlib Figure: tracking error [m] on top; below, on the left axis, the change
        of energy E(t) - E(t0) with the net work W - D [J] (the two coincide), and on the
        right axis their difference W - D - (E - E0), in the SI multiple of the joule named in
        its label (e.g. [pJ]) so that no offset or multiplier floats above the axis. Legends
        sit above their panels, outside the data.

    Raises:
        InvalidParameter: an array does not have the shape above (N rows like ``t``) or is
            not finite.
    """
    t = _time(t)
    n = len(t)
    error = _series("error", error, n, np.shape(error)[1] if np.ndim(error) == 2 else 3)
    energy = _series("energy", energy, n, None)
    work = _series("work", work, n, None)
    delta = energy - float(energy[0])
    net = work - (0.0 if dissipated is None else _series("dissipated", dissipated, n, None))
    residual = net - delta
    scale, prefix = _si_scale(residual)
    plt = _pyplot()
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6.8), sharex=True, constrained_layout=True)
    for i in range(error.shape[1]):
        ax1.semilogy(t, np.maximum(np.abs(error[:, i]), ERROR_FLOOR), label=f"|a{i + 1} - ref|")
    ax1.set_ylabel("tracking error |a - a_ref| [m]")
    _legend_above(ax1)
    ax2.plot(t, delta, label="E(t) - E(0)", color="C0")
    ax2.plot(t, net, "--", label="actuator work W" if dissipated is None
             else "work - dissipated W - D", color="C1")
    ax2.set_ylabel("energy change, work [J]")
    ax2.set_xlabel("time [s]")
    ax3 = ax2.twinx()
    ax3.plot(t, residual / scale, ":", color="C3",
             label=f"balance residual (right axis, {prefix}J)")
    ax3.set_ylabel(f"balance residual {'W - D' if dissipated is not None else 'W'} - "
                   f"(E - E0) [{prefix}J]", color="C3")
    ax3.tick_params(axis="y", colors="C3")
    for ax in (ax1, ax2, ax3):
        _plain_ticks(ax)
    lines = ax2.get_legend_handles_labels()
    more = ax3.get_legend_handles_labels()
    _legend_above(ax2, lines[0] + more[0], lines[1] + more[1])
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.3)
    fig.suptitle(title or "Forward simulation: tracking error and energy balance")
    return fig
