"""Motions for the viewer (private): checked sample times and samples, and the frame times.

An animation of a motion sampled at times t (N,) [s] has a frame every ``speed / fps`` seconds
of the motion, plus one at its last sample when that falls between two frames.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ShapeError, shown
from ..validation import as_float_array, check_finite
from .server import ViewerError

#: Most frames an animation may have (20 min at 30 frames per second).
MAX_FRAMES = 36_000


def sample_times(t: object) -> np.ndarray:
    """Sample times (N,) [s]: finite, strictly increasing, N >= 2."""
    arr = as_float_array(t, "t")
    if arr.ndim != 1 or arr.shape[0] < 2:
        raise ShapeError("t", "of shape (N,) with N >= 2 sample times [s]", arr.shape)
    check_finite(arr, "t", "of shape (N,)")
    if not np.all(np.diff(arr) > 0.0):
        raise ShapeError("t", "strictly increasing sample times [s]", "times that are not")
    return arr


def samples(x: object, n: int, width: int, name: str) -> np.ndarray:
    """Samples (n, width) with finite entries."""
    arr = as_float_array(x, name)
    if arr.shape != (n, width):
        raise ShapeError(name, f"of shape ({n}, {width}), one row per sample time", arr.shape)
    check_finite(arr, name, f"of shape ({n}, {width})")
    return arr


def positive(name: str, value: object, high: float) -> float:
    """``value`` as a float in (0, high]."""
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        x = math.nan
    if not (0.0 < x <= high) or isinstance(value, bool):
        raise ViewerError(f"{name} must be a number in (0, {high:g}]; got {shown(value)}")
    return x


def frame_times(t: np.ndarray, speed: float, fps: float) -> tuple[np.ndarray, np.ndarray]:
    """Frame numbers (F,) and the motion's time at each (F,) [s] (see the module notes).

    Raises:
        ViewerError: more than :data:`MAX_FRAMES` frames.
    """
    last = (t[-1] - t[0]) / speed * fps  # the last sample's frame number
    if not last < MAX_FRAMES:
        raise ViewerError(f"the animation would have more than {MAX_FRAMES} frames: raise "
                          "speed or lower fps")
    count = int(math.floor(last + 1e-9)) + 1
    extra = last - (count - 1) > 1e-6
    if count + extra > MAX_FRAMES:
        raise ViewerError(f"the animation would have {count + extra} frames (at most "
                          f"{MAX_FRAMES}): raise speed or lower fps")
    frames = np.arange(count, dtype=float)
    if extra:
        frames = np.append(frames, last)
    return frames, np.minimum(t[0] + frames / fps * speed, t[-1])
