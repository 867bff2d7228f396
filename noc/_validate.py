"""Deprecated private alias of :mod:`noc.validation` (kept for old imports; use that)."""

from .validation import as_batch, as_float_array, as_vector, check_finite, check_result, same_batch

__all__ = ["as_batch", "as_float_array", "as_vector", "check_finite", "check_result",
           "same_batch"]
