"""The kernel's small LU (``cpp/small_lu.hpp``) against LAPACK (numpy), through ``small_lu``.

The kernel factors Phi_u, its normal matrix and the mode block with its own LU with partial
pivoting (LAPACK's dgetf2 in plain loops), for their inverse (the exact 1-norm condition
number), the tangent, the Newton step and the mode's sign. Here, on matrices of the sizes
the kernel meets (1 to 16) and on the cases that decide a branch:
- the inverse, the solve of several right-hand sides and of one, the transposed solve
  (A^T x = b, for the multipliers) and the determinant agree with numpy's to rounding (the
  residual |A X - B| to 1e-12 of |A| |X|);
- the O(n^2) bound of |A^-1|_1 (which spares the kernel the explicit inverse when it proves
  the condition number small) is an upper bound, and not a loose one on well conditioned
  matrices; a planted bound that is too small would fail here;
- a matrix that needs a row swap (a zero on the diagonal) is solved, and the swaps' sign is
  the determinant's;
- an exactly singular matrix (a zero column, two equal rows) and one with a NaN are refused
  (False, determinant 0), as LAPACK's dgetrf reports info > 0;
- a matrix of the wrong shape is a clear error, not a read out of bounds.
"""

from __future__ import annotations

import numpy as np
import pytest
from both_paths import needs_kernel

pytestmark = needs_kernel


@pytest.fixture(scope="module")
def small_lu():
    from noc import _kernel
    return _kernel.small_lu


def _check(small_lu, A: np.ndarray, B: np.ndarray) -> None:
    ok, det, inv, X, x, xt, bound = small_lu(A, B)
    assert ok
    n = A.shape[0]
    scale = np.abs(A).max()
    inv, X = np.reshape(inv, (n, n)), np.reshape(X, B.shape)  # eigenpy: (1, 1) as (1,)
    assert np.abs(A @ inv - np.eye(n)).max() <= 1e-12 * n * scale * np.abs(inv).max()
    assert np.abs(A @ X - B).max() <= 1e-12 * n * scale * np.abs(X).max()
    assert np.abs(A @ x - B[:, 0]).max() <= 1e-12 * n * scale * np.abs(x).max()
    assert np.abs(A.T @ xt - B[:, 0]).max() <= 1e-12 * n * scale * np.abs(xt).max()
    exact = np.abs(np.linalg.inv(A)).sum(axis=0).max()
    assert bound >= exact * (1.0 - 1e-12)
    assert np.allclose(inv, np.linalg.inv(A), rtol=1e-10, atol=1e-12 * np.abs(inv).max())
    assert det == pytest.approx(np.linalg.det(A), rel=1e-10)


@pytest.mark.parametrize("n", [1, 2, 3, 4, 6, 9, 12, 16])
def test_random_matrices_agree_with_lapack(small_lu, n):
    rng = np.random.default_rng(n)
    for _ in range(20):
        A = rng.standard_normal((n, n)) * rng.uniform(0.1, 10.0)
        _check(small_lu, A, rng.standard_normal((n, 3)))


def test_the_bound_is_exact_on_triangular_and_tight_on_diagonally_dominant_matrices(small_lu):
    """On an upper triangular matrix with non-positive entries off a positive diagonal, the
    comparison matrix's inverse has the inverse's magnitudes: the bound is |A^-1|_1 itself;
    on diagonally dominant matrices it stays within a small factor of it."""
    A = np.array([[2.0, -1.0, -0.5], [0.0, 4.0, -2.0], [0.0, 0.0, 1.0]])  # its own M(A)
    bound = small_lu(A, np.eye(3))[-1]
    assert bound == pytest.approx(np.abs(np.linalg.inv(A)).sum(axis=0).max(), rel=1e-14)
    rng = np.random.default_rng(3)
    for n in (3, 6, 12):
        A = rng.standard_normal((n, n)) + 2.0 * n * np.eye(n)
        bound = small_lu(A, np.eye(n))[-1]
        exact = np.abs(np.linalg.inv(A)).sum(axis=0).max()
        assert exact * (1.0 - 1e-12) <= bound <= 4.0 * exact


def test_a_zero_pivot_is_swapped_and_signed(small_lu):
    A = np.array([[0.0, 2.0, 1.0], [1.0, 0.0, 0.0], [0.0, 0.0, 3.0]])
    _check(small_lu, A, np.eye(3))
    ok, det, *_ = small_lu(A, np.eye(3))
    assert ok and det == pytest.approx(-6.0, rel=1e-15)
    P = np.array([[0.0, 1.0], [1.0, 0.0]])  # a permutation: det -1
    assert small_lu(P, np.eye(2))[1] == -1.0


def test_ill_conditioned_but_regular_matrices_are_factored(small_lu):
    """A Hilbert matrix (cond about 1e10 at n = 7): factored, its residual small."""
    n = 7
    A = 1.0 / (np.arange(n)[:, None] + np.arange(n)[None, :] + 1.0)
    ok, det, inv, X, x, xt, bound = small_lu(A, np.ones((n, 2)))
    assert ok
    assert bound >= np.abs(np.linalg.inv(A)).sum(axis=0).max() * (1.0 - 1e-6)
    assert np.abs(A @ np.reshape(X, (n, 2)) - 1.0).max() < 1e-5
    assert det == pytest.approx(np.linalg.det(A), rel=1e-5)


@pytest.mark.parametrize("A", [
    np.array([[1.0, 0.0], [2.0, 0.0]]),                           # a zero column
    np.array([[1.0, 2.0, 3.0], [1.0, 2.0, 3.0], [0.0, 1.0, 5.0]]),  # two equal rows
    np.zeros((4, 4)),
    np.array([[np.nan, 1.0], [1.0, 1.0]]),
    np.array([[1.0, 1.0], [1.0, np.nan]]),
], ids=["zero column", "equal rows", "zero", "nan first", "nan last"])
def test_singular_or_nan_matrices_are_refused(small_lu, A):
    ok, det, inv, X, x, xt, bound = small_lu(A, np.ones((A.shape[0], 1)))
    assert not ok
    assert det == 0.0
    assert np.size(inv) == 0 and np.size(X) == 0 and np.size(x) == 0 and np.size(xt) == 0
    assert np.isnan(bound)


def test_a_wrong_shape_is_a_clear_error(small_lu):
    with pytest.raises(ValueError, match="square A"):
        small_lu(np.ones((2, 3)), np.ones((2, 1)))
    with pytest.raises(ValueError, match="square A"):
        small_lu(np.eye(3), np.ones((2, 1)))
