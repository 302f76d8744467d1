"""Trajectory optimisation: shooting problems on toolkit models (:mod:`.problem`), a
box-constrained DDP solver on the analytical dynamics derivatives, with multiple shooting
from an infeasible start (:mod:`.ddp`), batches of problems on every CPU core or one
vmapped GPU call (:mod:`.batch`), path and terminal constraints by an augmented
Lagrangian around it (:mod:`.constrained`), direct shooting on spline controls with optax
(:mod:`.direct`), warm starts and receding-horizon control (:mod:`.mpc`), and derivatives
of the optimum with respect to the parameters (:mod:`.sensitivity`). Parameters may vary
over the horizon (:class:`PerStep`, one row per node), e.g. a curve of stationary
acceleration to track (:func:`stationary_curve_path`)."""

from lietorch_cartan.optim.batch import solve_batch
from lietorch_cartan.optim.constrained import (ConstrainedLog, ConstrainedSolution,
                                               Multipliers, solve_constrained)
from lietorch_cartan.optim.ddp import Log, Solution, box_qp, solve
from lietorch_cartan.optim.direct import DirectLog, DirectSolution, solve_direct, spline_basis
from lietorch_cartan.optim.mpc import ClosedLoop, mpc, shift
from lietorch_cartan.optim.problem import (Cost, Equality, Inequality, PerStep, Problem,
                                           Residual, control_error, frame_acceleration,
                                           frame_placement, joint_acceleration,
                                           position_limits, reach_problem, state_error,
                                           stationary_curve_path, velocity_limits)
from lietorch_cartan.optim.sensitivity import control_sensitivity, cost_gradient

__all__ = ["ClosedLoop", "ConstrainedLog", "ConstrainedSolution", "Cost", "DirectLog",
           "DirectSolution", "Equality", "Inequality", "Log", "Multipliers", "PerStep",
           "Problem", "Residual", "Solution", "box_qp", "control_error", "control_sensitivity",
           "cost_gradient", "frame_acceleration", "frame_placement", "joint_acceleration", "mpc",
           "position_limits", "reach_problem", "shift", "solve", "solve_batch", "solve_constrained",
           "solve_direct", "spline_basis", "state_error", "stationary_curve_path",
           "velocity_limits"]
