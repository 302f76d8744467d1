"""Rigid-body dynamics of kinematic trees, one function per quantity (`api`): ``rnea``
(Colón's Cartan-connection recursion), ``mass_matrix`` (CRBA), ``forward_dynamics`` (ABA),
``bias_forces``, ``gravity_torques``, their analytical derivatives, ``rollout`` (MuJoCo's
Euler and RK4); per-sample shapes with leading batch axes, the implementation chosen by
capability (``impl=``: the reference recursion or the native / xla / pallas kernels).
``simulate`` (adaptive diffrax), energies, the Coriolis matrix and the centroidal quantities
(`centroidal`) are reference-only. ``kernel_cost`` and ``unrolled_function``
(`kernel_info`) show what the kernels compute, for benchmarks."""

from lietorch_cartan.dynamics.api import (DEFAULT_GRAVITY, IMPLS, INTEGRATORS, bias_forces,
                                          forward_dynamics, forward_dynamics_derivatives,
                                          gravity_torques, mass_matrix, rnea, rnea_derivatives,
                                          rollout)
from lietorch_cartan.dynamics.centroidal import (center_of_mass, center_of_mass_jacobian,
                                                 centroidal_momentum, centroidal_momentum_matrix,
                                                 centroidal_momentum_matrix_rate)
from lietorch_cartan.dynamics.crba import (composite_inertial_parameters, coriolis_matrix,
                                           spatial_inertia)
from lietorch_cartan.dynamics.energy import kinetic_energy, potential_energy
from lietorch_cartan.dynamics.kernel_info import kernel_cost, unrolled_function
from lietorch_cartan.dynamics.rollout import simulate

__all__ = ["DEFAULT_GRAVITY", "IMPLS", "INTEGRATORS", "bias_forces", "center_of_mass",
           "center_of_mass_jacobian", "centroidal_momentum", "centroidal_momentum_matrix",
           "centroidal_momentum_matrix_rate",
           "composite_inertial_parameters", "coriolis_matrix", "forward_dynamics",
           "forward_dynamics_derivatives", "gravity_torques", "kernel_cost", "kinetic_energy",
           "mass_matrix",
           "potential_energy", "rnea", "rnea_derivatives", "rollout", "simulate",
           "spatial_inertia", "unrolled_function"]
