"""The workspace figure: joint-limit margins over the tilts, and the reachable share."""

from __future__ import annotations

import numpy as np

from ..errors import Psp3Error
from ..workspace import WorkspaceMap
from .plots import _plain_ticks, _pyplot

__all__ = ["workspace_figure"]


def workspace_figure(ws: WorkspaceMap, *, title: str = ""):
    """Slices of a task-space map and the share of reachable tilts against z.

    The first panels show the joint-limit margin [fraction of half-range] over (phi, theta)
    [deg] at (up to) three heights, each cell centred on its sample; unreachable samples are
    blank and a red line marks the edge of the reachable set. The last panel is the share of
    the (theta, phi) samples that are reachable at each z [m].

    Args:
        ws: a map from :func:`psp3_pin.workspace.task_space_map`.
        title: figure title; by default it says what the panels show.

    Returns:
        the matplotlib Figure.

    Raises:
        Psp3Error: ``ws`` is not a task-space map.
    """
    if ws.names != ("z", "theta", "phi"):
        raise Psp3Error("workspace_figure draws task-space maps; use task_space_map()")
    plt = _pyplot()
    z, th, ph = ws.axes
    picks = sorted({len(z) // 4, len(z) // 2, (3 * len(z)) // 4})
    fig, axes = plt.subplots(1, len(picks) + 1, figsize=(4.2 * (len(picks) + 1), 4.2),
                             constrained_layout=True)
    image = None
    for ax, k in zip(axes[:-1], picks, strict=False):
        m = np.where(ws.reachable[k], ws.margin[k], np.nan)
        image = ax.pcolormesh(np.degrees(ph), np.degrees(th), m, shading="nearest", vmin=0.0,
                              vmax=1.0, cmap="viridis")
        if (len(th) > 1 and len(ph) > 1 and np.any(ws.reachable[k])
                and not np.all(ws.reachable[k])):
            ax.contour(np.degrees(ph), np.degrees(th), ws.reachable[k].astype(float), [0.5],
                       colors="red", linewidths=1.0)
        ax.set_title(f"z = {z[k]:.3f} m")
        ax.set_xlabel("phi [deg]")
        ax.set_ylabel("theta [deg]")
    if image is not None:
        fig.colorbar(image, ax=axes[:-1], label="joint-limit margin [fraction of half-range]")
    share = ws.reachable.reshape(len(z), -1).mean(axis=1) * 100.0
    axes[-1].plot(z, share, marker="." if len(z) < 30 else None)
    axes[-1].set_title("reachable share of the tilts")
    axes[-1].set_xlabel("z [m]")
    axes[-1].set_ylabel("reachable (theta, phi) samples [%]")
    axes[-1].yaxis.tick_right()  # away from the colour bar's label
    axes[-1].yaxis.set_label_position("right")
    axes[-1].grid(alpha=0.3)
    for ax in axes:
        _plain_ticks(ax)
    fig.suptitle(title or "Workspace: joint-limit margin over the tilts at three heights "
                 "(blank: unreachable; red line: edge of the reachable set)")
    return fig
