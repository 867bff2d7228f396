"""The workspace: where the robot may be driven, with limit margins and conditioning.

:func:`task_space_map` samples a grid of (z, theta, phi) and :func:`actuator_space_map` a grid
of (a1, a2, a3). Each sample gets:

- ``reachable``: the closed-form kinematics has a solution (the generalized Fermat point
  exists) and every joint limit holds;
- ``margin``: the smallest distance to a joint limit, each as a fraction of its half-range
  (1 at the middle of every range, 0 on a limit, negative beyond it; for the spherical angles
  the range is [-angle_limit, angle_limit]);
- ``condition``: the condition number of the velocity map from the actuator rates da to the
  task rates (dz, r dtheta, r dphi), with r the mean rail radius so that the map is
  dimensionless. It grows without bound towards a singularity.

Samples without a solution have ``reachable`` false, ``margin`` -inf and ``condition`` inf:
no NaN.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import kinematics as kin
from .errors import Psp3Error
from .params import Psp3Params

__all__ = ["WorkspaceMap", "actuator_space_map", "margins", "task_space_map", "workspace_figure"]


@dataclass(frozen=True)
class WorkspaceMap:
    """A sampled workspace.

    Attributes:
        names: names of the three grid coordinates, e.g. ``("z", "theta", "phi")``.
        axes: the three 1-D grids [m or rad].
        reachable: boolean array, shape (n0, n1, n2).
        margin: smallest joint-limit margin, same shape (fraction of half-range).
        condition: condition number of the velocity map, same shape.
        params: the robot's parameters.
    """

    names: tuple[str, str, str]
    axes: tuple[np.ndarray, np.ndarray, np.ndarray]
    reachable: np.ndarray
    margin: np.ndarray
    condition: np.ndarray
    params: Psp3Params

    @property
    def fraction_reachable(self) -> float:
        """Share of the samples that are reachable."""
        return float(self.reachable.mean())

    def summary(self) -> str:
        """A few lines: grid, reachable share, margin and conditioning over reachable samples."""
        grid = " x ".join(f"{n}[{len(a)}]" for n, a in zip(self.names, self.axes, strict=True))
        lines = [f"workspace over {grid} = {self.reachable.size} samples"]
        for n, a in zip(self.names, self.axes, strict=True):
            scale, unit = (np.degrees(1.0), "deg") if n in ("theta", "phi") else (1.0, "m")
            lines.append(f"  {n}: {a[0] * scale:.4g} .. {a[-1] * scale:.4g} {unit}")
        lines.append(f"  reachable: {self.fraction_reachable * 100:.1f} %")
        if self.reachable.any():
            m, c = self.margin[self.reachable], self.condition[self.reachable]
            lines.append(f"  joint-limit margin over reachable samples: min {m.min():.3f}, "
                         f"median {np.median(m):.3f}")
            lines.append(f"  condition number of the velocity map: min {c.min():.3g}, "
                         f"max {c.max():.3g}")
        return "\n".join(lines)


def margins(params: Psp3Params, pose: kin.Pose) -> np.ndarray:
    """Smallest joint-limit margin of each pose, (N,) or () (fraction of half-range)."""
    def frac(x: np.ndarray, lo: float, hi: float) -> np.ndarray:
        half = 0.5 * (hi - lo)
        return (half - np.abs(x - 0.5 * (lo + hi))) / half

    a = frac(np.asarray(pose.a), *params.a_limits).min(axis=-1)
    b = frac(np.asarray(pose.b), *params.b_limits).min(axis=-1)
    ang = frac(np.asarray(pose.angles), -params.angle_limit, params.angle_limit).min(axis=-1)
    return np.minimum(np.minimum(a, b), ang)


def _conditioning(params: Psp3Params, pose: kin.Pose) -> np.ndarray:
    n = np.asarray(pose.a).shape[0]
    r = float(np.mean(params.rail_radii))
    J = np.empty((n, 3, 3))
    for k in range(3):
        da = np.zeros((n, 3))
        da[:, k] = 1.0
        rates = kin.rates_from_actuated(params, pose, da)
        J[:, 0, k] = rates.velocity[:, 2]
        J[:, 1, k] = r * rates.angle_rates[:, 0]
        J[:, 2, k] = r * rates.angle_rates[:, 1]
    return np.linalg.cond(J)


def _evaluate(params: Psp3Params, solve, values: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pose per sample with a per-sample fallback when the batch has unsolvable samples."""
    n = values.shape[0]
    ok = np.zeros(n, dtype=bool)
    margin = np.full(n, -np.inf)
    cond = np.full(n, np.inf)
    try:
        idx = np.arange(n)
        pose = solve(values)
    except (Psp3Error, ValueError):
        good = []
        for k in range(n):
            try:
                solve(values[k:k + 1])
            except (Psp3Error, ValueError):
                continue
            good.append(k)
        idx = np.array(good, dtype=int)
        if idx.size == 0:
            return ok, margin, cond
        pose = solve(values[idx])
    m = margins(params, pose)
    margin[idx] = m
    try:
        cond[idx] = _conditioning(params, pose)
    except Psp3Error:
        for k in idx:
            try:
                cond[k] = _conditioning(params, solve(values[k:k + 1]))[0]
            except Psp3Error:
                cond[k] = np.inf
    ok[idx] = m >= 0.0
    return ok, margin, cond


def _grid(axes: tuple[np.ndarray, ...]) -> np.ndarray:
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([m.reshape(-1) for m in mesh], axis=1)


def task_space_map(params: Psp3Params | None = None, *, z: np.ndarray | None = None,
                   theta: np.ndarray | None = None, phi: np.ndarray | None = None,
                   resolution: int = 21, tilt_max: float = np.radians(40.0)) -> WorkspaceMap:
    """Reachability, margins and conditioning over a grid of (z, theta, phi).

    Args:
        params: the robot; default the seed parameters.
        z: heights of P [m]; default ``resolution`` values over the actuator stroke.
        theta, phi: tilts [rad]; default ``resolution`` values in [-tilt_max, tilt_max].
        resolution: default number of samples per axis.
        tilt_max: default tilt range [rad].
    """
    params = params or Psp3Params()
    lo, hi = params.a_limits
    axes = (np.linspace(lo, hi, resolution) if z is None else np.asarray(z, dtype=float),
            np.linspace(-tilt_max, tilt_max, resolution) if theta is None
            else np.asarray(theta, dtype=float),
            np.linspace(-tilt_max, tilt_max, resolution) if phi is None
            else np.asarray(phi, dtype=float))
    values = _grid(axes)

    def solve(v: np.ndarray) -> kin.Pose:
        return kin.inverse_kinematics(params, v[:, 0], v[:, 1], v[:, 2], check_limits=False)

    ok, margin, cond = _evaluate(params, solve, values)
    shape = tuple(len(a) for a in axes)
    return WorkspaceMap(("z", "theta", "phi"), axes, ok.reshape(shape), margin.reshape(shape),
                        cond.reshape(shape), params)


def actuator_space_map(params: Psp3Params | None = None, *, a1: np.ndarray | None = None,
                       a2: np.ndarray | None = None, a3: np.ndarray | None = None,
                       resolution: int = 15) -> WorkspaceMap:
    """Reachability, margins and conditioning over a grid of actuator positions (a1, a2, a3) [m].

    Defaults: ``resolution`` values per axis over each actuator's stroke.
    """
    params = params or Psp3Params()
    lo, hi = params.a_limits
    axes = tuple(np.linspace(lo, hi, resolution) if g is None else np.asarray(g, dtype=float)
                 for g in (a1, a2, a3))
    values = _grid(axes)

    def solve(v: np.ndarray) -> kin.Pose:
        return kin.direct_kinematics(params, v, check_limits=False)

    ok, margin, cond = _evaluate(params, solve, values)
    shape = tuple(len(a) for a in axes)
    return WorkspaceMap(("a1", "a2", "a3"), axes, ok.reshape(shape), margin.reshape(shape),
                        cond.reshape(shape), params)


def workspace_figure(ws: WorkspaceMap, *, title: str = ""):
    """Slices of a task-space map and the share of reachable tilts against z.

    The slices show the joint-limit margin over (theta, phi) at three heights.
    """
    from .plots import _pyplot

    if ws.names != ("z", "theta", "phi"):
        raise Psp3Error("workspace_figure draws task-space maps; use task_space_map()")
    plt = _pyplot()
    z, th, ph = ws.axes
    picks = sorted({len(z) // 4, len(z) // 2, (3 * len(z)) // 4})
    fig, axes = plt.subplots(1, len(picks) + 1, figsize=(4.2 * (len(picks) + 1), 4.0),
                             constrained_layout=True)
    extent = [np.degrees(ph[0]), np.degrees(ph[-1]), np.degrees(th[0]), np.degrees(th[-1])]
    image = None
    for ax, k in zip(axes[:-1], picks, strict=False):
        m = np.where(ws.reachable[k], ws.margin[k], np.nan)
        image = ax.imshow(m, origin="lower", extent=extent, vmin=0.0, vmax=1.0, cmap="viridis",
                          aspect="auto")
        if np.any(ws.reachable[k]) and not np.all(ws.reachable[k]):
            ax.contour(np.degrees(ph), np.degrees(th), ws.reachable[k].astype(float), [0.5],
                       colors="red", linewidths=1.0)
        ax.set_title(f"z = {z[k]:.3f} m")
        ax.set_xlabel("phi [deg]")
        ax.set_ylabel("theta [deg]")
    if image is not None:
        fig.colorbar(image, ax=axes[:-1], label="joint-limit margin (0 = on a limit)")
    share = ws.reachable.reshape(len(z), -1).mean(axis=1) * 100.0
    axes[-1].plot(z, share)
    axes[-1].set_xlabel("z [m]")
    axes[-1].set_ylabel("reachable tilts [%]")
    axes[-1].grid(alpha=0.3)
    fig.suptitle(title or "Workspace: reachable (z, theta, phi) and limit margins "
                 "(unreachable: blank)")
    return fig
