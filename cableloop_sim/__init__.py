"""cableloop_sim: analytic models, MuJoCo physics and analyses of cable-loop-driven parallel
mechanisms (H. Liu, PhD thesis, Universite Laval, 2012). Imports without ROS."""
from __future__ import annotations

from .errors import (BagError, CableloopError, ConfigError, InputError, NotApplicableError,
                     SolverError, WorkspaceError)
from .mechanism import Forces, Kinematics, Mechanism, Modes
from .registry import available_mechanisms, load_mechanism

__all__ = [
    "BagError", "CableloopError", "ConfigError", "InputError", "NotApplicableError", "SolverError",
    "WorkspaceError", "Forces", "Kinematics", "Mechanism", "Modes", "available_mechanisms",
    "load_mechanism", "DEFAULT_MECHANISM",
]

#: The mechanism ``cableloop run`` and ``make demo`` use when none is named.
DEFAULT_MECHANISM = "planar_symmetric"
__version__ = "0.1.0"
