"""Dynamic parameter identification of closed chains (issue 15).

The actuator forces of a closed chain are linear in the standard parameters (ten per body,
plus friction per actuated joint): tau_a = Y_a theta with Y_a = L^T Y_tree (:mod:`.regressor`,
:mod:`.parameters`). The base parameters are the independent combinations of them that
the forces see (:mod:`.base`).
"""

from .base import BaseParameters, base_parameters
from .parameters import INERTIAL_NAMES, parameter_names, parameters, with_parameters
from .regressor import regressor

__all__ = ["INERTIAL_NAMES", "BaseParameters", "base_parameters", "parameter_names", "parameters",
           "regressor", "with_parameters"]
