"""Path and terminal constraints by an augmented Lagrangian around the box-DDP.

For a :class:`~.problem.Problem` with equalities h = 0 and inequalities g ≤ 0 at the steps
(``constraints``) and at x_T (``terminal_constraints``), :func:`solve_constrained` runs
outer iterations (Birgin & Martínez 2014, "Practical Augmented Lagrangian Methods for
Constrained Optimization", Algorithm 4.1; Powell–Hestenes–Rockafellar): with multipliers
(ν, λ ≥ 0) and a penalty ρ held fixed, the DDP of :mod:`.ddp` minimises

    L_ρ = J + Σ_nodes νᵀh + ½ρ‖h‖² + (1/2ρ)·Σᵢ (max(0, λᵢ + ρgᵢ)² − λᵢ²)

(the torque box stays exact; the terms' quadratic models take the constraints' Jacobians,
Hessian ρ(∂hᵀ∂h + ∂gᵀ diag[λ + ρg > 0] ∂g), as the residual costs' Gauss–Newton), warm-started
from the previous outer iteration (states and controls, so with gaps while the inner
solve has not closed them); then the multipliers move to ν ← ν + ρh, λ ← max(0, λ + ρg), and

    V = max(‖h‖∞, ‖max(g, −λ/ρ)‖∞)

(feasibility and complementarity, λ the subproblem's) decides the penalty: ρ ← min(γρ, ρ_max)
unless V ≤ τ·V_previous. Converged when the inner DDP converged (d₁ < ``tol``) and
V ≤ ``constraint_tol``: with the new multipliers ∇ᵤ(J + νᵀh + λᵀg) = ∇ᵤL_ρ ≈ 0 (stationarity),
λ ≥ 0, g ≤ V and |λᵢgᵢ| small (complementarity). Failed when the DDP failed, or when ρ is at
ρ_max and V no longer decreases (an infeasible problem ends so, never as converged).

Jittable and vmappable like :func:`~.ddp.solve` (one ``lax.while_loop`` around the DDP's):
per-problem ``converged``, ``failed``, outer ``iterations`` and ``inner_iterations``.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import jax
import jax.numpy as jnp

from lietorch_cartan.optim import _progress, ddp
from lietorch_cartan.optim.problem import Problem


class Multipliers(NamedTuple):
    """Per constraint kind (also the layout of the constraint values): eq (T, n_h) and
    ineq (T, n_g) of the path constraints at steps 0…T−1, terminal_eq (n_hT,) and
    terminal_ineq (n_gT,)."""
    eq: jax.Array
    ineq: jax.Array
    terminal_eq: jax.Array
    terminal_ineq: jax.Array


class ConstrainedLog(NamedTuple):
    """Per outer iteration, each (max_outer,), NaN past the end: row i the cost J (without
    the constraint terms) after its DDP solve, violation (its V), penalty (the ρ it used)
    and inner (its DDP iterations)."""
    cost: jax.Array
    violation: jax.Array
    penalty: jax.Array
    inner: jax.Array


class ConstrainedSolution(NamedTuple):
    """x (T+1, nx), u (T, nu), K, k (the last DDP's feedback), cost (J, without the
    constraint terms), iterations (outer), inner_iterations (DDP iterations in all),
    converged, failed (module docstring), max_equality (max |h|), max_inequality
    (max(0, max g)), violation (V), multipliers (:class:`Multipliers`, the last update),
    penalty (the last ρ), log (:class:`ConstrainedLog`)."""
    x: jax.Array
    u: jax.Array
    K: jax.Array
    k: jax.Array
    cost: jax.Array
    iterations: jax.Array
    inner_iterations: jax.Array
    converged: jax.Array
    failed: jax.Array
    max_equality: jax.Array
    max_inequality: jax.Array
    violation: jax.Array
    multipliers: Multipliers
    penalty: jax.Array
    log: ConstrainedLog


def constraint_values(problem: Problem, xs, us, params) -> Multipliers:
    """h and g at every node of (xs (T+1, nx), us (T, nu)), laid out as :class:`Multipliers`."""
    h, g = jax.vmap(problem.path_constraint_values, (0, 0, None, 0))(
        xs[:-1], us, params, jnp.arange(problem.horizon))
    return Multipliers(h, g, *problem.terminal_constraint_values(xs[-1], params))


def _phr(h, g, nu, lam, rho):
    """The augmented-Lagrangian terms of one node (module docstring)."""
    return (nu @ h + 0.5 * rho * (h @ h)
            + (jnp.sum(jnp.maximum(lam + rho * g, 0.0) ** 2) - lam @ lam) / (2 * rho))


def _phr_model(values, x, u, nu, lam, rho):
    """(value, ∂ₓ, ∂ᵤ, ∂ₓₓ, ∂ᵤₓ, ∂ᵤᵤ) of one node's terms, ``values(x, u)`` → (h, g), with
    the Jacobians' Hessian (module docstring)."""
    nx = x.shape[0]
    z = jnp.concatenate([x, u])
    fn = lambda z: values(z[:nx], z[nx:])  # noqa: E731
    (h, g), (Jh, Jg) = fn(z), jax.jacfwd(fn)(z)
    wg = lam + rho * g
    active = wg > 0
    grad = Jh.T @ (nu + rho * h) + Jg.T @ jnp.where(active, wg, 0.0)
    hess = rho * (Jh.T @ Jh + Jg.T @ jnp.where(active[:, None], Jg, 0.0))
    return (_phr(h, g, nu, lam, rho), grad[:nx], grad[nx:], hess[:nx, :nx], hess[nx:, :nx],
            hess[nx:, nx:])


def augmented_objective(problem: Problem, params, mult: Multipliers, rho) -> ddp.Objective:
    """L_ρ of the module docstring as the DDP's :class:`~.ddp.Objective`."""
    base = ddp.objective(problem, params)
    path = lambda k: lambda x, u: problem.path_constraint_values(x, u, params, k)  # noqa: E731
    term = lambda x, u: problem.terminal_constraint_values(x, params)  # noqa: E731

    def cost(xs, us):
        c = constraint_values(problem, xs, us, params)
        run = jax.vmap(_phr, (0, 0, 0, 0, None))(c.eq, c.ineq, mult.eq, mult.ineq, rho)
        return (base.cost(xs, us) + jnp.sum(run)
                + _phr(c.terminal_eq, c.terminal_ineq, mult.terminal_eq, mult.terminal_ineq, rho))

    def quadratic(xs, us):
        run, end = base.quadratic(xs, us)
        run_al = jax.vmap(lambda x, u, nu, lam, k: _phr_model(path(k), x, u, nu, lam, rho))(
            xs[:-1], us, mult.eq, mult.ineq, jnp.arange(problem.horizon))
        end_al = _phr_model(term, xs[-1], jnp.zeros_like(us[0]), mult.terminal_eq,
                            mult.terminal_ineq, rho)
        add = lambda a, b: tuple(x + y for x, y in zip(a, b))  # noqa: E731
        return add(run, run_al), add(end, end_al)

    return ddp.Objective(cost, quadratic)


def _max_abs(*arrays):
    return functools.reduce(jnp.maximum, [jnp.max(jnp.abs(a), initial=0.0) for a in arrays])


@functools.partial(jax.jit, static_argnames=("problem", "max_iter", "max_outer", "progress"))
def solve_constrained(problem: Problem, x0, params, u_init=None, x_init=None, *,
                      u_lower=None, u_upper=None, max_iter: int = 200, max_outer: int = 30,
                      tol: float = 1e-9, constraint_tol: float = 1e-8,
                      penalty_init: float = 10.0, penalty_factor: float = 10.0,
                      penalty_max: float = 1e10, decrease: float = 0.25,
                      progress: bool = False) -> ConstrainedSolution:
    """Solve ``problem`` with its path and terminal constraints (module docstring) from x0,
    ``u_init``, ``x_init``, with ``u_lower`` / ``u_upper``, ``max_iter`` and ``tol`` (each
    inner DDP's) as in :func:`~.ddp.solve`; ``max_outer`` outer iterations at most, stopped
    at V ≤ ``constraint_tol``; the penalty starts at ``penalty_init`` and grows by
    ``penalty_factor`` up to ``penalty_max`` unless V fell below ``decrease`` × its previous
    value. ``progress``: a tqdm bar over the outer iterations (cost, V, ρ, inner
    iterations), silent under vmap. Returns a :class:`ConstrainedSolution`; vmappable over
    x0, params, u_init, x_init, u_lower, u_upper."""
    if not problem.constrained:
        raise ValueError("the problem has no path or terminal constraints: use optim.solve")
    x0, us, lo, hi, boxed = ddp._start(problem, x0, u_init, u_lower, u_upper, constrained=True)
    xs, gaps = ddp._initial_states(problem, x0, us, x_init)
    dtype = x0.dtype
    T, nu, nx = problem.horizon, problem.nu, problem.nx
    c0 = constraint_values(problem, xs, us, params)
    nan = jnp.full(max_outer, jnp.nan, dtype)
    bar = _progress.Bar("al", max_outer, ("viol", "penalty", "inner")) if progress else None

    def cond(s):
        return (s["it"] < max_outer) & ~s["converged"] & ~s["failed"]

    def body(s):
        rho, mult = s["rho"], s["mult"]
        sol, gaps = ddp._ddp(problem, augmented_objective(problem, params, mult, rho), x0,
                             s["x"], s["u"], s["gaps"], lo, hi, boxed, max_iter=max_iter,
                             tol=tol)
        c = constraint_values(problem, sol.x, sol.u, params)
        V = _max_abs(c.eq, c.terminal_eq, jnp.maximum(c.ineq, -mult.ineq / rho),
                     jnp.maximum(c.terminal_ineq, -mult.terminal_ineq / rho))
        new = Multipliers(mult.eq + rho * c.eq, jnp.maximum(mult.ineq + rho * c.ineq, 0.0),
                          mult.terminal_eq + rho * c.terminal_eq,
                          jnp.maximum(mult.terminal_ineq + rho * c.terminal_ineq, 0.0))
        converged = sol.converged & (V <= constraint_tol)
        improved = V <= decrease * s["V"]
        failed = sol.failed | (~converged & ~improved & (rho >= penalty_max))
        cost = problem.total_cost(sol.x, sol.u, params)
        row = (cost, V, rho, sol.iterations.astype(dtype))
        log = ConstrainedLog(*(buf.at[s["it"]].set(v) for buf, v in zip(s["log"], row)))
        it = s["it"] + 1
        if progress:
            it = bar.update(it, it, cost, V, rho, sol.iterations)
        return dict(x=sol.x, u=sol.u, gaps=gaps, K=sol.K, k=sol.k, cost=cost, c=c, mult=new,
                    rho=jnp.where(converged | improved, rho,
                                  jnp.minimum(rho * penalty_factor, penalty_max)),
                    V=V, it=it, inner=s["inner"] + sol.iterations, converged=converged,
                    failed=failed, log=log)

    cost = problem.total_cost(xs, us, params)
    if progress:
        cost = bar.start(cost, cost)
    s = dict(x=xs, u=us, gaps=gaps, K=jnp.zeros((T, nu, nx), dtype), k=jnp.zeros((T, nu), dtype),
             cost=cost, c=c0, mult=jax.tree.map(jnp.zeros_like, c0),
             rho=jnp.asarray(penalty_init, dtype),
             V=jnp.asarray(jnp.inf, dtype), it=0, inner=0, converged=jnp.asarray(False),
             failed=~jnp.isfinite(cost), log=ConstrainedLog(nan, nan, nan, nan))
    s = jax.lax.while_loop(cond, body, s)
    cost = s["cost"]
    if progress:
        cost = bar.close(cost, s["it"], cost, s["converged"], s["failed"])
    c = s["c"]
    return ConstrainedSolution(
        s["x"], s["u"], s["K"], s["k"], cost, s["it"], s["inner"], s["converged"], s["failed"],
        _max_abs(c.eq, c.terminal_eq),
        jnp.maximum(jnp.max(c.ineq, initial=0.0), jnp.max(c.terminal_ineq, initial=0.0)),
        s["V"], s["mult"], s["rho"], s["log"])
