"""Direct single shooting with optax: the controls of a :class:`Problem` as a spline of K
knots, the shooting cost J(u(c)) minimised over the knots by first-order (Adam) or
quasi-Newton (L-BFGS) steps, gradients by reverse mode through the rollout.

Parametrisation (a documented choice): uₖ = Σⱼ Bⱼ(sₖ) cⱼ at the steps' normalised times
sₖ = k/(T−1), with Bⱼ the clamped uniform B-spline basis of degree 1 (``"linear"``: hat
functions, cⱼ the control values at K evenly spaced steps, linear in between; K = T is
the unreduced problem, B = I) or 3 (``"cubic"``: C² controls, cⱼ control points, K ≥ 4).
Each joint has its own knots, c (K, nu).

Torque box, on the knots (the basis is non-negative and sums to one, so every uₖ is a
convex combination of knots and lies in the box; for cubic splines a slightly smaller
set than all splines inside the box): L-BFGS optimises z with c = m + r·sin(z/r) on each
joint with both bounds finite (m, r the box's centre and half-width: a smooth,
unconstrained problem, c ≈ z inside, a bound reached at a finite z with ∂c/∂z = 0 there),
optax's L-BFGS with its zoom line search; Adam (and L-BFGS on one-sided bounds, a
projected heuristic) steps on c itself and projects it onto the box after every step.
Adam's learning rate decays by a cosine schedule to 1 % over ``max_iter``. Converged when
the projected gradient ‖c − Π(c − ∂J/∂c)‖∞ < ``tol``. A step to a non-finite cost
(e.g. an unstable open-loop rollout) stops with ``failed``.

Single shooting has no feedback: where the open-loop rollout is unstable (an arm held
upright, long horizons), ∂J/∂u grows with T and these methods stall where the DDP, whose
forward pass uses its feedback gains, does not.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import optax
import scipy.interpolate

from lietorch_cartan.optim import _dynamics, _progress
from lietorch_cartan.optim.ddp import _start
from lietorch_cartan.optim.problem import Problem

OPTIMIZERS = ("adam", "lbfgs")
SPLINES = {"linear": 1, "cubic": 3}


class DirectLog(NamedTuple):
    """Per-iteration record, each (max_iter + 1,), NaN past the end: row i the cost and the
    projected-gradient norm ‖·‖∞ (with respect to the knots) at the start of iteration i,
    row ``iterations`` those of the result."""
    cost: jax.Array
    grad_norm: jax.Array


class DirectSolution(NamedTuple):
    """x (T+1, nx), u (T, nu) = B·knots, knots (K, nu), cost, iterations (optimiser
    steps), converged (projected gradient < tol), failed (a step gave a non-finite cost
    or gradient: the last finite iterate is returned), stop (the final projected-gradient
    ‖·‖∞), log (:class:`DirectLog`)."""
    x: jax.Array
    u: jax.Array
    knots: jax.Array
    cost: jax.Array
    iterations: jax.Array
    converged: jax.Array
    failed: jax.Array
    stop: jax.Array
    log: DirectLog


def spline_basis(horizon: int, knots: int, spline: str = "linear") -> np.ndarray:
    """B (horizon, knots): the clamped uniform B-spline basis of :mod:`.direct`'s docstring
    at sₖ = k/(horizon − 1); rows are non-negative and sum to one."""
    if spline not in SPLINES:
        raise ValueError(f"spline must be one of {tuple(SPLINES)}, got {spline!r}")
    d = SPLINES[spline]
    if int(knots) != knots or not d + 1 <= knots <= horizon:
        raise ValueError(f"knots must be an integer in [{d + 1}, horizon={horizon}] for a "
                         f"{spline} spline, got {knots!r}")
    t = np.concatenate([np.zeros(d), np.linspace(0.0, 1.0, knots - d + 1), np.ones(d)])
    s = np.linspace(0.0, 1.0, horizon)
    return scipy.interpolate.BSpline.design_matrix(s, t, d).toarray()


@functools.partial(jax.jit, static_argnames=("problem", "optimizer", "knots", "spline",
                                             "max_iter", "progress"))
def solve_direct(problem: Problem, x0, params, u_init=None, *, optimizer: str = "lbfgs",
                 knots: int | None = None, spline: str = "linear", u_lower=None,
                 u_upper=None, max_iter: int = 1000, tol: float = 1e-6,
                 learning_rate=None, progress: bool = False) -> DirectSolution:
    """Minimise ``problem``'s cost from x0 (nx,) over ``knots`` (default T) spline knots
    (module docstring) with ``optimizer`` ``"lbfgs"`` or ``"adam"`` (then ``learning_rate``,
    its initial step in the controls' units, is required). ``u_init`` (T, nu) (default: the
    gravity torques at q0) is fitted by least squares and projected on the box;
    ``u_lower`` / ``u_upper`` as in :func:`~.ddp.solve`; ``progress`` a tqdm bar (silent
    under vmap). Returns a :class:`DirectSolution`; vmappable over x0, params, u_init,
    u_lower, u_upper."""
    if optimizer not in OPTIMIZERS:
        raise ValueError(f"optimizer must be one of {OPTIMIZERS}, got {optimizer!r}")
    if optimizer == "lbfgs" and learning_rate is not None:
        raise ValueError("learning_rate is for optimizer='adam' (L-BFGS uses a line search)")
    if optimizer == "adam" and learning_rate is None:
        raise ValueError("optimizer='adam' needs learning_rate (its initial step, in the "
                         "controls' units)")
    T = problem.horizon
    B = spline_basis(T, T if knots is None else knots, spline)
    x0, u0, lo, hi, _ = _start(problem, x0, u_init, u_lower, u_upper)
    B, pinv = jnp.asarray(B, x0.dtype), jnp.asarray(np.linalg.pinv(B), x0.dtype)
    # knots c = φ(z): the sine map where L-BFGS has both bounds finite, else c = z
    # projected on the box after each step
    sine = (optimizer == "lbfgs") & jnp.isfinite(lo) & jnp.isfinite(hi)
    mid = jnp.where(sine, 0.5 * (lo + hi), 0.0)
    half = jnp.where(sine, 0.5 * (hi - lo), 1.0)
    scale = jnp.where(half > 0, half, 1.0)

    def knots_of(z):
        return jnp.where(sine, mid + half * jnp.sin(z / scale), z)

    def cost_of_knots(c):
        u = B @ c
        return problem.total_cost(_dynamics.rollout(problem, x0, u), u, params)

    def cost(z):
        return cost_of_knots(knots_of(z))

    def evaluate(z):  # J, ∂J/∂z and ‖c − Π(c − ∂J/∂c)‖∞ from one gradient evaluation
        c, dc = jax.jvp(knots_of, (z,), (jnp.ones_like(z),))  # φ acts elementwise
        value, g = jax.value_and_grad(cost_of_knots)(c)
        return value, g * dc, jnp.max(jnp.abs(c - jnp.clip(c - g, lo, hi)))

    if optimizer == "adam":
        opt = optax.adam(optax.cosine_decay_schedule(learning_rate, max_iter, alpha=0.01))
    else:
        opt = optax.lbfgs()

    def cond(s):
        return (s["it"] < max_iter) & (s["stop"] >= tol) & ~s["failed"]

    def body(s):
        if optimizer == "adam":
            updates, state = opt.update(s["grad"], s["state"], s["z"])
        else:
            updates, state = opt.update(s["grad"], s["state"], s["z"], value=s["value"],
                                        grad=s["grad"], value_fn=cost)
        z = optax.apply_updates(s["z"], updates)
        z = jnp.where(sine, z, jnp.clip(z, lo, hi))
        value, grad, g = evaluate(z)
        failed = ~(jnp.isfinite(value) & jnp.all(jnp.isfinite(grad)))
        new = dict(z=z, state=state, value=value, grad=grad, stop=g)
        s = {**s, **jax.tree.map(lambda a, b: jnp.where(failed, a, b),
                                 {k: s[k] for k in new}, new)}
        it = s["it"] + jnp.where(failed, 0, 1)
        if progress:
            it = bar.update(it, it, s["value"], s["stop"])
        log = DirectLog(s["log"].cost.at[it].set(s["value"]),
                        s["log"].grad_norm.at[it].set(s["stop"]))
        return dict(s, it=it, log=log, failed=failed)

    c0 = jnp.clip(pinv @ u0, lo, hi)
    ratio = jnp.clip((c0 - mid) / scale, -1 + 1e-6, 1 - 1e-6)
    z0 = jnp.where(sine, scale * jnp.arcsin(ratio), c0)  # off the bounds, where ∂φ/∂z = 0
    value, grad, g0 = evaluate(z0)
    nan = jnp.full(max_iter + 1, jnp.nan, x0.dtype)
    bar = _progress.Bar(optimizer, max_iter, ("grad",)) if progress else None
    if progress:
        value = bar.start(value, value)
    s = dict(z=z0, state=opt.init(z0), value=value, grad=grad, it=0, stop=g0,
             failed=~jnp.isfinite(value), log=DirectLog(nan.at[0].set(value), nan.at[0].set(g0)))
    s = jax.lax.while_loop(cond, body, s)
    converged = s["stop"] < tol
    value = s["value"]
    if progress:
        value = bar.close(value, s["it"], value, converged, s["failed"])
    c = knots_of(s["z"])
    u = B @ c
    return DirectSolution(_dynamics.rollout(problem, x0, u), u, c, value, s["it"],
                          converged, s["failed"], s["stop"], s["log"])
