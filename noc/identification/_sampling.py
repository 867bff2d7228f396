"""Random consistent states of a closed chain, for the stacked regressor of the base parameters.

A mean-reverting random walk of the actuated coordinates about the reference configuration's:
qa_{k+1} = qa_ref + rho (qa_k - qa_ref) + s xi (xi standard normal, rho = 0.7), within the
actuated joints' position limits, with s = 0.05 min(upper - lower, pi) per joint (its stationary
spread is 0.07 of that span). Each proposal is completed as the chain completes every sample
(its closed form, or Newton from the previous sample's q: the walk stays in one assembly mode),
and refused if the loops cannot be closed or Phi_u is ill-conditioned there (condition number
above 1e6); a refused proposal is drawn again with half the step. Velocities and accelerations
are drawn independently (any dqa, ddqa is consistent: dq = L dqa), at the scale of a motion
of about 0.6 Hz over the walk's spread.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InvalidChain, NocError
from ..model.chain import ClosedChain
from ..sample.state import State

__all__ = ["random_states"]

_RHO, _STEP, _COND, _TRIES = 0.7, 0.05, 1e6, 30


def random_states(chain: ClosedChain, samples: int, rng: np.random.Generator
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
    """``samples`` random states (qa, dqa, ddqa), each (samples, na), and the q_guess to use.

    The q_guess (nq,) is the walk's start (None if the chain has a closed form): completing the
    returned qa along the batch from it (``noc.inverse_dynamics(..., q_guess=guess)``) retraces
    the walk.

    Raises:
        NotConverged: the reference configuration cannot be closed at its own qa.
        InvalidChain: the walk could not leave the start (every proposal refused).
    """
    model = chain.model
    qa_ref = chain.qa_of(chain.q_reference).copy()
    lo, hi = model.lowerPositionLimit[chain.idx_qa], model.upperPositionLimit[chain.idx_qa]
    span = np.minimum(np.where(np.isfinite(hi - lo), hi - lo, math.pi), math.pi)
    closed_form = chain.completion is not None
    start = chain.complete(qa_ref, None if closed_form else chain.q_reference)
    guess = None if closed_form else start
    q, qa = start, qa_ref
    out = np.empty((samples, chain.na))
    refused = 0
    for k in range(samples):
        step = _STEP * span
        for attempt in range(_TRIES):
            proposal = np.clip(qa_ref + _RHO * (qa - qa_ref) + step * rng.standard_normal(
                chain.na), lo, hi)
            try:
                s = State.from_actuated(chain, proposal, q_guess=None if closed_form else q)
                if s.condition_number <= _COND:
                    break
            except NocError:
                pass
            refused += 1
            if attempt % 3 == 2:
                step = 0.5 * step
        else:
            raise InvalidChain(f"could not draw random states that close the loops near the "
                               f"reference configuration (qa = {np.round(qa_ref, 6)}): "
                               f"{refused} proposals refused; give the chain a q_reference at a "
                               "regular pose inside its workspace")
        q, qa = s.q, proposal
        out[k] = qa
    sigma = 0.07 * span  # the walk's stationary spread
    dqa = rng.standard_normal((samples, chain.na)) * (4.0 * sigma)
    ddqa = rng.standard_normal((samples, chain.na)) * (16.0 * sigma)
    return out, dqa, ddqa, guess
