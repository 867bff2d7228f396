"""Identification of the 3-PSP's dynamic parameters: exciting motions, model files, the table.

The generic part (regressor, base parameters, weighted least squares, the physically
consistent estimate) is :mod:`noc.identification`; this package adds what is particular to the
3-PSP:

- :mod:`.excitation`: :func:`optimise_excitation`, a :class:`~psp3_pin.trajectories.FourierMotion`
  of least regressor condition number within the joint, speed and workspace limits;
- :mod:`.explain`: which base parameters the 3-PSP has and why, derived by hand from the
  mechanism (:func:`physical_regrouping`, :func:`null_directions`);
- :mod:`.data`: :func:`read_measurements`, the measured CSV of ``psp3 identify``;
- :mod:`.model_file`: identified models as JSON files (:func:`write_model`,
  :func:`read_model`);
- :mod:`.table`: the printed table of base parameters against the nominal robot;
- :mod:`.experiment`: a simulated experiment (a "true" robot, computed torque, sensor noise)
  that closes the loop in notebook 06 and its test.
"""

from .data import MIN_SAMPLES, Measurements, read_measurements
from .excitation import (
    Excitation,
    condition_number,
    limit_violation,
    optimise_excitation,
    plain_sinusoid,
)
from .explain import PHYSICAL_RANK, null_directions, physical_names, physical_regrouping, roles

__all__ = [
    "MIN_SAMPLES",
    "PHYSICAL_RANK",
    "Excitation",
    "Measurements",
    "condition_number",
    "limit_violation",
    "null_directions",
    "optimise_excitation",
    "physical_names",
    "physical_regrouping",
    "plain_sinusoid",
    "read_measurements",
    "roles",
]
