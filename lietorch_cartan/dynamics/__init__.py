"""Rigid-body dynamics of kinematic trees: RNEA (Colón's Cartan-connection recursion),
CRBA mass matrix, ABA forward dynamics, gravity/bias/Coriolis terms, energies, rollouts
(``rollout``: MuJoCo's Euler and RK4; ``simulate``: adaptive diffrax), and the batched fast
path ``batched`` (with its analytical ``derivatives``)."""

from lietorch_cartan.dynamics.aba import forward_dynamics
from lietorch_cartan.dynamics.crba import (composite_inertial_parameters, coriolis_matrix,
                                           gravity_torques, mass_matrix, spatial_inertia)
from lietorch_cartan.dynamics.energy import kinetic_energy, potential_energy
from lietorch_cartan.dynamics.rnea import DEFAULT_GRAVITY, bias_forces, rnea
from lietorch_cartan.dynamics.rollout import INTEGRATORS, rollout, simulate
from lietorch_cartan.dynamics import batched, derivatives

__all__ = ["DEFAULT_GRAVITY", "INTEGRATORS", "batched", "bias_forces",
           "composite_inertial_parameters", "coriolis_matrix", "derivatives", "forward_dynamics",
           "gravity_torques", "kinetic_energy", "mass_matrix", "potential_energy", "rnea",
           "rollout", "simulate", "spatial_inertia"]
