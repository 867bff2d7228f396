"""The compiled fast path of the 3-PSP: exact NOC dynamics in numba.

For control loops, long trajectories and sweeps.

- :class:`FastDynamics` (:mod:`.dynamics`): inverse and forward dynamics, one sample or a batch;
- :mod:`.layout`: the one owner of the kernels' parameter vector, work buffer and status codes;
- the kernels: :mod:`._linalg` (small LU and solves), :mod:`._pose` (closed-form kinematics and
  rates, the task-space state), :mod:`._dynamics` (forces and eq. 33).
"""

from __future__ import annotations

from .dynamics import PARALLEL_MIN, FastDynamics
from .layout import pack

__all__ = ["PARALLEL_MIN", "FastDynamics", "pack"]
