"""The one per-sample loop of the public dynamics functions.

:func:`validated` checks the inputs of a public function once (batches (N, na), a single
sample, the q_guess); :func:`for_each_sample` completes one :class:`noc.State` per sample from
them and runs a step on it, reporting any error with the row of the batch.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable

import numpy as np

from ..errors import InvalidChain, NearSingularity, NocError, ShapeError, at_sample, shown
from ..model.chain import ClosedChain, check_chain
from ..model.tracking import NEAR_SINGULAR
from ..sample.forces import Method
from ..sample.state import State
from ..validation import as_batch, as_vector, check_result, same_batch
from .friction import Friction

__all__ = ["Method", "check_method", "checked", "for_each_sample", "friction_law", "general_inputs",
           "validated"]

_NOT_GENERAL = ("this function (the derivatives, the regressor) is not computed yet for a "
                "chain with idle coordinates or redundant actuation (chain.idle, "
                "chain.internal_forces); noc.inverse_dynamics, noc.inverse_dynamics_result "
                "and noc.forward_dynamics are")


def check_method(method: str) -> None:
    """Refuse a method other than ``"fast"`` and ``"noc"`` (:class:`~noc.errors.InvalidChain`)."""
    if method not in ("fast", "noc"):
        raise InvalidChain(f'method must be "fast" or "noc"; got {shown(method)}')


def friction_law(chain: ClosedChain, friction: Friction | None
                 ) -> Callable[[np.ndarray], np.ndarray] | None:
    """tau_f(dq) with the coefficients resolved once, or None."""
    if friction is None:
        return None
    if not isinstance(friction, Friction):
        raise ShapeError("friction", "a noc.Friction or None", type(friction).__name__)
    return friction.law(chain)


def validated(chain: ClosedChain, named: dict[str, object], q_guess: object
              ) -> tuple[list[np.ndarray], bool, np.ndarray | None]:
    """The inputs of a public function checked once: batches (N, na), single, q_guess.

    A single sample comes back as a list holding its vector (indexable and sized like a batch
    of one, without a copy).

    Raises:
        InvalidChain: ``chain`` is not a :class:`noc.ClosedChain`.
        ShapeError: wrong shapes, batches of different lengths, NaN or inf (naming the row).
    """
    check_chain(chain)
    na = chain.na
    if q_guess is None:
        # single float64 samples, the common case: one finiteness pass over all of them
        shape, flat, rows = (na,), [], []
        for v in named.values():
            if type(v) is not np.ndarray or v.dtype != np.float64 or v.shape != shape:
                break
            flat += v.tolist()
            rows.append([v])  # a batch of one: indexable like the (N, na) arrays
        else:
            if all(map(math.isfinite, flat)):
                return rows, True, None
    batches = [as_batch(v, na, k) for k, v in named.items()]
    n, single = same_batch(batches, list(named))
    if q_guess is None:
        guess = None
    elif np.ndim(q_guess) == 2 and not single:  # one start per sample: independent samples
        guess = as_batch(q_guess, chain.nq, "q_guess")[0]
        if len(guess) != n:
            raise ShapeError("q_guess", f"({n}, {chain.nq}): one start per sample, or "
                             f"({chain.nq},) for a motion", guess.shape)
    else:
        guess = as_vector(q_guess, chain.nq, "q_guess")
    return [b for b, _ in batches], single, guess


def checked(chain: ClosedChain, named: dict[str, object], q_guess: object, method: str,
            friction: Friction | None
            ) -> tuple[list[np.ndarray], bool, np.ndarray | None,
                       Callable[[np.ndarray], np.ndarray] | None]:
    """The inputs of a dynamics function checked once: validated's three and the friction law.

    In this order: the method, the samples (:func:`validated`), the friction.

    Raises:
        InvalidChain: an unknown method, or ``chain`` is not a :class:`noc.ClosedChain`.
        ShapeError: as :func:`validated`, or ``friction`` is not a :class:`noc.Friction`.
    """
    check_method(method)
    batches, single, guess = validated(chain, named, q_guess)
    return batches, single, guess, friction_law(chain, friction)


def general_inputs(chain: ClosedChain, n: int, dq_idle: object, actuator_weights: object
                   ) -> tuple[np.ndarray | None, np.ndarray | None]:
    """The idle velocities (n, ni) and actuator weights (na,) checked, or None each.

    ``dq_idle`` (ni,) for every sample or (n, ni), [rad/s] in the order of ``chain.idle``;
    ``actuator_weights`` (na,) positive finite.

    Raises:
        ShapeError: wrong shapes, non-finite values, or weights that are not positive.
    """
    idle = None
    if dq_idle is not None:
        ni = len(chain.idle)
        batch, one = as_batch(dq_idle, ni, "dq_idle")
        if one:
            batch = np.broadcast_to(batch, (n, ni))
        elif len(batch) != n:
            raise ShapeError("dq_idle", f"({ni},) or ({n}, {ni}): one row per sample",
                             batch.shape)
        idle = batch
    weights = None
    if actuator_weights is not None:
        weights = as_vector(actuator_weights, chain.na, "actuator_weights")
        if not np.all(weights > 0.0):
            raise ShapeError("actuator_weights", f"({chain.na},) positive numbers",
                             shown(actuator_weights))
    return idle, weights


def for_each_sample(chain: ClosedChain, qa: np.ndarray, dqa: np.ndarray,
                    ddqa: np.ndarray | None, guess: np.ndarray | None, single: bool,
                    names: str, step: Callable[[int, State], tuple[np.ndarray, ...]], *,
                    dq_idle: np.ndarray | None = None,
                    weights: np.ndarray | None = None, general: bool = False) -> None:
    """Run ``step(k, state)`` on the state of every sample of validated batches.

    The one per-sample loop of the public functions. qa, dqa (and ddqa, or None for states
    without accelerations) are (N, na); sample k's state is completed from them. A batch is a
    motion: the first sample is reached from ``guess`` (nq,) or ``chain.q_reference`` by
    continuation, and every later one from the previous sample (:mod:`noc.model.tracking`:
    predicted, checked for a change of assembly mode). Without a guess, a chain with a closed
    form uses it at every sample. A guess of shape (N, nq) makes the samples independent: each
    starts from its own row. ``step`` returns the arrays it computed, which must be finite
    (else an overflow is reported); they must include dq and ddq where these are returned to
    the caller (an overflow in them reaches the forces too).

    Samples whose condition number of Phi_u exceeds :data:`~noc.model.tracking.NEAR_SINGULAR`
    give one :class:`~noc.errors.NearSingularity` warning naming them. ``dq_idle`` (N, ni)
    gives each state its idle velocities and ``weights`` (na,) its actuator weights
    (:func:`general_inputs`). Only callers that handle chains with idle coordinates or
    redundant actuation (:mod:`noc.sample.hybrid`) pass ``general``; for the others such a
    chain is refused.

    Raises:
        InvalidChain: the chain has idle coordinates or redundant actuation and the caller
            does not handle them (``general`` False).
        NocError: any error of a sample; in a batch with ``sample`` set to its row.
    """
    complete = State._complete
    independent = guess is not None and guess.ndim == 2
    tracked = not independent and (guess is not None or chain.completion is None)
    previous = None
    near: list[tuple[int, float]] = []
    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(len(qa)):
            row = None if single else k
            try:
                s = complete(chain, qa[k], dqa[k], None if ddqa is None else ddqa[k],
                             guess[k] if independent else guess, previous,
                             None if dq_idle is None else dq_idle[k])
                if not general and chain._idle is not None:
                    raise InvalidChain(_NOT_GENERAL)
                s._weights = weights
                check_result(step(k, s), names, row)
            except NocError as exc:
                raise at_sample(exc, row) from None
            factor = s._factor
            if factor is not None and factor.condition_estimate > NEAR_SINGULAR:
                near.append((k, factor.condition_estimate))
            if tracked:
                previous = s
    if near:
        warnings.warn(NearSingularity([k for k, _ in near], [c for _, c in near],
                                      NEAR_SINGULAR), stacklevel=3)
