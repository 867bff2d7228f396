"""Small dense solves for the passive block Phi_u (private).

:class:`PassiveFactor` factorises Phi_u (nc, nu) once per sample and answers the three solves
the NOC needs: X = Phi_u^+ Phi_a (the complement, eq. 9-11), Phi_u^+ b (accelerations) and
(Phi_u^+)^T c (closure forces). Phi_u needs full column rank (nc >= nu); rows may be redundant.

* square (nc = nu, every cut of the 3-PSP, the floating rod): LU with partial pivoting
  (LAPACK ``dgetrf``) and the inverse from its factors (``dgetri``); the 1-norm condition
  number |Phi_u|_1 |Phi_u^-1|_1 follows exactly from the two.
* more rows than columns (a planar loop closed by a 3-D point): the normal equations,
  Phi_u^+ = (Phi_u^T Phi_u)^-1 Phi_u^T by LU, while Phi_u^T Phi_u is well conditioned
  (:data:`NORMAL_MAX`); else QR (``dgeqrf``/``dorgqr``), Phi_u^+ = R^-1 Q^T (``dtrtri``).
  Either equals the pseudo-inverse when Phi_u has full column rank; the condition number
  follows from the matrix and its inverse.
* only when the cheap estimate is within a factor :data:`GUARD` of the threshold, or a
  factorisation fails: the SVD, which decides by the exact 2-norm condition number (as
  documented for :class:`~noc.errors.SingularConfiguration`) and, if the configuration is
  accepted, solves with the pseudo-inverse.

The cheap figures are 1-norm condition numbers (exact for LU, an estimate for QR), within a
factor nu of the 2-norm one; GUARD covers that and the estimator's slack, so the decision is
the SVD's.

The solves are products with the explicit (pseudo-)inverse, nu x nc: LAPACK's solves with
several right-hand sides (``dgetrs``, ``dtrtrs``) go through OpenBLAS's threaded triangular
solve, which on a busy machine waits milliseconds for its threads even for a 6 x 6 matrix;
the factorisations and small products are single-threaded.

:func:`spd_solve` solves with a symmetric positive definite matrix (the generalized inertia
I) by Cholesky and two triangular solves.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import lapack

from .errors import SingularConfiguration

#: The cheap estimate must be below threshold / GUARD, else the SVD decides.
GUARD = 1e3

#: Normal equations only while cond_1(Phi_u^T Phi_u) is below this (their error grows with
#: it: about 1e3 eps here); above it QR, whose error grows with cond(Phi_u) only.
NORMAL_MAX = 1e3

_UPPER: dict[int, np.ndarray] = {}


def _upper(n: int) -> np.ndarray:
    """A cached (n, n) mask of the upper triangle (np.triu costs microseconds)."""
    mask = _UPPER.get(n)
    if mask is None:
        mask = _UPPER[n] = np.triu(np.ones((n, n)))
    return mask


def least_squares(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The least-squares solution of A x = b, A (m, n) with m >= n; minimum-norm if singular.

    For Newton's steps: one LU solve (``dgesv``; of the normal equations when m > n), and
    the SVD (``numpy.linalg.lstsq``, relative cut-off 1e-12) where that fails or the step is
    out of proportion (|x| |A| > 1e10 |b|: A is nearly singular there, as Newton's iterates
    may be).
    """
    m, n = A.shape
    if n == 0:
        return np.zeros(0)
    if m >= n:
        M, rhs = (A, b) if m == n else (A.T @ A, A.T @ b)
        _, _, x, info = lapack.dgesv(M, rhs)
        if info == 0:
            xx, bb = float(x @ x), float(b @ b)
            scale = float(np.abs(A).max())
            if math.isfinite(xx) and xx * scale * scale <= 1e20 * bb:
                return x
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

    __slots__ = ("Phi_u", "condition_estimate", "kind", "pinv", "shape", "threshold", "_q")

    def __init__(self, Phi_u: np.ndarray, q: np.ndarray | None, threshold: float):
        nc, nu = Phi_u.shape
        A = Phi_u
        if nc == nu and nu:  # the common case first
            lu, piv, info = lapack.dgetrf(A)
            if info == 0:
                inv, info = lapack.dgetri(lu, piv)
                # the exact 1-norm condition number, from the inverse at hand
                cond = lapack.dlange("1", A) * lapack.dlange("1", inv) if info == 0 else 0.0
                if info == 0 and GUARD * cond < threshold:  # False for NaN
                    self.kind, self.pinv, self.condition_estimate = "lu", inv, cond
                    return
        self.shape = (nc, nu)
        #: the matrix factorised (kept for the range checks of redundant rows)
        self.Phi_u = A
        self.threshold = threshold
        self._q = q
        self.kind = "empty"
        self.condition_estimate = 1.0
        if nu == 0:
            #: the (pseudo-)inverse of Phi_u, (nu, nc)
            self.pinv = np.zeros((nu, nc))
            return
        if nc > nu:
            # normal equations while they are well conditioned (cheap for a few columns)
            G = A.T @ A
            lu, piv, info = lapack.dgetrf(G)
            if info == 0:
                G_inv, info = lapack.dgetri(lu, piv)
                cond = lapack.dlange("1", G) * lapack.dlange("1", G_inv) if info == 0 else 0.0
                # cond_2(Phi_u)^2 = cond_2(G) <= nu cond_1(G)
                if info == 0 and cond < NORMAL_MAX and GUARD * math.sqrt(nu * cond) < threshold:
                    self.kind, self.pinv = "normal", G_inv @ A.T
                    self.condition_estimate = math.sqrt(cond)
                    return
            qr, tau, _, info = lapack.dgeqrf(A)
            if info == 0:
                R = qr[:nu] * _upper(nu)
                R_inv, info = lapack.dtrtri(R)
                cond = lapack.dlange("1", R) * lapack.dlange("1", R_inv) if info == 0 else 0.0
                if info == 0 and GUARD * cond < threshold:
                    Q, _, info = lapack.dorgqr(qr, tau)
                    if info == 0:
                        self.kind, self.pinv = "qr", (R_inv * _upper(nu)) @ Q[:, :nu].T
                        self.condition_estimate = cond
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
        self.kind, self.pinv = "svd", (Vt.T / s) @ U.T
        self.condition_estimate = cond

    def solve(self, b: np.ndarray) -> np.ndarray:
        """Solve: x = Phi_u^+ b, (nu,) for b (nc,), (nu, k) for b (nc, k)."""
        return self.pinv @ b

    def solve_transpose(self, c: np.ndarray) -> np.ndarray:
        """Solve: y = (Phi_u^+)^T c, (nc,) for c (nu,), the least-norm y with Phi_u^T y = c."""
        return self.pinv.T @ c


class MinimumNormFactor:
    """Phi_u (nc, nu) of known rank r < nu (a chain with nu - r idle coordinates), by the SVD.

    The solves are minimum-norm: ``pinv`` is the pseudo-inverse truncated at rank r, so that
    Phi_u^+ b is orthogonal to the idle directions null(Phi_u), whose orthonormal basis is
    ``null`` (nu, nu - r). The condition number is that of the r non-zero singular values.

    Raises:
        SingularConfiguration: it exceeds ``threshold``, or singular value r + 1 is not zero
            (the rank differs from the reference's: the idle structure changed here).
    """

    __slots__ = ("Phi_u", "condition_estimate", "kind", "null", "pinv", "threshold", "_q")

    def __init__(self, Phi_u: np.ndarray, q: np.ndarray | None, threshold: float, rank: int):
        self.Phi_u, self.threshold, self._q, self.kind = Phi_u, threshold, q, "svd"
        nu = Phi_u.shape[1]
        qq = np.zeros(0) if q is None else q
        try:
            U, s, Vt = np.linalg.svd(Phi_u)
        except np.linalg.LinAlgError:
            raise SingularConfiguration(qq, float("inf"), threshold) from None
        if rank == 0:
            self.pinv, self.null = np.zeros((nu, Phi_u.shape[0])), Vt.T.copy()
            self.condition_estimate = 1.0
            return
        cond = float(s[0] / s[rank - 1]) if s[rank - 1] > 0.0 else float("inf")
        if not math.isfinite(cond) or cond > threshold:
            raise SingularConfiguration(qq, cond, threshold)
        if s.size > rank and s[rank] > 1e-8 * s[0]:
            raise SingularConfiguration(qq, float("inf"), threshold, what=(
                f"Phi_u (its rank is above {rank}, the reference's: the idle coordinates "
                "are not free here)"))
        self.pinv = (Vt[:rank].T / s[:rank]) @ U[:, :rank].T
        #: an orthonormal basis of null(Phi_u), (nu, nu - rank)
        self.null = Vt[rank:].T.copy()
        self.condition_estimate = cond

    def solve(self, b: np.ndarray) -> np.ndarray:
        """The minimum-norm least-squares x = Phi_u^+ b, (nu,) or (nu, k)."""
        return self.pinv @ b

    def solve_transpose(self, c: np.ndarray) -> np.ndarray:
        """Solve: y = (Phi_u^+)^T c, (nc,), the least-norm y with Phi_u^T y = c."""
        return self.pinv.T @ c


def minimum_norm(A: np.ndarray, b: np.ndarray, rank: int) -> np.ndarray:
    """Solve: x = A^+ b, A's pseudo-inverse truncated at ``rank`` (Newton with idle joints)."""
    if A.shape[1] == 0 or rank == 0:
        return np.zeros(A.shape[1])
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    return Vt[:rank].T @ ((U[:, :rank].T @ b) / s[:rank])


def spd_solve(inertia: np.ndarray, rhs: np.ndarray, q: np.ndarray,
              symmetric: bool = False) -> np.ndarray:
    """The x with I x = rhs for a symmetric positive definite I (na, na), by Cholesky.

    I is symmetrized first unless ``symmetric`` says it already is.

    Raises:
        SingularConfiguration: I is not positive definite (its condition number is reported).
    """
    sym = inertia if symmetric else 0.5 * (inertia + inertia.T)
    c, info = lapack.dpotrf(sym, lower=1)
    if info == 0:  # two triangular solves; LAPACK's would thread (see noc._linalg)
        y, info = lapack.dtrtrs(c, rhs, lower=1)
        if info == 0:
            x, info = lapack.dtrtrs(c, y, lower=1, trans=1)
            if info == 0:
                return x
    eig = np.linalg.eigvalsh(sym)
    cond = float("inf") if eig[0] <= 0 else float(eig[-1] / eig[0])
    raise SingularConfiguration(q, cond, float("inf"),
                                what="the generalized inertia I (not positive definite)")
