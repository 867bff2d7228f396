"""Base parameters: the independent combinations of the standard parameters that the forces see.

Many standard parameters never enter the actuator forces (the rotational inertia of a body
that only translates), and others enter only in fixed combinations (a point mass at a revolute
joint's axis moves alike on the parent and on the child; two bodies whose points are held
together by a closure). The base parameters theta_b = R theta (b,) are a maximal independent
set of columns of the regressor with the others regrouped onto them:

    Y_a theta = Y_a[:, independent] theta_b   for every consistent state.

They are found numerically (Gautier's method): the regressor is stacked over random consistent
states (:mod:`._sampling`), its columns are scaled to unit norm (columns of norm below 1e-10 of
the largest are exactly zero: those parameters are unidentifiable), and a rank-revealing QR
with column pivoting (``scipy.linalg.qr(..., pivoting=True)``) gives the rank b: the number of
``|R_kk|`` above ``tol |R_00|`` (default 1e-10, amid the gap between rounding, about 1e-15, and
the weakest real directions, about 1e-6 on the test chains). The independent columns are then
chosen for readable names, as in Khalil's regrouping rules: inertias before first moments
before masses, massive bodies before massless ones, then Pinocchio's order, each column kept
if it is independent of those kept before it; if that set is worse conditioned than the
pivoted QR's own (by more than 100x), the pivoted set is used. The regrouping coefficients are
the least-squares ones, with those below 1e-9 (relative to the column norms) set to exactly
zero.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from ..errors import ShapeError
from ..model.chain import ClosedChain, check_chain
from ..validation import as_float_array
from ._sampling import random_states
from .parameters import parameter_names
from .regressor import regressor_batch

__all__ = ["BaseParameters", "base_parameters", "combination_name"]

_ZERO_COLUMN, _DEFAULT_TOL, _CLEAN, _WORSE = 1e-10, 1e-10, 1e-9, 100.0
_KIND_ORDER = {"Ixx": 0, "Ixy": 0, "Iyy": 0, "Ixz": 0, "Iyz": 0, "Izz": 0,
               "mx": 1, "my": 1, "mz": 1, "m": 2, "fv": 3, "fc": 3}


@dataclass(frozen=True)
class BaseParameters:
    """The base parameters of a chain: theta_b = regrouping @ theta.

    Attributes:
        rank: b, the number of base parameters.
        standard_names: the p standard names (:func:`noc.parameter_names`).
        independent: (b,) indices of the standard columns kept (Y_b = Y[..., independent]).
        regrouping: (b, p): theta_b = regrouping @ theta, and regrouping[:, independent] = 1.
        names: (b,) readable combinations, e.g. ``"crank.Iyy + 0.16 knee.m"`` (coefficients
            rounded to 4 significant digits for display; exact ones in ``regrouping``).
        unidentifiable: standard names that enter no base parameter.
        friction: whether the standard set has the friction parameters.
    """

    rank: int
    standard_names: list[str]
    independent: np.ndarray
    regrouping: np.ndarray
    names: list[str]
    unidentifiable: list[str]
    friction: bool = False
    tol: float = field(default=_DEFAULT_TOL, repr=False)

    def base(self, theta: np.ndarray) -> np.ndarray:
        """theta_b = regrouping @ theta: (p,) -> (b,), or (k, p) -> (k, b).

        Raises:
            ShapeError: theta's last axis is not p.
        """
        theta = as_float_array(theta, "theta")
        p = len(self.standard_names)
        if theta.ndim not in (1, 2) or theta.shape[-1] != p:
            raise ShapeError("theta", f"of shape ({p},) or (k, {p})", theta.shape)
        return theta @ self.regrouping.T

    def regressor(self, Y: np.ndarray) -> np.ndarray:
        """The base regressor Y_b = Y[..., independent]: (..., p) -> (..., b).

        Raises:
            ShapeError: Y's last axis is not p.
        """
        Y = as_float_array(Y, "Y")
        p = len(self.standard_names)
        if Y.ndim == 0 or Y.shape[-1] != p:
            raise ShapeError("Y", f"of shape (..., {p})", Y.shape)
        return Y[..., self.independent]


def combination_name(row: np.ndarray, names: list[str], lead: int) -> str:
    """A readable combination: names[lead] first, then the others, e.g. "a.m + 0.16 b.Iyy"."""
    terms = [names[lead]]
    for j in np.flatnonzero(row):
        if j == lead:
            continue
        c = float(row[j])
        sign = "-" if c < 0 else "+"
        mag = abs(c)
        coef = "" if f"{mag:.4g}" == "1" else f"{mag:.4g} "
        terms.append(f"{sign} {coef}{names[j]}")
    return " ".join(terms)


def _preferred(names: list[str], massive: np.ndarray) -> list[int]:
    """Standard column indices in the order of preference for the independent set."""
    def key(j: int) -> tuple[int, int, int]:
        kind = names[j].rsplit(".", 1)[1]
        return (_KIND_ORDER[kind], 0 if massive[j] else 1, j)

    return sorted(range(len(names)), key=key)


def _greedy(R: np.ndarray, order: list[int], tol: float) -> list[int]:
    """The columns of R (unit-norm columns' QR factor) kept in ``order`` while independent."""
    basis = np.zeros((R.shape[0], 0))
    kept = []
    for j in order:
        r = R[:, j] - basis @ (basis.T @ R[:, j])
        r = r - basis @ (basis.T @ r)  # twice is enough (Kahan, Parlett)
        norm = float(np.linalg.norm(r))
        if norm > tol:
            basis = np.column_stack([basis, r / norm])
            kept.append(j)
    return kept


def _condition(R: np.ndarray, cols: list[int]) -> float:
    s = np.linalg.svd(R[:, cols], compute_uv=False)
    return float(s[0] / s[-1]) if s[-1] > 0 else float("inf")


def base_from_stack(W: np.ndarray, names: list[str], massive: np.ndarray, tol: float,
                    friction: bool) -> BaseParameters:
    """The base parameters of a stacked regressor W (rows, p) (see the module notes)."""
    p = W.shape[1]
    norms = np.linalg.norm(W, axis=0)
    nz = np.flatnonzero(norms > _ZERO_COLUMN * norms.max())
    Ws = W[:, nz] / norms[nz]
    R, piv = scipy.linalg.qr(Ws, mode="r", pivoting=True)
    n = R.shape[1]
    R = R[: min(R.shape[0], n)]
    diag = np.abs(np.diag(R))
    b = int(np.count_nonzero(diag > tol * diag[0]))
    # R's columns in the order of nz (undo the pivoting): Ws[:, c] = Q R_un[:, c]
    R_un = np.empty_like(R)
    R_un[:, piv] = R
    order = [int(np.searchsorted(nz, j)) for j in _preferred(names, massive) if j in set(nz)]
    kept = _greedy(R_un, order, tol)
    pivoted = sorted(int(k) for k in piv[:b])
    if len(kept) != b or _condition(R_un, kept) > _WORSE * _condition(R_un, pivoted):
        kept = pivoted
    dep = [c for c in range(n) if c not in set(kept)]
    beta_s = np.linalg.lstsq(R_un[:, kept], R_un[:, dep], rcond=None)[0] if dep else \
        np.zeros((b, 0))
    beta_s[np.abs(beta_s) < _CLEAN] = 0.0
    ind_cols, dep_cols = nz[kept], nz[dep]
    regrouping = np.zeros((b, p))
    regrouping[np.arange(b), ind_cols] = 1.0
    regrouping[:, dep_cols] = beta_s * norms[dep_cols][None, :] / norms[ind_cols][:, None]
    # the independent set in the standard order
    order_b = np.argsort(ind_cols)
    ind_cols, regrouping = ind_cols[order_b], regrouping[order_b]
    unidentifiable = [names[j] for j in range(p) if not regrouping[:, j].any()]
    labels = [combination_name(regrouping[i], names, int(ind_cols[i])) for i in range(b)]
    return BaseParameters(b, list(names), ind_cols.astype(int), regrouping, labels,
                          unidentifiable, bool(friction), float(tol))


def base_parameters(chain: ClosedChain, *, friction: bool = False, samples: int = 200,
                    seed: int = 0, tol: float | None = None) -> BaseParameters:
    """The base parameters of a chain, from its regressor at random consistent states.

    Args:
        chain: the closed chain.
        friction: include the friction parameters of the actuated joints.
        samples: the number of random states stacked (each gives na rows); at least
            ceil(p / na) so that the stack can have full column rank.
        seed: the seed of the random states (numpy's default_rng).
        tol: the rank tolerance, relative to the largest ``|R_kk|`` of the pivoted QR of the
            unit-norm columns; default 1e-10.

    Returns:
        the :class:`BaseParameters`.

    Raises:
        InvalidChain: ``chain`` is not a :class:`noc.ClosedChain`, or no random state near its
            reference configuration closes the loops.
        ShapeError: ``samples`` too small, or ``tol`` not in (0, 1).
        NotConverged: the reference configuration cannot be closed.
    """
    check_chain(chain)
    names = parameter_names(chain, friction=friction)
    p = len(names)
    need = -(-p // chain.na)
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) \
            or samples < need:
        raise ShapeError("samples", f"an integer >= {need} (p = {p} parameters, "
                         f"{chain.na} equations per sample)", samples)
    tol = _DEFAULT_TOL if tol is None else tol
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not 0.0 < tol < 1.0:
        raise ShapeError("tol", "a number in (0, 1)", tol)
    rng = np.random.default_rng(seed)
    qa, dqa, ddqa, guess = random_states(chain, int(samples), rng)
    Y = regressor_batch(chain, qa, dqa, ddqa, guess, False, friction)
    model = chain.model
    massive = np.array([model.inertias[j].mass != 0.0 for j in range(1, model.njoints)
                        for _ in range(10)] + [True] * (p - 10 * (model.njoints - 1)))
    return base_from_stack(Y.reshape(-1, p), names, massive, float(tol), friction)
