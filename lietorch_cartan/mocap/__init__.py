"""Motion capture (Lasenby et al. §3 and eq. 8): markers → rotors → rotational bivectors →
derivatives → forces and torques; rotors → joint states of a tree model (``joint_states``,
for ``dynamics.rnea``); Savitzky–Golay filters; square-root EKF tracking."""

from lietorch_cartan.mocap.derivatives import (MODES, central_difference, savgol_filter,
                                               savgol_weights)
from lietorch_cartan.mocap.ekf import (PARAMETRISATIONS, Cameras, FilterState,
                                       TrackingSequence, TwoRodLegTracking, ekf_step,
                                       euler_zyx, gimbal_lock_sequence, rotation_error,
                                       run_ekf, track_sequence, tria)
from lietorch_cartan.mocap.inverse_dynamics import (LinkDynamics, MarkerChain,
                                                    MarkerInverseDynamics, chain_wrenches,
                                                    differentiate, external_wrench,
                                                    fit_link_motion,
                                                    inverse_dynamics_from_markers,
                                                    joint_center, link_dynamics,
                                                    rotational_bivectors, unwrap_rotors)
from lietorch_cartan.mocap.joint_states import JointStates, joint_states
from lietorch_cartan.mocap.synthetic import (LegData, LegMotion, add_marker_noise,
                                             leg_marker_chain, leg_mjcf, leg_recovery, recovery_errors,
                                             simulate_leg)

__all__ = [
    "MODES", "savgol_filter", "savgol_weights", "central_difference",
    "fit_link_motion", "joint_center", "unwrap_rotors", "rotational_bivectors", "differentiate",
    "LinkDynamics", "link_dynamics", "chain_wrenches", "external_wrench", "MarkerChain",
    "MarkerInverseDynamics", "inverse_dynamics_from_markers", "JointStates", "joint_states",
    "LegData", "LegMotion", "leg_mjcf", "simulate_leg", "add_marker_noise", "leg_marker_chain",
    "leg_recovery", "recovery_errors",
    "PARAMETRISATIONS", "Cameras", "TwoRodLegTracking", "FilterState", "TrackingSequence",
    "ekf_step", "run_ekf", "tria", "euler_zyx", "gimbal_lock_sequence", "rotation_error",
    "track_sequence",
]
