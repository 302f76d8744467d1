"""Trajectory optimisation: shooting problems on toolkit models (:mod:`.problem`) and a
box-constrained DDP solver on the analytical dynamics derivatives (:mod:`.ddp`)."""

from lietorch_cartan.optim.ddp import Solution, box_qp, solve
from lietorch_cartan.optim.problem import (Cost, Problem, Residual, control_error,
                                           frame_placement, state_error)

__all__ = ["Cost", "Problem", "Residual", "Solution", "box_qp", "control_error",
           "frame_placement", "solve", "state_error"]
