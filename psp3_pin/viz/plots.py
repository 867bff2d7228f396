"""Plots of forces, motions and parasitic motion with matplotlib (headless: Agg backend).

Each function takes plain arrays, draws one figure and returns it; :func:`save` writes it
atomically. Figure 3 of the paper ("computed torques") is :func:`forces_figure`.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .._io import write_atomic
from ..errors import InvalidParameter, Psp3Error

__all__ = ["IMAGE_SUFFIXES", "check_image_path", "forces_figure", "parasitic_figure", "save"]

#: File suffixes the figures can be written as.
IMAGE_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg")


def _pyplot():
    import matplotlib

    if not os.environ.get("DISPLAY") and matplotlib.get_backend().lower() not in ("agg",):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _series(name: str, value: object, n: int | None, columns: int | None) -> np.ndarray:
    """A finite float array of shape (n,) (``columns`` None) or (n, columns)."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameter(name, value, "expected an array of numbers") from None
    want = (n,) if columns is None else (n, columns)
    rows = "N" if n is None else str(n)
    text = f"({rows},)" if columns is None else f"({rows}, {columns})"
    if (arr.ndim != len(want) or (n is not None and arr.shape[0] != n) or arr.shape[0] == 0
            or (columns is not None and arr.shape[1] != columns)):
        raise InvalidParameter(name, f"an array of shape {arr.shape}",
                               f"expected shape {text}, one row per time sample")
    if not np.all(np.isfinite(arr)):
        raise InvalidParameter(name, value, "expected finite values (no NaN or inf)")
    return arr


def _time(t: object) -> np.ndarray:
    return _series("t", t, None, None)


def _plain_ticks(ax) -> None:
    """Tick labels without an offset or a ``1e-11`` multiplier (linear axes only)."""
    for axis, name in ((ax.xaxis, "x"), (ax.yaxis, "y")):
        if axis.get_scale() == "linear":
            ax.ticklabel_format(axis=name, style="plain", useOffset=False)


def _legend_above(ax, handles: list | None = None, labels: list | None = None):
    """The legend in its own slot above the axes, in one row: it never covers the data.

    (``constrained_layout`` makes room for it between the panels.)
    """
    if handles is None:
        handles, labels = ax.get_legend_handles_labels()
    return ax.legend(handles, labels, loc="lower left", bbox_to_anchor=(0.0, 1.0),
                     ncols=len(handles), fontsize="small", frameon=False, borderaxespad=0.2,
                     handlelength=2.5)


def forces_figure(t: np.ndarray, force: np.ndarray, a: np.ndarray, *, title: str = "",
                  torque: np.ndarray | None = None):
    """Actuator forces against time, with the actuated positions below (the paper's Fig. 3).

    Panels, sharing the time axis: the slider forces F1..F3 [N]; the actuated positions
    a1..a3 [mm] (absolute heights along each rail, as given); with ``torque``, the motor
    torques [mN m]. Each panel's legend sits above it, outside the data.

    Args:
        t: time, (N,) [s].
        force: slider force of each leg along +z, (N, 3) [N].
        a: actuated positions, (N, 3) [m], drawn in mm.
        title: figure title; default "Actuator forces (inverse dynamics by the NOC)".
        torque: optional motor torques, (N, 3) [N m], drawn in mN m in a third panel.

    Returns:
        the matplotlib Figure.

    Raises:
        InvalidParameter: an array does not have the shape above (N rows like ``t``) or is
            not finite.
    """
    t = _time(t)
    force = _series("force", force, len(t), 3)
    a = _series("a", a, len(t), 3)
    if torque is not None:
        torque = _series("torque", torque, len(t), 3)
    plt = _pyplot()
    rows = 3 if torque is not None else 2
    fig, axes = plt.subplots(rows, 1, figsize=(8, 2.7 * rows + 0.7), sharex=True,
                             constrained_layout=True)
    for i in range(3):
        axes[0].plot(t, force[:, i], label=f"F{i + 1}")
        axes[1].plot(t, a[:, i] * 1e3, label=f"a{i + 1}")
        if torque is not None:
            axes[2].plot(t, torque[:, i] * 1e3, label=f"motor {i + 1}")
    axes[0].set_ylabel("slider force [N]")
    axes[1].set_ylabel("actuated position [mm]")
    if torque is not None:
        axes[2].set_ylabel("motor torque [mN m]")
    axes[-1].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        _plain_ticks(ax)
        _legend_above(ax)
    fig.suptitle(title or "Actuator forces (inverse dynamics by the NOC)")
    return fig


def parasitic_figure(t: np.ndarray, parasitic: np.ndarray, *, title: str = "",
                     trajectory: str = ""):
    """The parasitic motion x, y [mm] and lambda [deg] of the platform against time.

    Args:
        t: time, (N,) [s].
        parasitic: (x, y, lambda) per sample, (N, 3) [m, m, rad].
        title: figure title; default "Parasitic motion of the platform: <trajectory>".
        trajectory: name of the motion (e.g. ``traj.name``: "seed", "aggressive", a file
            name), put in the default title.

    Returns:
        the matplotlib Figure.

    Raises:
        InvalidParameter: ``t`` or ``parasitic`` does not have the shape above or is not
            finite.
    """
    t = _time(t)
    parasitic = _series("parasitic", parasitic, len(t), 3)
    plt = _pyplot()
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 5.6), sharex=True,
                                   constrained_layout=True)
    ax1.plot(t, parasitic[:, 0] * 1e3, label="x")
    ax1.plot(t, parasitic[:, 1] * 1e3, label="y")
    ax1.set_ylabel("position of P [mm]")
    ax2.plot(t, np.degrees(parasitic[:, 2]), label="lambda", color="C2")
    ax2.set_ylabel("rotation about z [deg]")
    ax2.set_xlabel("time [s]")
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.3)
        _plain_ticks(ax)
        _legend_above(ax)
    default = "Parasitic motion of the platform" + (f": {trajectory}" if trajectory else "")
    fig.suptitle(title or default)
    return fig


def check_image_path(path: str | os.PathLike) -> Path:
    """The path, if its suffix is an image format the figures can be written as.

    Raises:
        Psp3Error: another suffix (the message lists the valid ones).
    """
    p = Path(path)
    if p.suffix.lower() not in IMAGE_SUFFIXES:
        raise Psp3Error(f"{p}: a figure is written as {', '.join(IMAGE_SUFFIXES)}; give the "
                        "file one of these suffixes")
    return p


def save(fig, path: str | os.PathLike, dpi: int = 120, *, overwrite: bool = True) -> None:
    """Write a figure to ``path`` (format from the suffix) atomically, then close it.

    Args:
        fig: the matplotlib figure.
        path: the file; a symbolic link is kept and the file it points to written.
        dpi: resolution of raster formats [dots per inch].
        overwrite: replace an existing file (default); if false, an existing file, also one
            made meanwhile by another process, raises ``OutputExists``.

    Raises:
        Psp3Error: the suffix is not one of :data:`IMAGE_SUFFIXES`, or the path is not a
            regular file.
    """
    plt = _pyplot()
    try:
        fmt = check_image_path(path).suffix.lower().lstrip(".")
        write_atomic(path, lambda tmp: fig.savefig(tmp, dpi=dpi, format=fmt),
                     overwrite=overwrite)
    finally:
        plt.close(fig)
