"""The kernel's condition test of Phi_u: the LU's bound where it proves the number small,
the exact number where it does not, and the same decision either way.

The kernel hands a sample back to the Python path when the 1-norm condition number of Phi_u
(of its normal matrix G = Phi_u^T Phi_u with redundant rows) exceeds its threshold ``near``.
It first tries an O(n^2) upper bound of |A^-1|_1 from the LU (cpp/small_lu.hpp): at or below
the threshold it solves with the LU and forms no inverse; above, it forms the inverse and
decides by the exact number, as before. Here each chain's kernel is built three times around
one sample, with ``near``:
- above the bound: accepted by the bound (the LU's solves);
- between the exact number and the bound: the bound cannot prove it, the exact number
  accepts it (the explicit inverse's products);
- below the exact number: handed back.
The two accepted ones give the Python path's forces to 1e-12, and each other's to 1e-13;
a bound that was no upper bound (or a test of it that was skipped) would accept the third.
The chains: the 3-PSP's three cuts and the 3-RPS (square Phi_u, the bound 2 to 8 times the
exact number) and the five-bar (redundant rows; its 2 x 2 normal matrix's bound is exact,
so it has no middle case). The Delta's normal matrix (cond_1 about 1.5e3) takes the QR.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sl
from both_paths import built, close, motion, needs_kernel

import noc
from noc.compiled import chains, loader
from noc.compiled import rows as compiled_rows

pytestmark = needs_kernel


def _bound(A: np.ndarray) -> float:
    """The kernel's bound of |A^-1|_1 by numpy: max of M(L)^-T M(U)^-T e, P A = L U."""
    _, L, U = sl.lu(A)
    MU = -np.abs(U)
    np.fill_diagonal(MU, np.abs(np.diag(U)))
    ML = -np.abs(L)
    np.fill_diagonal(ML, 1.0)
    y = sl.solve_triangular(MU.T, np.ones(len(A)), lower=True)
    return float(sl.solve_triangular(ML.T, y, lower=False).max())


def _kernel(chain: noc.ClosedChain, near: float):
    module = loader._load()[0]
    return module, module.ChainKernel(
        chain.model, compiled_rows.rows_spec(chain), np.asarray(chain.idx_a, dtype=float),
        np.asarray(chain.idx_u, dtype=float), np.asarray(chain.idx_qa, dtype=float),
        chains.mode_rows(chain), chain.tol, chain.max_iter, near)


@pytest.mark.parametrize("name", ["psp3-spherical", "psp3-platform", "psp3-floating",
                                  "3rps-urdf", "fivebar-urdf"])
def test_the_bound_the_exact_number_and_the_hand_back_decide_alike(monkeypatch, name):
    chain = built(name)
    qa, dqa, ddqa = (x[3] for x in motion(chain, 5))
    monkeypatch.setenv("NOC_KERNEL", "python")
    res = noc.inverse_dynamics_result(chain, qa, dqa, ddqa)
    module, probe = _kernel(chain, 1e300)
    Pu = np.reshape(probe.closure_rows(res.q)[1], (-1, chain.nv))[:, chain.idx_u]
    square = Pu.shape[0] == Pu.shape[1]
    A = Pu if square else Pu.T @ Pu
    exact = np.abs(A).sum(axis=0).max() * np.abs(np.linalg.inv(A)).sum(axis=0).max()
    bound = np.abs(A).sum(axis=0).max() * _bound(A)
    assert exact <= bound * (1.0 + 1e-12)
    if not square:  # the normal equations: sqrt(cond_1(G)) against near, below NORMAL_MAX
        assert bound < 1e3
        exact, bound = np.sqrt(exact), np.sqrt(bound)
    nears = {"bound": 1.01 * bound}
    if bound > 1.05 * exact:
        nears["exact"] = np.sqrt(exact * bound)
    else:  # the five-bar's 2 x 2 normal matrix: the bound is the exact number
        assert not square
    taus = {}
    for label, near in nears.items():
        _, kernel = _kernel(chain, near)
        taus[label] = kernel.inverse_closed(res.q, dqa, ddqa)
        assert close(res.tau_a, taus[label], 1e-12), label
    if "exact" in taus:
        assert close(taus["bound"], taus["exact"], 1e-13)
    _, kernel = _kernel(chain, 0.99 * exact)
    with pytest.raises(module.KernelFallback, match="near singular"):
        kernel.inverse_closed(res.q, dqa, ddqa)
