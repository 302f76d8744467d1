"""Derivatives of a solved problem with respect to its parameters θ (the ``params`` pytree:
targets, references).

Optimal cost (envelope theorem): with J*(θ) = min over the box of J(u, θ) and u*(θ) a
local minimiser that moves smoothly with θ (a fixed active set, strict complementarity;
the box does not depend on θ), the change of u* does not change J to first order —
∂J/∂u* vanishes on the free controls and the clamped ones do not move — so

    dJ*/dθ = ∂J(u*, θ)/∂θ,

the partial derivative with the controls (and hence the states) held at the solution.

Optimal controls (implicit function theorem on the stationarity of the free controls F,
∇_F J(u*, θ) = 0, the clamped ones fixed):

    du*_F/dθ = −(∇²_FF J)⁻¹ ∂(∇_F J)/∂θ,   du*_C/dθ = 0,

with the exact Hessian of the shooting cost in u by the second-order adjoint: with
Sₖ = ∂xₖ/∂u (forward sensitivities on the step Jacobians), λ the costates
(λ_T = ∂ℓ_T/∂x, λₖ = ∂ℓₖ/∂x + Fₓᵀλₖ₊₁) and Zₖ = ∂(xₖ, uₖ)/∂u,

    ∇²J = Σₖ Zₖᵀ ∇²(ℓₖ + λₖ₊₁ᵀF)(xₖ, uₖ) Zₖ + S_Tᵀ ∇²ℓ_T S_T,

the stage second derivatives by ``jax.hessian`` of one step of the reference dynamics
(differentiable to any order) and of the exact costs (not Gauss–Newton). Dense: (T·nu)²
memory and one (T·nu) linear solve.
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp

from lietorch_cartan import dynamics
from lietorch_cartan.optim import _dynamics
from lietorch_cartan.optim.ddp import _start
from lietorch_cartan.optim.problem import Problem


@functools.partial(jax.jit, static_argnames="problem")
def cost_gradient(problem: Problem, params, solution):
    """dJ*/dθ: the gradient of the optimal cost with respect to ``params`` (a pytree like
    it; leaf-wise, e.g. ∂J*/∂t for an SE3 target's translation t; a :class:`~.problem.PerStep`
    gets a PerStep of its nodes' gradients, row k ∂J*/∂θₖ) at a converged
    ``solution`` of ``problem`` with these params (module docstring: valid while the
    active set of the box does not change; a problem with path or terminal constraints is
    refused: its envelope theorem needs their multipliers)."""
    if problem.constrained:
        raise ValueError("cost_gradient covers the torque box only; the problem has path or "
                         "terminal constraints")
    x, u = jax.lax.stop_gradient((solution.x, solution.u))
    return jax.grad(lambda p: problem.total_cost(x, u, p))(params)


def _reference_step(problem: Problem, x, u):
    """F(x, u) (nx,) by the reference implementation (differentiable to any order)."""
    nv = problem.nu
    q, qd = dynamics.rollout(problem.model, x[:nv], x[nv:], u[None], problem.dt,
                             problem.integrator, problem.gravity, impl="reference")
    return jnp.concatenate([q[-1], qd[-1]])


@functools.partial(jax.jit, static_argnames="problem")
def control_sensitivity(problem: Problem, params, solution, dparams, *, u_lower=None,
                        u_upper=None):
    """du*/dθ · dθ (T, nu): the first-order change of the optimal controls of a converged
    ``solution`` when ``params`` moves by ``dparams`` (a pytree like params, a
    :class:`~.problem.PerStep` moved by a PerStep of per-node moves); controls at
    a bound of the box (``u_lower`` / ``u_upper`` as given to the solve) stay there.
    Linear in dparams: ``jax.jacfwd`` over it gives the Jacobian."""
    T, nu, nx = problem.horizon, problem.nu, problem.nx
    x, u = jax.lax.stop_gradient((solution.x, solution.u))
    _, _, lo, hi, _ = _start(problem, x[0], u, u_lower, u_upper)
    fx, fu = jax.vmap(lambda x, u: _dynamics.step_derivatives(problem, x, u)[1:])(x[:-1], u)
    E = jnp.eye(T * nu, dtype=x.dtype).reshape(T, nu, T * nu)  # ∂uₖ/∂u

    def forward(S, z):  # Sₖ = ∂xₖ/∂u (nx, T·nu)
        fx, fu, E = z
        return fx @ S + fu @ E, S

    S_T, S = jax.lax.scan(forward, jnp.zeros((nx, T * nu), x.dtype), (fx, fu, E))
    Z = jnp.concatenate([S, E], axis=1)  # ∂(xₖ, uₖ)/∂u (T, nx + nu, T·nu)
    z = jnp.concatenate([x[:-1], u], axis=1)
    moved = lambda e: jax.tree.map(lambda a, d: a + e * d, params, dparams)  # noqa: E731
    run = lambda z, e, k: problem.running_cost(z[:nx], z[nx:], moved(e), k)  # noqa: E731
    term = lambda x, e: problem.terminal_cost(x, moved(e))  # noqa: E731
    steps = jnp.arange(T)

    def adjoint(lam, z):  # λₖ = ℓₓ + Fₓᵀλₖ₊₁, λ_T = ∂ℓ_T/∂x; emits λₖ₊₁
        fx, lx = z
        return lx + fx.T @ lam, lam

    lx = jax.vmap(jax.grad(run), (0, None, 0))(z, 0.0, steps)[:, :nx]
    _, lam = jax.lax.scan(adjoint, jax.grad(term)(x[-1], 0.0), (fx, lx), reverse=True)

    def stage(z, lam, k):  # ∇² in (z, ε) of the stage Lagrangian ℓₖ + λₖ₊₁ᵀF, θ = θ₀ + ε·dθ
        def lagrangian(w):
            return run(w[:-1], w[-1], k) + lam @ _reference_step(problem, w[:nx], w[nx:-1])

        return jax.hessian(lagrangian)(jnp.append(z, 0.0))

    W = jax.vmap(stage)(z, lam, steps)
    W_T = jax.hessian(lambda w: term(w[:-1], w[-1]))(jnp.append(x[-1], 0.0))
    H = (jnp.einsum("kai,kab,kbj->ij", Z, W[:, :-1, :-1], Z)
         + S_T.T @ W_T[:-1, :-1] @ S_T)
    b = jnp.einsum("kai,ka->i", Z, W[:, :-1, -1]) + S_T.T @ W_T[:-1, -1]  # ∂(∇ᵤJ)/∂θ · dθ
    free = ((u > lo) & (u < hi)).reshape(-1)
    H = jnp.where(free[:, None] & free[None, :], H, jnp.eye(T * nu, dtype=H.dtype))
    return jnp.linalg.solve(H, jnp.where(free, -b, 0.0)).reshape(T, nu)
