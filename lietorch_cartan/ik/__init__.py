"""Inverse kinematics: the closed-form geometric IK of the Lasenby insect leg (§1.4), its
conventional arctan counterpart (eq. 16), and Levenberg–Marquardt IK for kinematic trees."""

from lietorch_cartan.ik.insect_leg import InsectLegSolutions, insect_leg_arctan, insect_leg_ik
from lietorch_cartan.ik.numerical import IKResult, solve_ik

__all__ = ["InsectLegSolutions", "insect_leg_ik", "insect_leg_arctan", "IKResult", "solve_ik"]
