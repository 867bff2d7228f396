"""Dynamic parameter identification of closed chains (issue 15).

The actuator forces of a closed chain are linear in the standard parameters (ten per body,
plus friction per actuated joint): tau_a = Y_a theta with Y_a = L^T Y_tree (:mod:`.regressor`,
:mod:`.parameters`). The base parameters are the independent combinations of them that the
forces see (:mod:`.base`); :func:`identify` estimates them from measured motions and forces by
weighted least squares (:mod:`.identify`), and :meth:`Identification.consistent` finds a
physically consistent standard set fitted in the data's metric (:mod:`.consistent`).
``noc.identification.uncertainty`` holds the covariance, the predictions' standard
deviations, the weak-excitation and extrapolation reports; :func:`cross_validate` the
held-out validation over time blocks (``noc.identification.validation``).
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
from .uncertainty import WEAK_CONDITION
from .validation import CrossValidation, cross_validate, identify_and_validate

__all__ = ["INERTIAL_NAMES", "REVERSAL_WINDOW", "WEAK_CONDITION", "BaseParameters",
           "ConsistentEstimate", "CrossValidation", "ExcitationError", "Identification",
           "away_from_reversals", "base_parameters", "cross_validate", "identify",
           "identify_and_validate",
           "parameter_names", "parameters", "regressor", "with_parameters"]
