"""Uncertainty of an identification: covariance, prediction spread, excitation and range.

What the data say about the base estimate: its covariance, the predictions' spread, how
well the motion excited it and the range it covers.

- **Information and covariance.** The weighted least squares of :mod:`.identify` estimates
  theta_b with the covariance Sigma_b = s^2 (A^T A)^-1 (A the weighted base regressor, s^2 the
  weighted residual's variance); its inverse, the information matrix A^T A / s^2 (b, b), is
  what :class:`noc.Identification` keeps (``information``) and the model files store, so
  that a model read back has the full covariance and not only the standard deviations.
- **Prediction spread.** A force predicted from an estimate theta_b with covariance Sigma_b,
  tau = Y_b theta_b, has the variance diag(Y_b Sigma_b Y_b^T) per joint (the parameters'
  share; a new measurement adds its own noise sigma_j^2): :func:`prediction_std`.
- **Weak excitation.** The condition number of the column-scaled weighted base regressor is
  that of the information matrix scaled to a unit diagonal, square-rooted. Above
  :data:`WEAK_CONDITION` (1000) the data determine some combinations of base parameters
  far worse than others (their standard deviations are large next to the others', and the
  estimates are strongly correlated): :func:`weak_excitation` names those combinations, the
  eigenvectors of the scaled information of least eigenvalue.
- **Range.** ``ranges`` (3, 2, na) holds the least and largest actuated position, velocity and
  acceleration of the samples fitted; :func:`extrapolation` says where another motion leaves
  that box and by how much (a model is a fit over what it saw: beyond it, the terms that the
  data barely excited, and the ones the model lacks, can dominate).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ShapeError
from ..validation import as_float_array

__all__ = ["QUANTITIES", "WEAK_CONDITION", "covariance_factor", "extrapolation",
           "least_determined", "prediction_std", "ranges_of", "scaled_condition",
           "weak_excitation"]

#: The condition number of the column-scaled base regressor above which the excitation is
#: called weak (a warning): then the least-determined combination is known 1000 times worse,
#: relative to its column's scale, than the best one.
WEAK_CONDITION = 1000.0
#: The quantities of ``ranges``, in order.
QUANTITIES = ("position", "velocity", "acceleration")
#: The terms of a combination smaller than this fraction of its largest are not printed.
_TERM = 0.2


def _scaled(information: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(d, G): d = sqrt(diag(information)), G = information / (d d^T) (unit diagonal)."""
    d = np.sqrt(np.maximum(np.diag(information), 1e-300))
    return d, information / np.outer(d, d)


def covariance_factor(information: np.ndarray) -> np.ndarray:
    """F (b, b) with F F^T = information^-1, the covariance (eigenvectors of the scaled form).

    Raises:
        ShapeError: the matrix is not square, finite, symmetric and positive definite.
    """
    info = as_float_array(information, "information")
    b = info.shape[0] if info.ndim == 2 else -1
    if info.ndim != 2 or info.shape != (b, b) or not np.all(np.isfinite(info)):
        raise ShapeError("information", "a finite square matrix (b, b)", info.shape)
    d, G = _scaled(0.5 * (info + info.T))
    w, V = np.linalg.eigh(G)
    if w[0] <= 1e-14 * w[-1]:
        raise ShapeError("information", "positive definite (a full-rank fit)",
                         f"eigenvalues down to {w[0]:.3g} of {w[-1]:.3g}")
    return (V / np.sqrt(w)) / d[:, None]


def scaled_condition(information: np.ndarray) -> float:
    """The condition number of the column-scaled regressor whose Gram matrix is given."""
    w = np.linalg.eigvalsh(_scaled(information)[1])
    return float(math.sqrt(w[-1] / w[0])) if w[0] > 0 else math.inf


def least_determined(information: np.ndarray, names: list[str], count: int = 2
                     ) -> list[tuple[float, str]]:
    """The ``count`` least-determined combinations: (their relative weakness, a readable form).

    Each is an eigenvector v of the scaled information of least eigenvalue w: the data
    determine sum_i v_i theta_b,i / s_i (s_i the column scales) sqrt(w_max / w) times worse
    than the best-determined combination. The form lists the base parameters of the largest
    |v_i| (those above 0.2 of the largest), e.g. ``"0.71 b1.Ixx - 0.70 b1.Iyy"``.
    """
    _, G = _scaled(information)
    w, V = np.linalg.eigh(G)
    out = []
    for k in range(min(count, len(w))):
        v = V[:, k] * (1.0 if V[np.argmax(np.abs(V[:, k])), k] > 0 else -1.0)
        order = np.argsort(-np.abs(v))
        terms = [i for i in order if abs(v[i]) >= _TERM * abs(v[order[0]])][:4]
        text = " ".join(f"{'-' if v[i] < 0 else '+'} {abs(v[i]):.2f} ({names[i]})"
                        for i in terms).lstrip("+ ")
        out.append((float(math.sqrt(w[-1] / max(w[k], 1e-300))), text))
    return out


def weak_excitation(information: np.ndarray, names: list[str],
                    threshold: float = WEAK_CONDITION) -> str | None:
    """A sentence on weak data, or None when the scaled condition number is <= threshold."""
    cond = scaled_condition(information)
    if cond <= threshold:
        return None
    weak = [f"[{text}]" for ratio, text in least_determined(information, names)
            if ratio > threshold]
    return (f"weak excitation: the condition number of the column-scaled base regressor is "
            f"{cond:.3g} (above {threshold:g}); the least-determined combinations are "
            f"{', '.join(weak)}; predictions away from the recorded motion rest on them")


def prediction_std(Yb: np.ndarray, factor: np.ndarray) -> np.ndarray:
    """sqrt(diag(Y_b Sigma Y_b^T)) per sample and joint: (..., na, b) -> (..., na)."""
    return np.sqrt(np.sum((Yb @ factor) ** 2, axis=-1))


def ranges_of(qa: np.ndarray, dqa: np.ndarray, ddqa: np.ndarray) -> np.ndarray:
    """The least and largest of each quantity and joint, (3, 2, na) (see :data:`QUANTITIES`)."""
    return np.stack([np.stack([x.min(axis=0), x.max(axis=0)]) for x in (qa, dqa, ddqa)])


def extrapolation(ranges: np.ndarray, joints: list[str], qa: np.ndarray, dqa: np.ndarray,
                  ddqa: np.ndarray, units: list[str] | None = None) -> list[str]:
    """Where a motion leaves the identified ranges, one sentence per quantity and joint.

    Args:
        ranges: (3, 2, na), from :func:`ranges_of` of the identification's samples.
        joints: the actuated joints' names, (na,).
        qa, dqa, ddqa: the motion, (N, na) each.
        units: the position unit of each joint (``"m"`` or ``"rad"``), for the text.

    Returns:
        e.g. ``"a1 velocity up to 0.31 m/s: 0.12 m/s (63 % of the identified span) above the
        identified range [-0.19, 0.19] m/s, at 350 of 2001 samples"``; empty if inside.
    """
    out = []
    n = len(qa)
    for k, (x, what) in enumerate(zip((qa, dqa, ddqa), QUANTITIES, strict=True)):
        lo, hi = ranges[k]
        for j, name in enumerate(joints):
            below, above = x[:, j] < lo[j], x[:, j] > hi[j]
            count = int(np.count_nonzero(below | above))
            if not count:
                continue
            unit = "" if units is None else " " + units[j] + ("", "/s", "/s^2")[k]
            span = float(hi[j] - lo[j])
            low_by = float(lo[j] - x[:, j].min()) if below.any() else 0.0
            high_by = float(x[:, j].max() - hi[j]) if above.any() else 0.0
            parts = []
            if high_by > 0:
                parts.append(f"up to {x[:, j].max():.4g}{unit}, {high_by:.3g}{unit} above")
            if low_by > 0:
                parts.append(f"down to {x[:, j].min():.4g}{unit}, {low_by:.3g}{unit} below")
            rel = max(low_by, high_by) / span if span > 0 else math.inf
            out.append(f"{name} {what} " + " and ".join(parts) + f" the identified range "
                       f"[{lo[j]:.4g}, {hi[j]:.4g}]{unit} ({rel:.0%} of its span), at "
                       f"{count} of {n} samples")
    return out
