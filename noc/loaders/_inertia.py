"""The one validation of a body's mass and inertia, shared by every loader (URDF and MJCF).

A physical rigid body has a finite mass >= 0 [kg] and a finite, symmetric, positive
semi-definite inertia matrix [kg m^2] whose principal moments satisfy the triangle inequality
(each at most the sum of the other two). Files hold rounded numbers, so both conditions hold up
to :data:`INERTIA_RTOL` of the trace.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..errors import InvalidFile

__all__ = ["INERTIA_RTOL", "check_mass", "check_inertia", "full_inertia"]

#: Tolerance of the inertia checks, relative to the trace of the inertia matrix: the smallest
#: eigenvalue may be down to -INERTIA_RTOL * trace, and each principal moment may exceed the sum
#: of the other two by as much (rounded numbers in files).
INERTIA_RTOL = 1e-6


def check_mass(mass: float, name: str, what: str, line: int | None = None) -> float:
    """``mass`` [kg] if it is finite and >= 0.

    Args:
        mass: the mass [kg].
        name: the file, for errors.
        what: the body and the element, for errors (``'link "arm"'``, ``'<body arm> mass'``).
        line: the line of the element, or ``None``.

    Raises:
        InvalidFile: a mass that is not finite or is negative.
    """
    if not math.isfinite(mass):
        raise InvalidFile(name, f"{what}: mass {mass} is not finite; give a finite mass [kg]",
                          line)
    if mass < 0.0:
        raise InvalidFile(name, f"{what}: mass {mass:g} kg is negative; a mass must be >= 0 "
                          "(0 for a massless link)", line)
    return mass


def full_inertia(ixx: float, iyy: float, izz: float, ixy: float = 0.0, ixz: float = 0.0,
                 iyz: float = 0.0) -> np.ndarray:
    """The symmetric 3x3 inertia matrix [kg m^2] of its six entries."""
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]], dtype=float)


def check_inertia(matrix: np.ndarray | Sequence[Sequence[float]], name: str, what: str,
                  line: int | None = None) -> np.ndarray:
    """``matrix`` (3, 3) [kg m^2] if it is a physical inertia, else :class:`InvalidFile`.

    Args:
        matrix: the inertia matrix about the centre of mass, (3, 3) [kg m^2].
        name: the file, for errors.
        what: the body and the element, for errors.
        line: the line of the element, or ``None``.

    Raises:
        InvalidFile: an entry that is not finite, a matrix that is not symmetric (beyond
            ``INERTIA_RTOL`` of its trace) or not positive semi-definite, or principal
            moments that violate the triangle inequality.
    """
    m = np.asarray(matrix, dtype=float)
    if m.shape != (3, 3) or not np.all(np.isfinite(m)):
        raise InvalidFile(name, f"{what}: the inertia entries must be finite numbers [kg m^2]",
                          line)
    tol = INERTIA_RTOL * max(float(np.abs(np.diag(m)).sum()), np.finfo(float).tiny)
    if float(np.abs(m - m.T).max()) > tol:
        raise InvalidFile(name, f"{what}: the inertia matrix is not symmetric; give one value "
                          "per pair (ixy = iyx, ...)", line)
    moments = np.linalg.eigvalsh(0.5 * (m + m.T))  # principal moments, ascending [kg m^2]
    shown_moments = [float(f"{v:.6g}") for v in moments]
    if moments[0] < -tol:
        raise InvalidFile(name, f"{what}: the inertia matrix is not positive semi-definite "
                          f"(principal moments {shown_moments} kg m^2); a physical inertia "
                          "has moments >= 0", line)
    if moments[2] > moments[0] + moments[1] + tol:
        raise InvalidFile(name, f"{what}: the principal moments {shown_moments} kg m^2 "
                          "violate the triangle inequality (the largest exceeds the sum of the "
                          "other two), which no physical body can have", line)
    return m
