"""Kinematics of kinematic trees: poses, Jacobians, Cartan connections (Colón)."""

from lietorch_cartan.kinematics.cartan import CartanConnections, cartan_connections
from lietorch_cartan.kinematics.forward import (VELOCITIES, body_poses, forward_kinematics,
                                                frame_jacobian, frame_pose, frame_poses,
                                                spatial_motion_subspaces)
from lietorch_cartan.kinematics._representation import REPRESENTATIONS, get_representation

__all__ = ["CartanConnections", "REPRESENTATIONS", "VELOCITIES", "body_poses",
           "cartan_connections", "get_representation",
           "forward_kinematics", "frame_jacobian", "frame_pose", "frame_poses",
           "spatial_motion_subspaces"]
