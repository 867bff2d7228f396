"""Weighted least squares of the base parameters (private; see :mod:`.identify`)."""

from __future__ import annotations

import numpy as np
import scipy.linalg

from .errors import ExcitationError

__all__ = ["RANK_TOL", "fit"]

#: The data's base regressor is rank-deficient when its smallest singular value (columns
#: scaled to unit norm) is below this fraction of its largest.
RANK_TOL = 1e-10


def _solve(A: np.ndarray, y: np.ndarray, w: np.ndarray, names: list[str]):
    """The weighted least-squares x of A x = y: x, and (s, Vt, D) of the scaled SVD."""
    Aw = A * w[:, None]
    D = np.linalg.norm(Aw, axis=0)
    D[D == 0.0] = 1.0
    # the SVD of the small triangular factor: that of the tall matrix costs 10 times more;
    # the right-hand side as a last column gives Q^T (w y) without forming Q
    b = A.shape[1]
    Rz = scipy.linalg.qr(np.column_stack([Aw / D, w * y]), mode="r", overwrite_a=True,
                         check_finite=False)[0]
    R, qty = Rz[:b, :b], Rz[:b, b]
    U, s, Vt = scipy.linalg.svd(R, check_finite=False)
    small = s <= RANK_TOL * s[0]
    if small.any():
        null = Vt[small]
        weight = np.sqrt(np.sum(null * null, axis=0))  # |projection of e_i on the null space|
        unseen = [names[i] for i in np.flatnonzero(weight > 1e-3)]
        raise ExcitationError(unseen, int(np.count_nonzero(~small)), len(names))
    x = (Vt.T @ ((U.T @ qty) / s)) / D
    return x, s, Vt, D


def fit(Yb: np.ndarray, tau: np.ndarray, weights: np.ndarray | None, names: list[str]):
    """Weighted least squares of tau (n, na) = Yb (n, na, b) x (see the module notes).

    Returns:
        estimate (b,), std (b,), sigma (na,), residual (n, na), rms (na,), condition, and
        the information matrix (b, b), A^T A / s^2 with A the weighted regressor (s^2
        floored at 1e-30 of the mean squared weighted force, for noise-free data).
    """
    n, na, b = Yb.shape
    A, y = Yb.reshape(n * na, b), tau.reshape(-1)
    dof_joint = n - b / na

    def sigmas(r: np.ndarray) -> np.ndarray:
        return np.sqrt(np.sum(r * r, axis=0) / dof_joint)

    if weights is None:  # Gautier's two passes: an ordinary fit gives each joint's sigma
        x, *_ = _solve(A, y, np.ones(n * na), names)
        sig = sigmas(tau - Yb @ x)
        scale = float(np.sqrt(np.mean(tau * tau, axis=0)).max())
        weights = np.broadcast_to(1.0 / np.maximum(sig, 1e-12 * scale + 1e-300), (n, na))
    w = np.ascontiguousarray(weights).reshape(-1)
    x, s, Vt, D = _solve(A, y, w, names)
    r = tau - Yb @ x
    wr = w * r.reshape(-1)
    wy = w * y
    s2 = max(float(wr @ wr) / (n * na - b), 1e-30 * float(wy @ wy) / len(wy), 1e-300)
    cov_diag = np.sum((Vt / s[:, None]) ** 2, axis=0) / (D * D) * s2
    root = s[:, None] * Vt * D  # information = root^T root
    return (x, np.sqrt(cov_diag), sigmas(r), r, np.sqrt(np.mean(r * r, axis=0)),
            float(s[0] / s[-1]), root.T @ root / s2)
