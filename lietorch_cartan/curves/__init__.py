"""Curves of stationary acceleration (Selig): Lie-group ODE solvers for diffrax, the
stationary-acceleration equations, closed-form families, invariants and costs,
boundary-value interpolation and C² splines. Velocities are spatial (V = Ġ G⁻¹)."""

from . import closed_form
from .interpolation import (
    Spline,
    StationaryCurve,
    hermite_so3xr3,
    solve_bvp,
    screw_motion,
    spline,
)
from .invariants import (
    acceleration,
    acceleration_cost,
    bi_invariant_form,
    first_integral,
    inner,
    jerk,
    jerk_cost,
    lie_quadratic_constant,
    simpson,
)
from .solvers import (
    CF4,
    CG3,
    RKMK4,
    RKMK45,
    LieHermiteInterpolation,
    LieODETerm,
    exp_act,
    fixed_step_solve,
    group_bracket,
    is_group,
)
from .stationary import (
    StationaryAccelerationResult,
    adjoint_apply,
    first_integral_vf,
    integrate_first_integral,
    integrate_lie_quadratic,
    integrate_stationary_acceleration,
    lie_quadratic_vf,
    stationary_acceleration_vf,
)

__all__ = [
    "CF4", "CG3", "RKMK4", "RKMK45", "LieHermiteInterpolation", "LieODETerm", "Spline",
    "StationaryAccelerationResult", "StationaryCurve", "acceleration", "acceleration_cost",
    "adjoint_apply", "bi_invariant_form", "closed_form", "exp_act", "first_integral",
    "first_integral_vf", "fixed_step_solve", "group_bracket", "hermite_so3xr3", "inner",
    "integrate_first_integral", "integrate_lie_quadratic", "integrate_stationary_acceleration",
    "solve_bvp", "is_group", "jerk", "jerk_cost", "lie_quadratic_constant", "lie_quadratic_vf",
    "screw_motion", "simpson", "spline", "stationary_acceleration_vf",
]
