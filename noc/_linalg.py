"""Small dense solves for the passive block Phi_u (private).

:class:`PassiveFactor` factorises Phi_u (nc, nu) once per sample and answers the three solves
the NOC needs: X = Phi_u^+ Phi_a (the complement, eq. 9-11), Phi_u^+ b (accelerations) and
(Phi_u^+)^T c (closure forces). Phi_u needs full column rank (nc >= nu); rows may be redundant.

* square (nc = nu, every cut of the 3-PSP, the floating rod): LU with partial pivoting
  (LAPACK ``dgetrf``); the condition is estimated from the factors (``dgecon``, 1-norm).
* more rows than columns (a planar loop closed by a 3-D point): QR (``dgeqrf``/``dorgqr``);
  the condition is estimated from R (``dtrcon``). The least-squares solution equals the
  pseudo-inverse's when Phi_u has full column rank.
* only when the cheap estimate is within a factor :data:`GUARD` of the threshold, or a
  factorisation fails: the SVD, which decides by the exact 2-norm condition number (as
  documented for :class:`~noc.errors.SingularConfiguration`) and, if the configuration is
  accepted, solves with the pseudo-inverse.

The estimates are of the 1-norm condition number, which is within a factor nu of the 2-norm
one; GUARD covers that and the estimator's own slack, so the decision is the SVD's.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import lapack

from .errors import SingularConfiguration

#: The cheap estimate must be below threshold / GUARD, else the SVD decides.
GUARD = 1e3


def least_squares(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The least-squares solution of A x = b, A (m, n) with m >= n; minimum-norm if singular.

    LU (square) or QR, falling back to the SVD (``numpy.linalg.lstsq``) where A is
    rank deficient or badly conditioned (Newton's iterates may be).
    """
    m, n = A.shape
    if n == 0:
        return np.zeros(0)
    if m >= n:
        try:
            f = PassiveFactor(A, None, 1e10)
        except SingularConfiguration:
            f = None
        if f is not None and f.kind != "svd":
            return f.solve(b)
    return np.linalg.lstsq(A, b, rcond=1e-12)[0]


class PassiveFactor:
    """A factorisation of Phi_u (nc, nu) with its condition guarded.

    Args:
        Phi_u: the passive block, (nc, nu), nc >= nu.
        q: the configuration (for the error message), or None.
        threshold: largest 2-norm condition number accepted.

    Raises:
        SingularConfiguration: the condition number of Phi_u exceeds ``threshold`` (or Phi_u
            has fewer rows than columns).
    """

    def __init__(self, Phi_u: np.ndarray, q: np.ndarray | None, threshold: float):
        nc, nu = Phi_u.shape
        self.shape = (nc, nu)
        self.threshold = threshold
        self._q = q
        self.kind = "empty"
        self.condition_estimate = 1.0
        if nu == 0:
            return
        A = np.asfortranarray(Phi_u)
        if nc == nu:
            lu, piv, info = lapack.dgetrf(A)
            if info == 0:
                rcond, info = lapack.dgecon(lu, lapack.dlange("1", A))
                if info == 0 and rcond * threshold > GUARD:
                    self.kind, self._lu, self._piv = "lu", lu, piv
                    self.condition_estimate = 1.0 / rcond
                    return
        elif nc > nu:
            qr, tau, _, info = lapack.dgeqrf(A)
            if info == 0:
                R = np.triu(qr[:nu])
                rcond, info = lapack.dtrcon(R, norm="1", uplo="U")
                if info == 0 and rcond * threshold > GUARD:
                    Q, _, info = lapack.dorgqr(qr, tau)
                    if info == 0:
                        self.kind, self._Q, self._R = "qr", Q[:, :nu], R
                        self.condition_estimate = 1.0 / rcond
                        return
        self._svd(Phi_u)

    def _svd(self, Phi_u: np.ndarray) -> None:
        q = np.zeros(0) if self._q is None else self._q
        if Phi_u.shape[0] < Phi_u.shape[1]:
            raise SingularConfiguration(q, float("inf"), self.threshold)
        try:
            U, s, Vt = np.linalg.svd(Phi_u, full_matrices=False)
        except np.linalg.LinAlgError:  # LAPACK did not converge: treat as singular
            raise SingularConfiguration(q, float("inf"), self.threshold) from None
        cond = float(s[0] / s[-1]) if s[-1] > 0.0 else float("inf")
        if not np.isfinite(cond) or cond > self.threshold:
            raise SingularConfiguration(q, cond, self.threshold)
        self.kind, self._pinv = "svd", (Vt.T / s) @ U.T
        self.condition_estimate = cond

    def solve(self, b: np.ndarray) -> np.ndarray:
        """Solve: x = Phi_u^+ b, (nu,) for b (nc,), (nu, k) for b (nc, k)."""
        if self.kind == "lu":
            x, _ = lapack.dgetrs(self._lu, self._piv, b)
            return x
        if self.kind == "qr":
            x, _ = lapack.dtrtrs(self._R, self._Q.T @ b)
            return x
        if self.kind == "svd":
            return self._pinv @ b
        return np.zeros((0, *b.shape[1:]))

    def solve_transpose(self, c: np.ndarray) -> np.ndarray:
        """Solve: y = (Phi_u^+)^T c, (nc,) for c (nu,), the least-norm y with Phi_u^T y = c."""
        if self.kind == "lu":
            y, _ = lapack.dgetrs(self._lu, self._piv, c, trans=1)
            return y
        if self.kind == "qr":
            z, _ = lapack.dtrtrs(self._R, c, trans=1)
            return self._Q @ z
        if self.kind == "svd":
            return self._pinv.T @ c
        return np.zeros(self.shape[0])
