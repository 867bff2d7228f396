"""Plots of a simulation: tracking error and the energy balance (matplotlib, headless).

Like :mod:`psp3_pin.plots`, each function takes plain arrays and returns a Figure; write it with
:func:`psp3_pin.plots.save`.
"""

from __future__ import annotations

import numpy as np

from .plots import _pyplot

__all__ = ["simulation_figure"]

#: Smallest error drawn on the log scale [m] (an exact zero has no logarithm).
ERROR_FLOOR = 1e-16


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
        the matplotlib Figure: tracking error on top; below, the change of energy
        E(t) - E(t0) with the net work W - D (the two coincide), and their difference on a
        second axis.
    """
    plt = _pyplot()
    t = np.asarray(t, dtype=float)
    error = np.asarray(error, dtype=float)
    delta = np.asarray(energy, dtype=float) - float(energy[0])
    net = np.asarray(work, dtype=float) - (0.0 if dissipated is None
                                           else np.asarray(dissipated, dtype=float))
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6.2), sharex=True, constrained_layout=True)
    for i in range(error.shape[1]):
        ax1.semilogy(t, np.maximum(np.abs(error[:, i]), ERROR_FLOOR), label=f"|a{i + 1} - ref|")
    ax1.set_ylabel("tracking error [m]")
    ax1.legend(loc="best", ncols=3, fontsize="small")
    ax2.plot(t, delta, label="E(t) - E(0)", color="C0")
    ax2.plot(t, net, "--", label="actuator work" if dissipated is None
             else "work - dissipated", color="C1")
    ax2.set_ylabel("energy [J]")
    ax2.set_xlabel("time [s]")
    ax3 = ax2.twinx()
    ax3.plot(t, net - delta, ":", color="C3", label="work - change of energy")
    ax3.set_ylabel("balance residual [J]", color="C3")
    lines = ax2.get_legend_handles_labels()
    more = ax3.get_legend_handles_labels()
    ax2.legend(lines[0] + more[0], lines[1] + more[1], loc="upper left", fontsize="small")
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.3)
    fig.suptitle(title or "Forward simulation: tracking error and energy balance")
    return fig
