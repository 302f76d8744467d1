"""Geometric algebra: G3 multivectors and rotors, conformal GA G(4,1), rotors from frames,
rotor kinematics of linkages and rigid bodies (Lasenby, Gamage, Ringer & Doran)."""

from lietorch_cartan.ga import conformal
from lietorch_cartan.ga.frames import reciprocal_frame, rotor_from_frames, rotor_from_vectors
from lietorch_cartan.ga.g3 import (PSEUDOSCALAR, PSEUDOSCALAR_INVERSE, G3, Bivector,
                                   Multivector, Rotor, Vector, anticommutator, commutator, exp,
                                   geometric_product, inner, inverse, left_contraction, log,
                                   outer, pseudoscalar, reverse)
from lietorch_cartan.ga.linkages import (axis_rotor, insect_leg_points, insect_leg_dh,
                                         insect_leg_rotors, two_rod_leg)
from lietorch_cartan.ga.rigid_body import (angular_acceleration_from_bivector,
                                           angular_velocity_from_bivector, apply_inertia,
                                           body_angular_velocity, inertial_torque,
                                           point_acceleration, point_velocity,
                                           spatial_angular_velocity)

__all__ = [
    "G3", "Multivector", "Vector", "Bivector", "Rotor", "PSEUDOSCALAR", "PSEUDOSCALAR_INVERSE",
    "pseudoscalar",
    "geometric_product", "outer", "inner", "left_contraction", "commutator", "anticommutator",
    "reverse", "inverse", "exp", "log", "conformal",
    "reciprocal_frame", "rotor_from_frames", "rotor_from_vectors",
    "axis_rotor", "two_rod_leg", "insect_leg_points", "insect_leg_rotors", "insect_leg_dh",
    "spatial_angular_velocity", "body_angular_velocity", "apply_inertia", "inertial_torque",
    "point_velocity", "point_acceleration", "angular_velocity_from_bivector",
    "angular_acceleration_from_bivector",
]
