"""The discrete step F(x, u) of a :class:`Problem` and its Jacobians (the one place the
optimisers touch the dynamics).

For ``"semi_implicit_euler"`` (x = (q, q̇), u = τ, q̈ = FD(q, q̇, τ)):

    F = (q + dt·q̇⁺, q̇⁺),  q̇⁺ = q̇ + dt·q̈,
    ∂F/∂x = [[I + dt²·∂q̈/∂q,  dt·I + dt²·∂q̈/∂q̇], [dt·∂q̈/∂q,  I + dt·∂q̈/∂q̇]],
    ∂F/∂u = [[dt²·M⁻¹], [dt·M⁻¹]],

with the analytical forward-dynamics derivatives (Carpentier & Mansard §IV; ∂q̈/∂τ = M⁻¹).
``"rk4"`` differentiates MuJoCo's RK4 step (`lietorch_cartan.dynamics.rollout`) with
``jax.jacfwd`` through the kernels' analytical first derivatives.

States are compared by :func:`difference`, x₁ ⊖ x₀ = x₁ − x₀ with the angle of each
continuous joint (a circle) wrapped into [−π, π] (Pinocchio's difference on SO(2)): the
feedback δx and the gaps of multiple shooting, and :func:`~.problem.state_error` given
the model.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np

from lietorch_cartan import dynamics


def _fd_derivatives(model, q, qd, tau, gravity):
    """(∂q̈/∂q, ∂q̈/∂q̇, M⁻¹), each (nv, nv), at one state (nv,)."""
    return dynamics.forward_dynamics_derivatives(model, q, qd, tau, gravity)


def step(problem, x, u):
    """F(x, u) (nx,) for x (nx,), u (nu,)."""
    model, dt, nv = problem.model, problem.dt, problem.model.nv
    q, qd = x[:nv], x[nv:]
    if problem.integrator == "rk4":  # one step of MuJoCo's RK4, on the kernels
        qs, qds = dynamics.rollout(model, q, qd, u[None], dt, "rk4", problem.gravity)
        q1, qd1 = qs[-1], qds[-1]
    else:
        qdd = dynamics.forward_dynamics(model, q, qd, u, problem.gravity)
        qd1 = qd + qdd * dt
        q1 = q + dt * qd1
    return jnp.concatenate([q1, qd1])


def step_derivatives(problem, x, u):
    """(F, ∂F/∂x (nx, nx), ∂F/∂u (nx, nu)) at x (nx,), u (nu,)."""
    if problem.integrator == "rk4":
        fx, fu = jax.jacfwd(lambda x, u: step(problem, x, u), argnums=(0, 1))(x, u)
        return step(problem, x, u), fx, fu
    return (step(problem, x, u),
            *euler_jacobians(problem.dt, *euler_factors(problem, x, u)))


def euler_factors(problem, x, u):
    """(∂q̈/∂q, ∂q̈/∂q̇, M⁻¹) (nv, nv) at x (nx,), u (nu,): the factors of a semi-implicit
    Euler step's Jacobians (:func:`euler_jacobians`)."""
    nv = problem.model.nv
    return _fd_derivatives(problem.model, x[:nv], x[nv:], u, problem.gravity)


def euler_jacobians(dt, aq, av, minv):
    """(∂F/∂x (..., nx, nx), ∂F/∂u (..., nx, nu)) of semi-implicit Euler steps of size dt
    from their factors (..., nv, nv) (module docstring)."""
    eye = jnp.eye(aq.shape[-1], dtype=aq.dtype)
    fx = jnp.concatenate([jnp.concatenate([eye + dt * dt * aq, dt * eye + dt * dt * av], -1),
                          jnp.concatenate([dt * aq, eye + dt * av], -1)], -2)
    return fx, jnp.concatenate([dt * dt * minv, dt * minv], -2)


def difference(model, x1, x0):
    """x1 ⊖ x0 (..., nx) of states (q, q̇) of ``model`` (module docstring); exactly x1 − x0
    where no continuous-joint angle differs by more than π."""
    d = x1 - x0
    circle = np.flatnonzero(np.asarray(model.topology.joint_types) == "continuous")
    if circle.size == 0:
        return d
    w = d[..., circle]
    return d.at[..., circle].set(w - 2 * math.pi * jnp.round(w / (2 * math.pi)))


def rollout(problem, x0, us):
    """States (T+1, nx) from x0 (nx,) under controls us (T, nu)."""
    def body(x, u):
        nxt = step(problem, x, u)
        return nxt, nxt

    _, xs = jax.lax.scan(body, x0, us)
    return jnp.concatenate([x0[None], xs])
