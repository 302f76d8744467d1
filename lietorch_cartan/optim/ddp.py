"""Box-constrained DDP (iLQR with Gauss–Newton costs) for :class:`Problem`.

Each iteration linearises the step F along the current trajectory (analytical derivatives,
:mod:`lietorch_cartan.optim._dynamics`), takes the quadratic cost models, and runs the
Riccati backward pass with Q-function (Tassa, Mansard & Todorov 2014, eqs. 5–6):

    Qₓ = ℓₓ + Fₓᵀ V′ₓ,  Qᵤ = ℓᵤ + Fᵤᵀ V′ₓ,  Qₓₓ = ℓₓₓ + Fₓᵀ V′ₓₓ Fₓ,
    Qᵤₓ = ℓᵤₓ + Fᵤᵀ V′ₓₓ Fₓ,  Qᵤᵤ = ℓᵤᵤ + Fᵤᵀ V′ₓₓ Fᵤ + μI,

where the control step δu = −k − K δx solves the box QP
min ½δuᵀQᵤᵤδu + Qᵤᵀδu, lb − u ≤ δu ≤ ub − u by projected Newton (Bertsekas 1982; Tassa
et al. §III.B, Crocoddyl's BoxQP), K = Q_ff⁻¹ Qᵤₓ on the free rows and 0 on the clamped
ones (without finite bounds: k = Q_uu⁻¹Qᵤ, K = Q_uu⁻¹Qᵤₓ, no QP), and V = Q(δx, −k − Kδx)
(the general expressions, valid with clamped rows), V′ₓₓ + μI.
The forward pass rolls out the nonlinear step with uₖ ← clip(uₖ − αkₖ − Kₖ(x̂ₖ − xₖ)) for
α = 1, ½, …, 2⁻⁹ and accepts the first α whose actual cost decrease is at least 0.1× the
predicted α·d₁ + ½α²·d₂ (d₁ = Σ Qᵤ·k, d₂ = −Σ kᵀQᵤᵤk). The regularisation μ follows
Crocoddyl's schedule (÷10 when α > ½, ×10 when α ≤ 0.01, failure at μ_max). Converged when
d₁ < ``tol`` at the current trajectory (first-order optimality: with no active bound
Qᵤ = ∂J/∂uₖ exactly).

Everything is one ``lax.while_loop``: ``jax.jit`` with the problem static, and ``jax.vmap``
over (x0, params, u_init, u_lower, u_upper) gives per-problem ``converged`` and ``iterations`` (a batch loops
until all problems have stopped; stopped ones are frozen). Each iteration also records
(:class:`Log`) the gradient ∂J/∂u of the current trajectory by the adjoint recursion
λ_T = ℓ_T,x, λₖ = ℓₓ + Fₓᵀλₖ₊₁, ∂J/∂uₖ = ℓᵤ + Fᵤᵀλₖ₊₁ on the same linearisation, projected
on the box (components at a bound that point outwards zeroed).
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from lietorch_cartan.dynamics import gravity_torques
from lietorch_cartan.optim import _dynamics, _progress
from lietorch_cartan.optim.problem import Problem, quadratic_model

ALPHAS = tuple(0.5 ** i for i in range(10))


class Log(NamedTuple):
    """Per-iteration record, each (max_iter + 1,), NaN past the end: row i is iteration i
    (row ``iterations`` the final trajectory): cost at its start, stop (its d₁), grad_norm
    (‖projected ∂J/∂u‖∞), reg (the μ it used), step (accepted α; 0 if rejected, NaN when
    none was tried). Without the last stop check (max_iter reached, failure) the last row
    holds only the cost."""
    cost: jax.Array
    stop: jax.Array
    grad_norm: jax.Array
    reg: jax.Array
    step: jax.Array


class Solution(NamedTuple):
    """x (T+1, nx), u (T, nu), K (T, nu, nx) and k (T, nu) of the last backward pass (the
    feedback law u = u* − K (x̂ − x*)), cost, iterations (accepted or rejected steps),
    converged (d₁ < tol reached), failed (regularisation exceeded μ_max, or the rollout of
    u_init is not finite), stop (final d₁), reg (final μ), log (:class:`Log`)."""
    x: jax.Array
    u: jax.Array
    K: jax.Array
    k: jax.Array
    cost: jax.Array
    iterations: jax.Array
    converged: jax.Array
    failed: jax.Array
    stop: jax.Array
    reg: jax.Array
    log: Log


def projected_gradient(g, u, lo, hi):
    """g with the components that push u (same shape) out of [lo, hi] zeroed."""
    return jnp.where(((u <= lo) & (g > 0)) | ((u >= hi) & (g < 0)), 0.0, g)


def box_qp(H, g, lower, upper, max_iter: int = 50, tol: float = 1e-20):
    """Projected Newton for min ½δᵀHδ + gᵀδ, lower ≤ δ ≤ upper (H (n, n) SPD, the rest
    (n,)), stopped when the free gradient's ‖·‖² ≤ tol·‖g‖² (relative, so a small g is
    still solved). Returns (δ, free mask (n,), Cholesky factor of H restricted to the free
    set, identity on the clamped rows)."""
    n = g.shape[0]
    eye = jnp.eye(n, dtype=H.dtype)
    f = lambda d: 0.5 * d @ H @ d + g @ d

    def reduced(d):
        grad = H @ d + g
        clamped = ((d <= lower) & (grad > 0)) | ((d >= upper) & (grad < 0))
        free = ~clamped
        Hf = jnp.where(free[:, None] & free[None, :], H, eye)
        return grad, free, jnp.linalg.cholesky(Hf)

    def cond(s):
        d, it, done = s
        return (it < max_iter) & ~done

    def body(s):
        d, it, _ = s
        grad, free, L = reduced(d)
        gf = jnp.where(free, grad, 0.0)
        step = -jax.scipy.linalg.cho_solve((L, True), gf)
        f0 = f(d)

        def search(a_s):
            a, _ = a_s
            trial = jnp.clip(d + a * step, lower, upper)
            return a * 0.5, trial

        def not_enough(a_s):
            a, trial = a_s
            return (a > 1e-10) & (f(trial) > f0 + 0.1 * grad @ (trial - d))

        a, trial = jax.lax.while_loop(not_enough, search,
                                      (jnp.asarray(0.5, H.dtype),
                                       jnp.clip(d + step, lower, upper)))
        small = gf @ gf <= tol * (g @ g)
        done = small | (a <= 1e-10)
        return jnp.where(small, d, trial), it + 1, done

    d, _, _ = jax.lax.while_loop(cond, body, (jnp.clip(jnp.zeros_like(g), lower, upper), 0,
                                              jnp.asarray(False)))
    _, free, L = reduced(d)
    free = free & (d > lower) & (d < upper)
    L = jnp.linalg.cholesky(jnp.where(free[:, None] & free[None, :], H, eye))
    return d, free, L


def _linearise(problem: Problem, xs, us, p):
    fx, fu = jax.vmap(lambda x, u: _dynamics.step_derivatives(problem, x, u)[1:])(xs[:-1], us)
    run = jax.vmap(lambda x, u: quadratic_model(problem.running, x, u, p, problem.dt))(xs[:-1], us)
    zero_u = jnp.zeros(problem.nu, xs.dtype)
    term = quadratic_model(problem.terminal, xs[-1], zero_u, p, 1.0)
    return fx, fu, run, term


def _backward(problem: Problem, us, lin, reg, lo, hi, boxed: bool):
    """Riccati pass: (k, K, d₁, d₂, ok, ∂J/∂u (T, nu)) with ok False when some Q_uu + μI is
    not SPD; ``boxed`` False (no finite bound): k = Q_uu⁻¹Q_u, K = Q_uu⁻¹Q_ux without the
    QP."""
    fx, fu, (_, lx, lu, lxx, lux, luu), term = lin
    _, Vx, _, Vxx, _, _ = term
    eye_x = jnp.eye(problem.nx, dtype=us.dtype)
    eye_u = jnp.eye(problem.nu, dtype=us.dtype)

    def body(carry, z):
        Vx, Vxx, lam = carry
        fx, fu, lx, lu, lxx, lux, luu, u = z
        grad, lam = lu + fu.T @ lam, lx + fx.T @ lam
        Qx, Qu = lx + fx.T @ Vx, lu + fu.T @ Vx
        Vxx_fx = Vxx @ fx
        Qxx, Qux = lxx + fx.T @ Vxx_fx, lux + fu.T @ Vxx_fx
        Quu = luu + fu.T @ Vxx @ fu + reg * eye_u
        if boxed:
            d, free, L = box_qp(Quu, Qu, lo - u, hi - u)
            k = -d
            K = jax.scipy.linalg.cho_solve((L, True), jnp.where(free[:, None], Qux, 0.0))
        else:
            L = jnp.linalg.cholesky(Quu)
            k = jax.scipy.linalg.cho_solve((L, True), Qu)
            K = jax.scipy.linalg.cho_solve((L, True), Qux)
        Vx = Qx - K.T @ Qu - Qux.T @ k + K.T @ (Quu @ k)
        Vxx = Qxx - K.T @ Qux - Qux.T @ K + K.T @ Quu @ K
        Vxx = 0.5 * (Vxx + Vxx.T) + reg * eye_x
        return (Vx, Vxx, lam), (k, K, Qu @ k, -k @ Quu @ k, grad)

    _, (k, K, d1, d2, grad) = jax.lax.scan(body, (Vx, Vxx + reg * eye_x, Vx),
                                           (fx, fu, lx, lu, lxx, lux, luu, us), reverse=True)
    ok = jnp.all(jnp.isfinite(k)) & jnp.all(jnp.isfinite(K))
    return k, K, jnp.sum(d1), jnp.sum(d2), ok, grad


def _forward(problem: Problem, xs, us, k, K, alpha, p, lo, hi):

    def body(x_new, z):
        x, u, k, K = z
        u_new = jnp.clip(u - alpha * k - K @ (x_new - x), lo, hi)
        return _dynamics.step(problem, x_new, u_new), (x_new, u_new)

    x_last, (x_new, u_new) = jax.lax.scan(body, xs[0], (xs[:-1], us, k, K))
    x_new = jnp.concatenate([x_new, x_last[None]])
    return x_new, u_new, problem.total_cost(x_new, u_new, p)


def _start(problem: Problem, x0, u_init, u_lower, u_upper):
    """Checked (x0 (nx,), clipped u_init (T, nu), lo (nu,), hi (nu,), boxed) of a solve;
    u_init None: the gravity torques at q0. ``boxed``: some bound is finite or given."""
    T, nu, nx = problem.horizon, problem.nu, problem.nx
    x0 = jnp.asarray(x0)
    if x0.shape != (nx,):
        raise ValueError(f"x0 must have shape ({nx},) (q, qd), got {x0.shape}")
    lo, hi = (jnp.broadcast_to(jnp.asarray(problem_b if b is None else b, x0.dtype), (nu,))
              for b, problem_b in ((u_lower, problem.u_lower), (u_upper, problem.u_upper)))
    boxed = (u_lower is not None or u_upper is not None
             or bool(np.isfinite(problem.u_lower).any() or np.isfinite(problem.u_upper).any()))
    if u_init is None:
        g = gravity_torques(problem.model, x0[:nu], problem.gravity)
        u_init = jnp.broadcast_to(g, (T, nu))
    u_init = jnp.asarray(u_init, x0.dtype)
    if u_init.shape != (T, nu):
        raise ValueError(f"u_init must have shape ({T}, {nu}), got {u_init.shape}")
    return x0, jnp.clip(u_init, lo, hi), lo, hi, boxed


@functools.partial(jax.jit, static_argnames=("problem", "max_iter", "progress"))
def solve(problem: Problem, x0, params, u_init=None, *, u_lower=None, u_upper=None,
          max_iter: int = 200,
          tol: float = 1e-9, reg_init: float = 1e-9, reg_min: float = 1e-9,
          reg_max: float = 1e9, reg_factor: float = 10.0, accept: float = 0.1,
          progress: bool = False) -> Solution:
    """Solve ``problem`` from x0 (nx,) with parameters ``params`` (the pytree the cost
    terms read) from the controls ``u_init`` (T, nu) (default: the gravity torques at q0,
    clipped to the box; a previous solution's ``u`` or :func:`~.mpc.shift` of it warm-starts).
    ``u_lower`` / ``u_upper`` (nu,) replace the problem's torque box
    (arrays: per-problem limits without recompiling). ``progress``: a tqdm bar (iteration,
    cost, stop d₁, gradient norm, μ, α), silent under ``jax.vmap``. Returns a
    :class:`Solution`; vmappable over x0, params, u_init, u_lower, u_upper.
    """
    T, nu, nx = problem.horizon, problem.nu, problem.nx
    x0, us, lo, hi, boxed = _start(problem, x0, u_init, u_lower, u_upper)
    xs = _dynamics.rollout(problem, x0, us)
    cost = problem.total_cost(xs, us, params)
    dtype = x0.dtype
    zeros_K = jnp.zeros((T, nu, nx), dtype)
    nan = jnp.full(max_iter + 1, jnp.nan, dtype)
    bar = _progress.Bar("ddp", max_iter, ("stop", "grad", "reg", "step")) if progress else None

    def cond(s):
        return (s["it"] < max_iter) & ~s["converged"] & ~s["failed"]

    def body(s):
        lin = _linearise(problem, s["x"], s["u"], params)
        k, K, d1, d2, ok, grad = _backward(problem, s["u"], lin, s["reg"], lo, hi, boxed)
        converged = ok & (jnp.abs(d1) < tol)
        grad_norm = jnp.max(jnp.abs(projected_gradient(grad, s["u"], lo, hi)))

        def line_search(carry):
            i, _, _, _, _ = carry
            a = jnp.asarray(ALPHAS, dtype)[i]
            x_new, u_new, c_new = _forward(problem, s["x"], s["u"], k, K, a, params, lo, hi)
            expected = a * (d1 + 0.5 * a * d2)
            good = jnp.isfinite(c_new) & ((s["cost"] - c_new >= accept * expected)
                                          | (jnp.abs(d1) < 1e-12))
            return i + 1, good, x_new, u_new, c_new

        def searching(carry):
            i, good, _, _, _ = carry
            return ~good & (i < len(ALPHAS))

        step = ok & ~converged
        i, good, x_new, u_new, c_new = jax.lax.while_loop(
            lambda c: step & searching(c), line_search,
            (0, jnp.asarray(False), s["x"], s["u"], s["cost"]))
        alpha = jnp.where(good, jnp.asarray(ALPHAS, dtype)[jnp.maximum(i - 1, 0)], 0.0)
        reg = jnp.where(ok & (alpha > 0.5), jnp.maximum(s["reg"] / reg_factor, reg_min), s["reg"])
        reg = jnp.where(~ok | (~converged & (alpha <= 0.01)),
                        jnp.minimum(s["reg"] * reg_factor, reg_max), reg)
        take = good & step
        row = (s["cost"], jnp.where(ok, d1, jnp.nan), jnp.where(ok, grad_norm, jnp.nan),
               s["reg"], jnp.where(step, alpha, jnp.nan))
        log = Log(*(buf.at[s["it"]].set(v) for buf, v in zip(s["log"], row)))
        it = s["it"] + jnp.where(converged, 0, 1)
        cost = jnp.where(take, c_new, s["cost"])
        if progress:
            it = bar.update(it, it, cost, *row[1:])
        return dict(x=jnp.where(take, x_new, s["x"]), u=jnp.where(take, u_new, s["u"]),
                    cost=cost, K=jnp.where(ok, K, s["K"]), k=jnp.where(ok, k, s["k"]),
                    it=it, converged=converged,
                    failed=~converged & (reg >= reg_max), stop=jnp.where(ok, d1, s["stop"]),
                    reg=reg, log=log)

    if progress:
        cost = bar.start(cost, cost)
    s = dict(x=xs, u=us, cost=cost, K=zeros_K, k=jnp.zeros((T, nu), dtype), it=0,
             converged=jnp.asarray(False), failed=~jnp.isfinite(cost),
             stop=jnp.asarray(jnp.inf, dtype), reg=jnp.asarray(reg_init, dtype),
             log=Log(nan, nan, nan, nan, nan))
    s = jax.lax.while_loop(cond, body, s)
    cost = s["cost"]
    if progress:
        cost = bar.close(cost, s["it"], cost, s["converged"], s["failed"])
    log = s["log"]._replace(cost=s["log"].cost.at[s["it"]].set(cost))
    return Solution(s["x"], s["u"], s["K"], s["k"], cost, s["it"], s["converged"],
                    s["failed"], s["stop"], s["reg"], log)
