"""Ground truth: the toolkit against MuJoCo C and MJX, state by state, in batch.

``ground_truth(source, dt, integrator, gravity)`` builds the toolkit model and a MuJoCo
model with fair options from one source (toolkit model, URDF, MJCF, ``MjModel`` or a robot
name); ``peers`` rolls batches out with each simulator (``mujoco.rollout``, batched scans of
MJX's ``mjx.step`` with ``qfrc_applied``, the toolkit's ``dynamics.rollout`` and its kernels
(``dynamics.rollout(..., impl="auto")``)) and evaluates
their dynamics (q̈, M, inverse dynamics), converts states to and from Pinocchio's and builds
Crocoddyl's reach problem; ``compare`` reports per-step errors and timings;
``studies`` has the energy-drift study and the gradient comparison (finite differences, MJX);
``replay`` plays an optimised plan (torques, optionally its feedback gains) in MuJoCo C or MJX.
"""

from lietorch_cartan.groundtruth.compare import (REFERENCE, SIMULATORS, compare,
                                                 nonfinite_samples, nonfinite_summary,
                                                 per_step_max,
                                                 plot_errors, random_inputs, summary_table,
                                                 timed)
from lietorch_cartan.groundtruth.harness import (MJ_INTEGRATORS, GroundTruth,
                                                 check_representable, craig_arm,
                                                 fair_mujoco_model, ground_truth)
from lietorch_cartan.groundtruth.peers import (MJX_DTYPES, crocoddyl_reach, mjx_dynamics,
                                               mjx_precision, mjx_rollouts, mjx_trajectory,
                                               mujoco_dynamics, mujoco_rollouts,
                                               pinocchio_dynamics, pinocchio_state,
                                               put_mjx_model, state_from_pinocchio,
                                               toolkit_dynamics, toolkit_rollouts)
from lietorch_cartan.groundtruth.replay import REPLAY_SIMULATORS, replay
from lietorch_cartan.groundtruth.studies import energy_drift, gradient_comparison

__all__ = ["GroundTruth", "MJ_INTEGRATORS", "MJX_DTYPES", "REFERENCE", "SIMULATORS",
           "check_representable", "compare", "craig_arm", "crocoddyl_reach", "energy_drift",
           "fair_mujoco_model", "gradient_comparison", "ground_truth", "mjx_dynamics",
           "mjx_precision", "mjx_rollouts", "mjx_trajectory", "mujoco_dynamics", "mujoco_rollouts",
           "nonfinite_samples", "nonfinite_summary", "pinocchio_dynamics", "pinocchio_state",
           "per_step_max", "plot_errors", "put_mjx_model", "random_inputs", "replay",
           "REPLAY_SIMULATORS", "state_from_pinocchio", "summary_table",
           "timed", "toolkit_dynamics", "toolkit_rollouts"]
