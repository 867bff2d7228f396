"""Rotation matrices to unit quaternions (x, y, z, w), w >= 0, as Eigen converts them.

Private to psp3_pin: the floating cut's closed form writes its platform's orientation as a
quaternion. :func:`_quaternion` converts one matrix in scalar arithmetic (the one-sample
closed form), :func:`_quaternions` a batch in numpy; the compiled
``psp3_pin.fast._pose._quaternion_into`` repeats the scalar arithmetic term for term.
"""

from __future__ import annotations

import math

import numpy as np


def _quaternion(m: list[float]) -> tuple[float, float, float, float]:
    """The unit quaternion (x, y, z, w), w >= 0, of one rotation matrix given row by row (9).

    :func:`_quaternions` for one matrix in scalar arithmetic (one sample's closed form runs
    at every generic noc call; the numpy and Eigen routes cost more than the arithmetic).
    """
    m00, m01, m02, m10, m11, m12, m20, m21, m22 = m
    trace = m00 + m11 + m22
    if trace > 0.0:
        t = math.sqrt(trace + 1.0)
        h = 0.5 / t
        x, y, z, w = (m21 - m12) * h, (m02 - m20) * h, (m10 - m01) * h, 0.5 * t
    else:  # from the largest diagonal entry
        M = ((m00, m01, m02), (m10, m11, m12), (m20, m21, m22))
        i = 1 if m11 > m00 else 0
        i = 2 if m22 > M[i][i] else i
        j, k = (i + 1) % 3, (i + 2) % 3
        t = math.sqrt(M[i][i] - M[j][j] - M[k][k] + 1.0)
        v = [0.0, 0.0, 0.0]
        v[i] = 0.5 * t
        h = 0.5 / t
        w = (M[k][j] - M[j][k]) * h
        v[j] = (M[j][i] + M[i][j]) * h
        v[k] = (M[k][i] + M[i][k]) * h
        x, y, z = v
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if w < 0.0:
        n = -n
    return x / n, y / n, z / n, w / n


def _quaternions(rotation: np.ndarray) -> np.ndarray:
    """Unit quaternions (x, y, z, w), w >= 0, of rotation matrices (..., 3, 3) -> (..., 4).

    Eigen's conversion (``pin.Quaternion(R)``: from the trace where it is positive, else from
    the largest diagonal entry), normalised, for all the matrices at once.
    """
    R = np.reshape(rotation, (-1, 3, 3))
    quat = np.empty((R.shape[0], 4))
    trace = np.trace(R, axis1=1, axis2=2)
    pos = trace > 0.0
    t = np.sqrt(trace[pos] + 1.0)
    Rp = R[pos]
    half = 0.5 / t
    quat[pos, 3] = 0.5 * t
    quat[pos, 0] = (Rp[:, 2, 1] - Rp[:, 1, 2]) * half
    quat[pos, 1] = (Rp[:, 0, 2] - Rp[:, 2, 0]) * half
    quat[pos, 2] = (Rp[:, 1, 0] - Rp[:, 0, 1]) * half
    for k in np.flatnonzero(~pos):  # rare here: a rotation of more than 90 degrees
        M = R[k]
        i = 1 if M[1, 1] > M[0, 0] else 0
        i = 2 if M[2, 2] > M[i, i] else i
        j, m = (i + 1) % 3, (i + 2) % 3
        tk = math.sqrt(M[i, i] - M[j, j] - M[m, m] + 1.0)
        quat[k, i] = 0.5 * tk
        tk = 0.5 / tk
        quat[k, 3] = (M[m, j] - M[j, m]) * tk
        quat[k, j] = (M[j, i] + M[i, j]) * tk
        quat[k, m] = (M[m, i] + M[i, m]) * tk
    quat /= np.linalg.norm(quat, axis=1)[:, None]
    quat[quat[:, 3] < 0.0] *= -1.0
    return quat.reshape(*np.shape(rotation)[:-2], 4)
