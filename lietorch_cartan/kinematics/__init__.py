"""Kinematics of kinematic trees: poses, Jacobians, Cartan connections (Colón)."""

from lietorch_cartan.kinematics.cartan import CartanConnections, cartan_connections
from lietorch_cartan.kinematics.forward import (VELOCITIES, body_poses, forward_kinematics,
                                                frame_jacobian, frame_pose, frame_poses,
                                                spatial_motion_subspaces)

__all__ = ["CartanConnections", "VELOCITIES", "body_poses", "cartan_connections",
           "forward_kinematics", "frame_jacobian", "frame_pose", "frame_poses",
           "spatial_motion_subspaces"]
