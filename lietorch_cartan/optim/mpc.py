"""Warm starts and receding-horizon control (MPC) with the box-DDP.

:func:`shift` moves a solution's controls one step earlier (the last repeated), the warm
start of the next solve one step later. :func:`mpc` closes the loop: at each step it
solves the problem from the current state, warm-started by the shifted previous solution
(the first solve starts from ``u_init``, default the gravity torques), applies the first
control for one step of the problem's own dynamics, and moves on; the horizon recedes
(the same T steps, the same params, from each new state: a :class:`~.problem.PerStep`
path stays tied to the horizon's nodes, it is not shifted with time). For another plant
(model mismatch, MuJoCo), or to move a time-varying reference along, write the loop with
:func:`shift` and :func:`~.ddp.solve`.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import jax
import jax.numpy as jnp

from lietorch_cartan.optim import _dynamics
from lietorch_cartan.optim.ddp import _start, solve
from lietorch_cartan.optim.problem import Problem


def shift(solution):
    """The controls (T, nu) of ``solution`` (anything with ``u``, or the array itself)
    advanced by one step: u[1:] then u[-1] repeated. Batched controls (..., T, nu) too."""
    u = getattr(solution, "u", solution)
    return jnp.concatenate([u[..., 1:, :], u[..., -1:, :]], axis=-2)


class ClosedLoop(NamedTuple):
    """x (steps+1, nx) the closed-loop states (x[0] = x0), u (steps, nu) the applied
    controls; per re-solve (steps,): cost (its optimal cost), iterations, converged."""
    x: jax.Array
    u: jax.Array
    cost: jax.Array
    iterations: jax.Array
    converged: jax.Array


@functools.partial(jax.jit, static_argnames=("problem", "steps", "max_iter"))
def mpc(problem: Problem, x0, params, steps: int, u_init=None, *, u_lower=None,
        u_upper=None, max_iter: int = 200, tol: float = 1e-9) -> ClosedLoop:
    """``steps`` steps of receding-horizon control of ``problem`` from x0 (nx,) (module
    docstring); ``u_init`` (T, nu) seeds the first solve; ``u_lower`` / ``u_upper``,
    ``max_iter``, ``tol`` as in :func:`~.ddp.solve`. Returns a :class:`ClosedLoop`;
    vmappable over x0, params, u_init, u_lower, u_upper."""
    if int(steps) != steps or steps < 1:
        raise ValueError(f"steps must be a positive integer, got {steps!r}")
    x0, u0, _, _, _ = _start(problem, x0, u_init, u_lower, u_upper)

    def body(carry, _):
        x, guess = carry
        s = solve(problem, x, params, guess, u_lower=u_lower, u_upper=u_upper,
                  max_iter=max_iter, tol=tol)
        x_next = _dynamics.step(problem, x, s.u[0])
        return (x_next, shift(s)), (x_next, s.u[0], s.cost, s.iterations, s.converged)

    _, (xs, us, cost, iterations, converged) = jax.lax.scan(body, (x0, u0), None, steps)
    return ClosedLoop(jnp.concatenate([x0[None], xs]), us, cost, iterations, converged)
