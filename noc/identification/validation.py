"""Held-out validation of an identification: k-fold over time blocks.

The samples fitted are cut into ``folds`` contiguous blocks of time (blocks, not a random
split: neighbouring samples are correlated through the motion and the derivatives' spline, so
a random split would test on samples that the fit has all but seen). For each block, the
base parameters are identified on the other blocks (:func:`noc.identify`'s weighted least
squares on the same regressor), the consistent set is fitted to them
(:meth:`noc.Identification.consistent`), and the three models predict the held-out block's
forces:

- the **base** estimate, Y_b theta_b;
- the **consistent** standard set, Y_b R theta (friction included);
- the **nominal** model, Y_b R theta_nominal (the chain's own inertias; friction zero, or the
  nominal friction given).

The result is each model's RMS prediction error per joint over all held-out samples (every
sample used is held out once). The derivatives come from the whole record (the spline is fitted
once, as in :func:`noc.identify`), so they are not independent of the other blocks within the
spline's support, a few samples at each block's edge.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..dynamics.friction import Friction
from ..errors import ShapeError
from ..model.chain import ClosedChain
from .consistent import PRIOR
from .identify import Identification, identify, prepare
from .identify import fitted as _fitted
from .parameters import parameters

__all__ = ["FOLDS", "MODELS", "CrossValidation", "cross_validate", "identify_and_validate"]

#: The default number of time blocks.
FOLDS = 5
#: The models compared, in the order of :attr:`CrossValidation.rms`.
MODELS = ("base", "consistent", "nominal")


@dataclass(frozen=True)
class CrossValidation:
    """Held-out prediction errors of the base, consistent and nominal models.

    Attributes:
        rms: RMS prediction error per model (rows in :data:`MODELS` order) and joint, (3, na)
            [N or N m].
        folds: the number of time blocks.
        samples: the held-out samples (all samples used), int.
        blocks: each block's first and last time, (folds, 2) [s] (or sample indices without t).
        identification: the identification of all the samples (what :func:`noc.identify`
            returns for the same arguments).
    """

    rms: np.ndarray
    folds: int
    samples: int
    blocks: np.ndarray
    identification: Identification = field(repr=False, compare=False)

    def table(self, joints: list[str], unit: str = "N") -> str:
        """The RMS errors side by side, one row per model."""
        lines = [f"{'held-out RMS [' + unit + ']':<24s}" + "".join(f"{j:>12s}" for j in joints)]
        for name, row in zip(MODELS, self.rms, strict=True):
            lines.append(f"  {name + ' model':<22s}" + "".join(f"{v:12.4g}" for v in row))
        return "\n".join(lines)


def cross_validate(chain: ClosedChain, qa: np.ndarray, tau_a: np.ndarray, *,
                   t: np.ndarray | None = None, dqa: np.ndarray | None = None,
                   ddqa: np.ndarray | None = None, friction: bool = False,
                   smoothing: float | str | None = None, base=None,
                   weights: str | np.ndarray = "auto", q_guess: np.ndarray | None = None,
                   reversal_window: float | None = None, folds: int = FOLDS,
                   nominal_friction: Friction | None = None,
                   prior: float = PRIOR) -> CrossValidation:
    """k-fold validation over time blocks (see the module notes).

    Args:
        chain, qa, tau_a: as in :func:`noc.identify`, and so are the keywords ``t``, ``dqa``,
            ``ddqa``, ``friction``, ``smoothing``, ``base``, ``weights``, ``q_guess`` and
            ``reversal_window``.
        folds: the number of blocks, >= 2; each training set must still hold 3 equations per
            base parameter.
        nominal_friction: the nominal model's friction (default none).
        prior: the consistent set's prior weight (:meth:`noc.Identification.consistent`).

    Returns:
        the :class:`CrossValidation`, with the identification of all the samples (the
        regressor is computed once for both).

    Raises:
        ShapeError: folds not an integer >= 2, or too few samples for it; and what
            :func:`noc.identify` raises.
    """
    if isinstance(folds, bool) or not isinstance(folds, (int, np.integer)) or folds < 2:
        raise ShapeError("folds", "an integer >= 2", repr(folds))
    prep = prepare(chain, qa, tau_a, t=t, dqa=dqa, ddqa=ddqa, friction=friction,
                   smoothing=smoothing, base=base, weights=weights, q_guess=q_guess,
                   reversal_window=reversal_window)
    m = len(prep.tau)
    b, na = prep.base.rank, chain.na
    if (m - m // folds - 1) * na < 3 * b or m < 2 * folds:
        raise ShapeError("folds", f"at most {max(2, m // max(1, -(-3 * b // na)))} blocks for "
                         f"{m} samples and {b} base parameters", folds)
    if friction:
        nominal_friction = Friction() if nominal_friction is None else nominal_friction
    nominal = prep.base.base(parameters(chain, friction=nominal_friction if friction else None))
    edges = np.linspace(0, m, folds + 1).round().astype(int)
    sq = np.zeros((3, na))
    times = np.flatnonzero(prep.used) if t is None else np.asarray(t, dtype=float)[prep.used]
    blocks = np.empty((folds, 2))
    for k in range(folds):
        test = np.zeros(m, dtype=bool)
        test[edges[k]:edges[k + 1]] = True
        ident = _fitted(prep, ~test)
        consistent = ident.consistent(prior=prior)
        Yt, tau = prep.Yb[test], prep.tau[test]
        for row, theta_b in enumerate((ident.estimate, prep.base.base(consistent.theta),
                                       nominal)):
            r = tau - Yt @ theta_b
            sq[row] += np.sum(r * r, axis=0)
        blocks[k] = times[edges[k]], times[edges[k + 1] - 1]
    return CrossValidation(np.sqrt(sq / m), int(folds), int(m), blocks,
                           _fitted(prep, np.ones(m, dtype=bool)))


def identify_and_validate(chain: ClosedChain, qa: np.ndarray, tau_a: np.ndarray, *,
                          folds: int, prior: float = PRIOR, **options
                          ) -> tuple[Identification, CrossValidation | None, str | None]:
    """:func:`noc.identify`, with the held-out validation of :func:`cross_validate` if asked.

    What the command lines run: with ``folds`` 0 no validation; with too few samples for
    ``folds`` blocks the identification still runs and the validation is skipped with a note.

    Args:
        chain, qa, tau_a, options: as :func:`noc.identify` (and :func:`cross_validate`).
        folds: the number of time blocks (>= 2), or 0 for no validation.
        prior: the consistent set's prior weight, for the validation's consistent model.

    Returns:
        ``(identification, validation, note)``: the identification of all the samples; the
        :class:`CrossValidation` or None; and, when the validation was skipped for want of
        samples, a note that says why and how many blocks the data can hold (else None).
    """
    if folds:
        try:
            validation = cross_validate(chain, qa, tau_a, folds=folds, prior=prior, **options)
        except ShapeError as exc:
            if exc.name != "folds":
                raise
            most = str(exc.expected).split()[2]
            note = (f"held-out validation skipped: the data are too few for {folds} blocks "
                    f"(give --folds with at most {most}, or 0)")
            return identify(chain, qa, tau_a, **options), None, note
        return validation.identification, validation, None
    return identify(chain, qa, tau_a, **options), None, None
