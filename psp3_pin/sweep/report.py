"""What a sweep or a campaign shows: the Pareto front, a summary, histograms (matplotlib, Agg).

- :func:`pareto_front`: the designs not dominated in (peak force, workspace coverage), the
  first minimised (the largest ``peak_force_i`` over the legs and the trajectories of a
  design), the second maximised; :func:`pareto_figure` plots every design and highlights them.
- :func:`summary`: a few lines on the run and the best designs (the front, by peak force).
- :func:`histograms`: the distribution of each outcome of a campaign.
- :func:`all_failed`: the line that says that every row failed (the command then exits 1).
"""

from __future__ import annotations

import numpy as np

__all__ = ["all_failed", "by_design", "campaign_summary", "histograms", "pareto_figure",
           "pareto_front", "summary"]

_FORCES = ["peak_force_1", "peak_force_2", "peak_force_3"]


def by_design(table):
    """One row per design whose every trajectory is ``ok``.

    Columns: ``design``, the parameters, ``peak_force`` (max over legs and trajectories) and
    ``workspace_coverage``.
    """
    ok = table.groupby("design")["status"].transform(lambda s: (s == "ok").all())
    good = table[ok]
    params = [c for c in table.columns if c not in ("trajectory", "status") and
              not c.startswith(("peak_", "rms_", "worst_", "max_parasitic", "workspace_"))]
    frame = good[params].groupby("design").first()
    frame["peak_force"] = good[_FORCES].max(axis=1).groupby(good["design"]).max()
    frame["workspace_coverage"] = good.groupby("design")["workspace_coverage"].first()
    return frame.reset_index()


def pareto_front(force: np.ndarray, coverage: np.ndarray) -> np.ndarray:
    """Mask (N,) of the points not dominated in (force, coverage).

    A point is dominated when another has force <= and coverage >=, one of them strictly.
    NaN coverage counts as 0 (coverage off: the front is the least force).
    """
    f = np.asarray(force, dtype=float)
    c = np.nan_to_num(np.asarray(coverage, dtype=float), nan=0.0)
    order = np.lexsort((-c, f))  # by force, then by the larger coverage
    mask = np.zeros(f.size, dtype=bool)
    best, at = -np.inf, np.nan  # the best coverage so far, and the force that reached it
    for i in order:
        if c[i] > best or (c[i] == best and f[i] == at):  # equal points: both on the front
            mask[i] = True
            best, at = c[i], f[i]
    return mask


def pareto_figure(designs):
    """Peak force against workspace coverage, the front highlighted; a Figure."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.8), layout="constrained")
    ax = fig.add_subplot()
    cover = designs["workspace_coverage"].to_numpy(dtype=float)
    force = designs["peak_force"].to_numpy(dtype=float)
    front = pareto_front(force, cover)
    ax.scatter(100 * cover, force, s=14, color="0.6", label="designs")
    order = np.argsort(cover[front])
    ax.plot(100 * cover[front][order], force[front][order], "o-", color="C3",
            label="non-dominated")
    ax.set_xlabel("workspace coverage [%]")
    ax.set_ylabel("peak actuator force [N]")
    ax.set_title(f"{len(designs)} designs: peak force against workspace coverage")
    ax.grid(alpha=0.3)
    ax.legend()
    return fig


def summary(table, best: int = 5) -> str:
    """The status counts and the ``best`` non-dominated designs, by peak force."""
    counts = table["status"].map(lambda s: s.split(":")[0]).value_counts()
    lines = [f"{table['design'].nunique()} designs x {table['trajectory'].nunique()} "
             f"trajectories = {len(table)} rows: "
             + ", ".join(f"{n} {k}" for k, n in counts.items())]
    designs = by_design(table)
    if len(designs):
        front = designs[pareto_front(designs["peak_force"], designs["workspace_coverage"])]
        front = front.sort_values("peak_force").head(best)
        params = [c for c in designs.columns
                  if c not in ("design", "peak_force", "workspace_coverage")]
        lines.append(f"best designs (non-dominated in peak force and coverage; "
                     f"{len(front)} shown):")
        lines.append(front.to_string(index=False, float_format=lambda v: f"{v:.5g}",
                                     columns=["design", *params, "peak_force",
                                              "workspace_coverage"]))
    return "\n".join(lines)


#: The campaign outcomes plotted, with their axis labels.
HISTOGRAMS = (("peak_tracking_error", "peak tracking error [mm]", 1e3),
              ("rms_tracking_error", "RMS tracking error [mm]", 1e3),
              ("peak_force", "peak actuator force [N]", 1.0),
              ("energy_residual", "energy residual [J]", 1.0))


def histograms(table):
    """One histogram per outcome of the runs that are ``ok``; a Figure."""
    from matplotlib.figure import Figure

    ok = table[table["status"] == "ok"]
    fig = Figure(figsize=(9.0, 6.0), layout="constrained")
    axes = fig.subplots(2, 2).ravel()
    for ax, (column, label, scale) in zip(axes, HISTOGRAMS, strict=True):
        values = ok[column].to_numpy(dtype=float) * scale
        ax.hist(values, bins=max(5, min(50, int(np.sqrt(max(len(values), 1))) * 2)),
                color="C0")
        ax.set_xlabel(label)
        ax.set_ylabel("runs")
        ax.grid(alpha=0.3)
    fig.suptitle(f"{len(ok)} of {len(table)} runs ok")
    return fig


def campaign_summary(table) -> str:
    """The status counts and the median and worst of each outcome."""
    counts = table["status"].map(lambda s: s.split(":")[0]).value_counts()
    lines = [f"{len(table)} runs: " + ", ".join(f"{n} {k}" for k, n in counts.items())]
    ok = table[table["status"] == "ok"]
    if len(ok):
        lines.append(f"{'':26s}{'median':>12s}{'worst':>12s}")
        for column, label, scale in HISTOGRAMS:
            v = ok[column].to_numpy(dtype=float) * scale
            lines.append(f"{label:26s}{np.median(v):12.4g}{v.max():12.4g}")
    return "\n".join(lines)


def all_failed(table, rows: str = "runs") -> str | None:
    """None if some row's status is ``ok``; else why the whole run is a failure, in one line.

    The line gives the count of rows and of each kind of failure, and the first reason;
    ``rows`` is what a row is ("runs" or "rows").
    """
    if len(table) and (table["status"] == "ok").any():
        return None
    if not len(table):
        return f"no {rows}: nothing was computed"
    counts = table["status"].map(lambda s: s.split(":")[0]).value_counts()
    reasons = ", ".join(f"{n} {k}" for k, n in counts.items())
    return (f"all {len(table)} {rows} failed ({reasons}); the first: "
            f"{table['status'].iloc[0]} (the status column of results.parquet gives each)")
