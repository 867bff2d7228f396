"""The figure of an optimised motion against its quintic baseline: forces, motion, saving."""

from __future__ import annotations

import os

from .solve import OptimisedMotion

__all__ = ["comparison_figure"]


def comparison_figure(result: OptimisedMotion, samples: int = 401):
    """Forces and actuated positions of both motions against time, the saving in the title.

    Panels sharing the time axis: the slider forces F1..F3 [N] (optimised solid, quintic
    dashed), the actuated positions a1..a3 [mm] and the velocities da1..da3 [m/s].

    Args:
        result: from :func:`~.solve.optimise`.
        samples: time samples drawn (the forces are the compiled exact ones), 2 to 10^5.

    Returns:
        the matplotlib Figure (save it with :func:`psp3_pin.viz.plots.save`).
    """
    import matplotlib

    if not os.environ.get("DISPLAY") and matplotlib.get_backend().lower() != "agg":
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..validation import integer

    samples = integer("samples", samples, 2, 100_000)
    p = result.problem
    opt = result.motion.sample(samples)
    base = p.baseline.sample(samples)
    f_opt = p.fast.inverse(opt.a, opt.da, opt.dda)
    f_base = p.fast.inverse(base.a, base.da, base.dda)
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True, constrained_layout=True)
    for i in range(3):
        color = f"C{i}"
        axes[0].plot(opt.t, f_opt[:, i], color=color, label=f"F{i + 1} optimised")
        axes[0].plot(base.t, f_base[:, i], color=color, ls="--", label=f"F{i + 1} quintic")
        axes[1].plot(opt.t, opt.a[:, i] * 1e3, color=color, label=f"a{i + 1}")
        axes[1].plot(base.t, base.a[:, i] * 1e3, color=color, ls="--")
        axes[2].plot(opt.t, opt.da[:, i], color=color, label=f"da{i + 1}")
        axes[2].plot(base.t, base.da[:, i], color=color, ls="--")
    axes[0].set_ylabel("slider force [N]")
    axes[1].set_ylabel("actuated position [mm]")
    axes[2].set_ylabel("actuated velocity [m/s]")
    axes[2].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small", ncol=3, loc="best")
    what = "integral of sum F^2" if p.objective == "energy" else "peak |F|"
    fig.suptitle(f"Optimised motion (solid) against the quintic (dashed): {what} "
                 f"{result.saving:.1f} % lower")
    return fig
