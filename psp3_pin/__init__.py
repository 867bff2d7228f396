"""psp3_pin: the 3-PSP parallel manipulator on Pinocchio, its kinematics and NOC dynamics.

The robot of Mahmoodi Nia and Akbarzadeh, "Dynamics Modeling of 3-PSP Parallel Manipulator
Using Natural Orthogonal Complement Method": parameters (:class:`Psp3Params`), the URDF of each
way of opening its loops, the closed-form kinematics and the closed chain (:class:`Psp3`), the
paper's example motion and others (:mod:`psp3_pin.trajectories`), ball-screw conversion
(:mod:`psp3_pin.actuators`), and the ``psp3`` command line. The dynamics itself is the generic
:mod:`noc` layer.
"""

__version__ = "0.1.0"

import sys as _sys

from . import robot as _robot
from .actuators import BallScrew, SizingReport, sizing
from .errors import (
    InvalidParameter,
    NotConverged,
    Psp3Error,
    ShapeError,
    SingularConfiguration,
    UnknownName,
    UsageError,
    WorkspaceError,
)
from .kinematics import Pose, PoseRates
from .model import Psp3Params
from .robot import ACTUATED, Psp3

# the robot was psp3_pin.model.robot: that path stays importable (the same module)
_sys.modules.setdefault(f"{__name__}.model.robot", _robot)

__all__ = [
    "ACTUATED",
    "BallScrew",
    "InvalidParameter",
    "NotConverged",
    "Pose",
    "PoseRates",
    "Psp3",
    "Psp3Error",
    "Psp3Params",
    "ShapeError",
    "SingularConfiguration",
    "SizingReport",
    "UnknownName",
    "UsageError",
    "WorkspaceError",
    "__version__",
    "sizing",
]
