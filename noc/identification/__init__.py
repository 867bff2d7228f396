"""Dynamic parameter identification of closed chains (issue 15).

The actuator forces of a closed chain are linear in the standard parameters (ten per body,
plus friction per actuated joint): tau_a = Y_a theta with Y_a = L^T Y_tree (:mod:`.regressor`,
:mod:`.parameters`). The base parameters are the independent combinations of them that the
forces see (:mod:`.base`); :func:`identify` estimates them from measured motions and forces by
weighted least squares (:mod:`.identify`), and :meth:`Identification.consistent` finds a
physically consistent standard set with the same base values (:mod:`.consistent`).
"""

from .base import BaseParameters, base_parameters
from .consistent import ConsistentEstimate
from .errors import ExcitationError
from .identify import (
    REVERSAL_WINDOW,
    Identification,
    away_from_reversals,
    identify,
)
from .parameters import INERTIAL_NAMES, parameter_names, parameters, with_parameters
from .regressor import regressor

__all__ = ["INERTIAL_NAMES", "REVERSAL_WINDOW", "BaseParameters", "ConsistentEstimate",
           "ExcitationError", "Identification", "away_from_reversals", "base_parameters",
           "identify", "parameter_names", "parameters", "regressor", "with_parameters"]
