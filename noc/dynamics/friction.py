"""Joint friction: viscous and Coulomb per one-dof joint (eq. 27's w^f, dropped by the paper).

tau_f = c_v dq + c_c sign(dq), or c_c tanh(dq / v_c) with a Coulomb velocity, the force each
joint's friction takes from the actuators; the dynamics (:mod:`noc.dynamics`),
:func:`noc.simulate` and the regressor's friction columns use it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from ..errors import InvalidChain, ShapeError, UnknownName
from ..model.chain import ClosedChain

__all__ = ["Friction"]


@dataclass(frozen=True)
class Friction:
    """Viscous and Coulomb friction per one-dof joint (eq. 27's w^f).

    tau_f = c_v dq + c_c sign(dq), or with a Coulomb velocity v_c > 0 the smooth
    c_v dq + c_c tanh(dq / v_c) (Simscape's form): exact sign(dq) makes the equations of
    motion discontinuous at each velocity reversal, where an adaptive integrator such as
    :func:`noc.simulate`'s crawls with tiny steps; tanh(dq / v_c) equals sign(dq) to within
    2 exp(-2 ``|dq|`` / v_c) (to rounding beyond about 20 v_c).

    Attributes:
        viscous: joint name -> coefficient c_v >= 0 [N s/m or N m s/rad].
        coulomb: joint name -> force c_c >= 0 [N or N m]; sign(0) = 0.
        coulomb_velocity: v_c >= 0 [m/s or rad/s, each joint in its own unit]; 0 (default)
            for the exact sign(dq). The regressor's Coulomb columns (:func:`noc.regressor`)
            are sign(dq): identify on samples away from the reversals when v_c > 0.
    """

    viscous: Mapping[str, float] = field(default_factory=dict)
    coulomb: Mapping[str, float] = field(default_factory=dict)
    coulomb_velocity: float = 0.0

    def __post_init__(self) -> None:
        vc = self.coulomb_velocity
        if (isinstance(vc, bool) or not isinstance(vc, (int, float, np.integer, np.floating))
                or not np.isfinite(vc) or vc < 0):
            raise ShapeError("coulomb_velocity", "a finite number >= 0 [m/s or rad/s]", vc)
        for kind in ("viscous", "coulomb"):
            for name, value in getattr(self, kind).items():
                if not (isinstance(value, (int, float, np.floating)) and np.isfinite(value)
                        and value >= 0):
                    raise ShapeError(f"{kind} friction of {name}", "a finite number >= 0",
                                     value)

    def coefficients(self, chain: ClosedChain) -> tuple[np.ndarray, np.ndarray]:
        """The coefficients as vectors over the chain's velocities (nv,), (nv,).

        Raises:
            UnknownName: a joint name is not in the chain's model.
            InvalidChain: a joint is not a one-dof joint.
        """
        cv, cc = np.zeros(chain.nv), np.zeros(chain.nv)
        for kind, out in (("viscous", cv), ("coulomb", cc)):
            for name, value in getattr(self, kind).items():
                if not chain.model.existJointName(name):
                    raise UnknownName(name, "joint", list(chain.model.names)[1:])
                joint = chain.model.joints[chain.model.getJointId(name)]
                if joint.nv != 1:
                    raise InvalidChain(f'friction needs a one-dof joint; "{name}" has '
                                       f"nv={joint.nv}")
                out[joint.idx_v] = float(value)
        return cv, cc

    def torques(self, chain: ClosedChain, dq: np.ndarray) -> np.ndarray:
        """tau_f of the joints' velocities dq (nv,) or (N, nv), same shape [N or N m]."""
        return self.law(chain)(dq)

    def law(self, chain: ClosedChain) -> Callable[[np.ndarray], np.ndarray]:
        """tau_f(dq) with the coefficients resolved once for the chain (see the class)."""
        cv, cc = self.coefficients(chain)
        vc = float(self.coulomb_velocity)
        if vc > 0.0:
            return lambda dq: cv * dq + cc * np.tanh(dq / vc)
        return lambda dq: cv * dq + cc * np.sign(dq)
