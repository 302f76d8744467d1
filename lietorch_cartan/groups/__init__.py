"""Lie groups: SO3, SU2, SE3, SE2, DualQuaternion (see base.LieGroup for the protocol; input
checks and the debug mode: ``checks``)."""

from .base import LieGroup
from .checks import debug, debug_enabled, set_debug
from .dual_quaternion import DualQuaternion
from .se2 import SE2
from .se3 import SE3
from .so3 import SO3
from .su2 import SU2, pauli_basis

__all__ = ["SE2", "SE3", "SO3", "SU2", "DualQuaternion", "LieGroup", "debug", "debug_enabled",
           "pauli_basis", "set_debug"]
