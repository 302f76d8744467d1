"""Trajectory optimisation: shooting problems on toolkit models (:mod:`.problem`), a
box-constrained DDP solver on the analytical dynamics derivatives (:mod:`.ddp`), direct
shooting on spline controls with optax (:mod:`.direct`), warm starts and receding-horizon
control (:mod:`.mpc`), and derivatives of the optimum with respect to the parameters
(:mod:`.sensitivity`)."""

from lietorch_cartan.optim.ddp import Log, Solution, box_qp, solve
from lietorch_cartan.optim.direct import DirectLog, DirectSolution, solve_direct, spline_basis
from lietorch_cartan.optim.mpc import ClosedLoop, mpc, shift
from lietorch_cartan.optim.problem import (Cost, Problem, Residual, control_error,
                                           frame_acceleration, frame_placement,
                                           joint_acceleration, state_error)
from lietorch_cartan.optim.sensitivity import control_sensitivity, cost_gradient

__all__ = ["ClosedLoop", "Cost", "DirectLog", "DirectSolution", "Log", "Problem", "Residual",
           "Solution", "box_qp", "control_error", "control_sensitivity", "cost_gradient",
           "frame_acceleration", "frame_placement", "joint_acceleration", "mpc", "shift",
           "solve", "solve_direct", "spline_basis", "state_error"]
