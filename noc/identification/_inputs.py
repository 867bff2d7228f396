"""The checked inputs of :func:`noc.identify`, and the samples away from velocity reversals.

Samples, times, weights and options, each checked with a one-line error;
:func:`away_from_reversals` is public (``noc.identification.away_from_reversals``).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ShapeError
from ..validation import as_float_array, check_finite

__all__ = ["away_from_reversals", "check_window", "field_of", "samples_of", "times_of",
           "weights_of"]


def check_window(value: object) -> float | None:
    if value is None:
        return None
    if (isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating))
            or not math.isfinite(value) or value < 0.0):
        raise ShapeError("reversal_window", "None or a finite number of seconds >= 0",
                         repr(value))
    return float(value)


def field_of(d: dict, key: str) -> object:
    if not isinstance(d, dict) or key not in d:
        raise ShapeError("model", f'a dict with the key "{key}"', type(d).__name__
                         if not isinstance(d, dict) else f"keys {sorted(d)}")
    return d[key]


def samples_of(x: object, na: int, name: str, n: int | None = None) -> np.ndarray:
    """A batch (N, na) of finite samples (a NaN or inf names its row)."""
    arr = as_float_array(x, name)
    expected = f"of shape (N, {na})" if n is None else f"of shape ({n}, {na})"
    if arr.ndim != 2 or arr.shape[1] != na or (n is not None and arr.shape[0] != n):
        raise ShapeError(name, expected + " (a batch of samples)", arr.shape)
    check_finite(arr, name, expected)
    return arr


def times_of(t: object, n: int) -> np.ndarray:
    """Finite, strictly increasing times (n,) [s] (the first offending sample named)."""
    arr = as_float_array(t, "t")
    if arr.shape != (n,):
        raise ShapeError("t", f"of shape ({n},) (one time per sample)", arr.shape)
    check_finite(arr[:, None], "t", f"of shape ({n},)")
    steps = np.diff(arr)
    if np.any(~(steps > 0)):
        k = int(np.argmax(~(steps > 0))) + 1
        raise ShapeError("t", "strictly increasing", f"t = {arr[k]!r} after {arr[k - 1]!r}",
                         row=k)
    return arr


def weights_of(weights: object, n: int, na: int) -> np.ndarray | None:
    """None for "auto", else the weights broadcast to (n, na) (positive, finite)."""
    if isinstance(weights, str) and weights == "auto":
        return None
    if isinstance(weights, str):
        raise ShapeError("weights", '"auto" or an array of shape (na,) or (N, na)', weights)
    w = as_float_array(weights, "weights")
    if w.shape not in ((na,), (n, na)):
        raise ShapeError("weights", f'"auto" or of shape ({na},) or ({n}, {na})', w.shape)
    if not np.all(np.isfinite(w)) or not np.all(w > 0):
        raise ShapeError("weights", "positive and finite (1 / sigma per equation)",
                         "a value <= 0, NaN or inf")
    return np.broadcast_to(w, (n, na))


def away_from_reversals(t: np.ndarray, dqa: np.ndarray, window: float) -> np.ndarray:
    """The samples farther than ``window`` [s] from every velocity reversal, (N,) bool.

    A reversal of joint j is a sign change of dqa_j between two samples (or a sample where it
    is exactly zero between nonzero ones); both samples around it count as the reversal.

    Args:
        t: strictly increasing times, (N,) [s].
        dqa: actuated velocities, (N, na).
        window: the half-width left out around each reversal [s], >= 0 (0: keep every sample).
    """
    keep = np.ones(len(t), dtype=bool)
    if window <= 0.0 or len(t) < 2:
        return keep
    sign = np.sign(dqa)
    changes = np.flatnonzero(np.any(sign[1:] != sign[:-1], axis=1))
    for k in changes:
        keep &= (t < t[k] - window) | (t > t[k + 1] + window)
    return keep
