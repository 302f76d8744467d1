"""lietorch_cartan: differentiable JAX Lie groups, Cartan-connection dynamics and curves."""

from . import algebra, groups
from .groups import SE2, SE3, SO3, SU2, DualQuaternion

__all__ = ["algebra", "groups", "SO3", "SU2", "SE3", "SE2", "DualQuaternion"]
__version__ = "0.1.0"
