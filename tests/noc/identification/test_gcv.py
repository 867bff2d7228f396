"""The O(n) GCV of the smoothing spline against dense linear algebra and scipy's own search."""

import numpy as np
import pytest
from scipy.interpolate import make_smoothing_spline

from noc.identification._gcv import FINE_STEP, gcv_curve, gcv_lambda


def dense(t, y, lam):
    """The hat matrix A of Reinsch's form, built densely: g = A y (I - A = lam Q B^-1 Q^T)."""
    n = len(t)
    h = np.diff(t)
    Q = np.zeros((n, n - 2))
    R = np.zeros((n - 2, n - 2))
    for c in range(n - 2):
        Q[c, c], Q[c + 1, c], Q[c + 2, c] = 1 / h[c], -1 / h[c] - 1 / h[c + 1], 1 / h[c + 1]
        R[c, c] = (h[c] + h[c + 1]) / 3
        if c + 1 < n - 2:
            R[c, c + 1] = R[c + 1, c] = h[c + 1] / 6
    return np.eye(n) - lam * Q @ np.linalg.solve(R + lam * Q.T @ Q, Q.T)


@pytest.fixture
def samples():
    rng = np.random.default_rng(0)
    t = np.sort(rng.uniform(0.0, 2.0, 60))  # uneven spacing
    y = np.column_stack([np.sin(3 * t), np.cos(5 * t)]) + 0.05 * rng.standard_normal((60, 2))
    return t, y


@pytest.mark.parametrize("lam", [1e-7, 1e-4, 1e-2])
def test_residual_trace_and_gcv_are_those_of_the_dense_hat_matrix(samples, lam):
    t, y = samples
    A = dense(t, y, lam)
    gcv, rss, trace = gcv_curve(t, y, np.array([lam]))
    r = y - A @ y
    n = len(t)
    assert rss[0] == pytest.approx(np.sum(r * r, axis=0), rel=1e-9)
    assert trace[0] == pytest.approx(np.trace(np.eye(n) - A), rel=1e-9)
    assert gcv[0] == pytest.approx(n * np.sum(r * r, axis=0) / np.trace(np.eye(n) - A) ** 2,
                                   rel=1e-9)
    # scipy's spline of the same lam has the same values: the same objective and lam
    for j in range(2):
        assert np.abs(make_smoothing_spline(t, y[:, j], lam=lam)(t) - A @ y[:, j]).max() < 1e-9
    # planted fault: another lam's trace is not this one's
    assert not gcv_curve(t, y, np.array([2 * lam]))[2][0] == pytest.approx(trace[0], rel=1e-6)


def test_the_choice_is_the_minimum_of_the_dense_gcv(samples):
    t, y = samples
    lam = gcv_lambda(t, y)
    n = len(t)
    grid = 10.0 ** np.arange(-9.0, 1.0, 0.01)
    for j in range(2):
        ours = gcv_curve(t, y[:, j], np.array([lam[j]]))[0][0, 0]
        around = gcv_curve(t, y[:, j], lam[j] * 10.0 ** (np.array([-1, 1]) * FINE_STEP))[0]
        assert np.all(around[:, 0] >= ours)  # a minimum on the fine grid
        values = []
        for g in grid[::10]:  # the dense route on a grid 0.1 decade apart
            A = dense(t, y, g)
            r = y[:, j] - A @ y[:, j]
            values.append(n * float(r @ r) / np.trace(np.eye(n) - A) ** 2)
        assert ours <= min(values) * (1 + 1e-3)
        # planted fault: a lam ten times off is visibly worse
        assert gcv_curve(t, y[:, j], np.array([10 * lam[j]]))[0][0, 0] > ours * 1.01
