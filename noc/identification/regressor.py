"""The closed-chain regressor: actuator forces linear in the standard parameters.

The tree's joint forces are linear in the ten inertial parameters of each body,
rnea(q, dq, ddq) = Y_tree(q, dq, ddq) theta (Pinocchio's ``computeJointTorqueRegressor``,
(nv, 10 n_bodies)), and the NOC projects them on the actuated joints (eq. 27, 29): so

    tau_a = L^T (Y_tree theta + tau_f) = Y_a theta,   Y_a = L^T Y_tree  [| F]     (na, p)

where F holds the friction columns of the actuated joints (L's actuated rows are the
identity): column fv_j is dqa_j e_j, column fc_j is sign(dqa_j) e_j (sign(0) = 0). Each sample's
state (q, dq = L dqa, ddq completed from ddqa, and L) is one :class:`noc.State`, built by the
loop of :func:`noc.inverse_dynamics`; so Y_a theta equals ``noc.inverse_dynamics`` with the
chain's parameters (:func:`noc.parameters`) on every cut, to rounding.
"""

from __future__ import annotations

import weakref

import numpy as np
import pinocchio as pin

from ..compiled import agree, comparing
from ..compiled.regressor import regressor_fast
from ..dynamics.samples import for_each_sample, validated
from ..errors import ShapeError, at_sample
from ..model.chain import ClosedChain
from ..sample.state import State
from .parameters import n_inertial

__all__ = ["regressor", "regressor_batch"]

#: one pin.Data per chain for the regressor (the chain's own caches belong to its states)
_DATAS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def regressor(chain: ClosedChain, qa: np.ndarray, dqa: np.ndarray, ddqa: np.ndarray, *,
              friction: bool = False, q_guess: np.ndarray | None = None) -> np.ndarray:
    """The regressor Y_a of the actuator forces: tau_a = Y_a theta (eq. 27, 29).

    On the compiled kernel where it runs (``NOC_KERNEL``, :mod:`noc.compiled`); a batch of
    independent samples (a closed form, no ``q_guess``) may use several threads there:
    ``NOC_KERNEL_THREADS`` (:mod:`noc.compiled.threads`).

    Args:
        chain: the closed chain.
        qa: actuated positions, (na,) or (N, na) [m or rad].
        dqa: actuated velocities, same shape [m/s or rad/s].
        ddqa: actuated accelerations, same shape [m/s^2 or rad/s^2].
        friction: append the viscous and Coulomb columns of the actuated joints.
        q_guess: as in :func:`noc.inverse_dynamics` (picks the assembly mode; along a batch
            each sample starts from the previous one).

    Returns:
        Y_a, (na, p) or (N, na, p), columns in the order of :func:`noc.parameter_names`
        (p = 10 n_bodies, + 2 na with friction) [units of tau_a per unit of each parameter].

    Raises:
        InvalidChain, ShapeError, NotConverged, SingularConfiguration, MobilityError: as
            :func:`noc.inverse_dynamics` (in a batch, naming the sample).
    """
    (qa_b, dqa_b, ddqa_b), single, guess = validated(
        chain, {"qa": qa, "dqa": dqa, "ddqa": ddqa}, q_guess)
    Y = regressor_batch(chain, qa_b, dqa_b, ddqa_b, guess, single, friction)
    return Y[0] if single else Y


def regressor_batch(chain: ClosedChain, qa: np.ndarray, dqa: np.ndarray, ddqa: np.ndarray,
                    guess: np.ndarray | None, single: bool, friction: bool) -> np.ndarray:
    """Y_a of validated batches (N, na): (N, na, p); ``single`` only names errors' samples."""
    model, na = chain.model, chain.na
    data = _DATAS.get(chain)
    if data is None:
        data = _DATAS[chain] = model.createData()
    p = n_inertial(chain)
    n = len(qa)
    Y = np.zeros((n, na, p + (2 * na if friction else 0)))
    fast = regressor_fast(chain, qa, dqa, ddqa, guess)  # the compiled kernel, if it runs
    compare = fast is not None and comparing()
    if fast is not None and not compare:
        Y[:, :, :p] = fast
    else:
        joint_regressor = pin.computeJointTorqueRegressor

        def step(k: int, s: State) -> tuple[np.ndarray, ...]:
            Y[k, :, :p] = s.L.T @ joint_regressor(model, data, s.q, s.dq, s.ddq)
            return ()  # checked for overflow once, below

        for_each_sample(chain, qa, dqa, ddqa, guess, single, "qa, dqa, ddqa", step)
    if not np.isfinite(Y[:, :, :p]).all():
        row = int(np.argmax(~np.isfinite(Y[:, :, :p]).all(axis=(1, 2))))
        raise at_sample(ShapeError("qa, dqa, ddqa", "of magnitudes for which the results stay "
                                   "finite", "an overflow to inf or NaN"), None if single else row)
    if compare:  # NOC_KERNEL=compare: the Python path's result (or error) and the check
        agree("noc.regressor", {"Y_a": fast}, {"Y_a": Y[:, :, :p]})
    if friction:
        rows = np.arange(na)
        Y[:, rows, p + 2 * rows] = dqa
        Y[:, rows, p + 2 * rows + 1] = np.sign(dqa)
    return Y
