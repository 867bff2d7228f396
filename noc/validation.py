"""Input checks of the public functions of noc, also for the packages built on it.

Every public function of ``noc`` validates its arguments once, here, at its boundary: arrays
are float64 of the documented shape with finite entries, batches are a leading axis, and a bad
sample is named by its row. A robot package (``psp3_pin``) uses the same checks so that its
errors read the same: each raises :class:`~noc.errors.ShapeError`.

Fast paths: a float64 array that is already of the right shape is not copied, and a short
vector's finiteness is tested in plain Python (no temporary arrays), because these checks run
once per call of functions that cost a few microseconds.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import ShapeError

__all__ = ["as_batch", "as_float_array", "as_vector", "check_finite", "check_result",
           "same_batch"]


def as_float_array(x: object, name: str) -> np.ndarray:
    """``x`` as a float64 array, refusing strings, objects, complex and booleans.

    Raises:
        ShapeError: not a real numeric array (ragged, strings, complex, booleans).
    """
    if type(x) is np.ndarray and x.dtype == np.float64:
        return x
    try:
        arr = np.asarray(x)
    except Exception as exc:  # ragged lists and the like
        raise ShapeError(name, "a real numeric array", type(x).__name__, detail=str(exc)) from None
    if arr.dtype.kind not in "iuf":
        raise ShapeError(name, "a real numeric array", f"dtype {arr.dtype}")
    return arr.astype(float, copy=False)


def _all_finite(arr: np.ndarray) -> bool:
    if arr.size <= 32:  # a short vector: cheaper in Python than through a ufunc
        return all(map(math.isfinite, arr.ravel().tolist()))
    return bool(np.isfinite(arr).all())


def check_finite(arr: np.ndarray, name: str, expected: str) -> None:
    """Raise :class:`ShapeError` naming the first sample (row) with a NaN or inf."""
    if _all_finite(arr):
        return
    bad = np.argwhere(~np.isfinite(arr))[0]
    row = int(bad[0]) if arr.ndim == 2 else None
    raise ShapeError(name, f"{expected} with finite entries", "NaN or inf", row=row)


def as_batch(x: object, n: int, name: str) -> tuple[np.ndarray, bool]:
    """Validate a vector of size ``n`` or a batch of them.

    Returns:
        the array as shape (N, n), and whether the input was a single vector of shape (n,).

    Raises:
        ShapeError: another shape, an empty batch, or a NaN or inf (naming its row).
    """
    arr = as_float_array(x, name)
    if arr.ndim == 1 and arr.shape[0] == n:
        check_finite(arr, name, f"of shape ({n},) or (N, {n})")
        return arr[None, :], True
    expected = f"of shape ({n},) or (N, {n})"
    if arr.ndim == 2 and arr.shape[1] == n:
        if arr.shape[0] == 0:
            raise ShapeError(name, f"a non-empty batch {expected}", arr.shape)
        check_finite(arr, name, expected)
        return arr, False
    raise ShapeError(name, expected, arr.shape)


def as_vector(x: object, n: int, name: str) -> np.ndarray:
    """Validate a single finite vector of shape (n,).

    Raises:
        ShapeError: another shape, or a NaN or inf.
    """
    arr = as_float_array(x, name)
    if arr.shape != (n,):
        raise ShapeError(name, f"of shape ({n},)", arr.shape)
    check_finite(arr, name, f"of shape ({n},)")
    return arr


def same_batch(arrays: list[tuple[np.ndarray, bool]], names: list[str]) -> tuple[int, bool]:
    """Check that several ``as_batch`` results have the same length; return (N, single).

    Raises:
        ShapeError: single vectors mixed with batches, or batches of different lengths.
    """
    sizes = {a.shape[0] for a, _ in arrays}
    singles = {s for _, s in arrays}
    if len(sizes) != 1 or len(singles) != 1:
        got = ", ".join(f"{n}: {a.shape if not s else a.shape[1:]}"
                        for n, (a, s) in zip(names, arrays, strict=True))
        raise ShapeError(" and ".join(names), "all single vectors or batches of equal length",
                         got)
    return sizes.pop(), singles.pop()


def check_result(values: tuple[np.ndarray, ...], names: str, row: int | None) -> None:
    """Raise :class:`ShapeError` if a computed result overflowed to inf or NaN.

    Finite inputs can still be too large for the arithmetic (a velocity of 1e200 squared);
    the answer is then refused rather than returned as NaN.
    """
    flat = [x for v in values for x in np.asarray(v).ravel().tolist()]
    if not all(map(math.isfinite, flat)):
        raise ShapeError(names, "of magnitudes for which the results stay finite",
                         "an overflow to inf or NaN", row=row)
