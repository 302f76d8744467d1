"""Box-constrained DDP (iLQR with Gauss–Newton costs) for :class:`Problem`, with multiple
shooting from an infeasible start (Crocoddyl's feasibility-driven DDP).

Each iteration linearises the step F along the current trajectory (analytical derivatives,
:mod:`lietorch_cartan.optim._dynamics`), takes the quadratic cost models, and runs the
Riccati backward pass with Q-function (Tassa, Mansard & Todorov 2014, eqs. 5–6):

    Qₓ = ℓₓ + Fₓᵀ V′ₓ,  Qᵤ = ℓᵤ + Fᵤᵀ V′ₓ,  Qₓₓ = ℓₓₓ + Fₓᵀ V′ₓₓ Fₓ,
    Qᵤₓ = ℓᵤₓ + Fᵤᵀ V′ₓₓ Fₓ,  Qᵤᵤ = ℓᵤᵤ + Fᵤᵀ V′ₓₓ Fᵤ + μI,

where the control step δu = −k − K δx solves the box QP
min ½δuᵀQᵤᵤδu + Qᵤᵀδu, lb − u ≤ δu ≤ ub − u by projected Newton (Bertsekas 1982; Tassa
et al. §III.B, Crocoddyl's BoxQP), K = Q_ff⁻¹ Qᵤₓ on the free rows and 0 on the clamped
ones (without finite bounds: k = Q_uu⁻¹Qᵤ, K = Q_uu⁻¹Qᵤₓ, no QP), and V = Q(δx, −k − Kδx)
(the general expressions, valid with clamped rows), V′ₓₓ + μI. On the CPU with a C++
compiler the pass, box QP included, is one native kernel (:mod:`._riccati`).
The forward pass rolls out the nonlinear step with uₖ ← clip(uₖ − αkₖ − Kₖ(x̂ₖ ⊖ xₖ)) for
α = 1, ½, …, 2⁻⁹ (on the CPU, for fixed-base models stepped by semi-implicit Euler, one
native kernel, :mod:`._forward`) and accepts the first α whose actual cost decrease is at
least 0.1× the predicted α·d₁ + ½α²·d₂ (d₁ = Σ Qu·k, d₂ = −Σ kᵀQᵤᵤk). The regularisation μ follows
Crocoddyl's schedule (÷10 when α > ½, ×10 when α ≤ 0.01, failure at μ_max). Converged when
d₁ < ``tol`` at the current, feasible trajectory (first-order optimality: with no active
bound Qᵤ = ∂J/∂uₖ exactly).

Multiple shooting (Mastalli et al. 2020, "Crocoddyl: an efficient and versatile framework
for multi-contact optimal control", §IV; Crocoddyl's ``SolverFDDP``): the states are
decision variables too, started from ``x_init``, with the gaps f̄₀ = x₀ ⊖ x̄₀,
f̄ₖ₊₁ = F(x̄ₖ, ūₖ) ⊖ x̄ₖ₊₁ (⊖ wraps continuous-joint angles, :mod:`._dynamics`, as in the
feedback's x̂ₖ ⊖ xₖ). The backward pass takes V′ₓ at the rolled-out state,
V′ₓ + V′ₓₓ f̄ₖ₊₁; the forward pass closes the gaps by (1 − α): x̂₀ = x₀ − (1 − α)f̄₀,
x̂ₖ₊₁ = F(x̂ₖ, ûₖ) − (1 − α)f̄ₖ₊₁, so a full step (α = 1) makes the trajectory a rollout
(the gaps exactly 0) and the solve feasible for good. The expected decrease is FDDP's
(Crocoddyl's ``updateExpectedImprovement`` / ``expectedImprovement``),
α(d₁ + dᵥ) + ½α²(d₂ − 2dᵥ) with, over the nodes k = 0…T and Vₓ the augmented gradient,
d₁ −= Σ Vₓ,ₖ·f̄ₖ, d₂ += Σ f̄ₖᵀVₓₓ,ₖf̄ₖ and dᵥ = Σ f̄ₖᵀVₓₓ,ₖ(x̂ₖ ⊖ x̄ₖ); a step whose expected
change is negative (closing the gaps may raise the cost) is accepted when the cost rises
by less than 2× it (Crocoddyl's th_acceptnegstep). From a feasible start (no ``x_init``)
the gaps are zero and no gap term is traced.

Everything is one ``lax.while_loop``: ``jax.jit`` with the problem static, and ``jax.vmap``
over (x0, params, u_init, x_init, u_lower, u_upper) gives per-problem ``converged`` and
``iterations`` (a batch loops until all problems have stopped; stopped ones are frozen).
The loop's state is resumable (:func:`_state`, :func:`_iterate`, :func:`_solution`): for
many problems whose iteration counts differ, :func:`~.batch.solve_batch` with
``narrow=True`` runs it in rounds and narrows the batch to the problems still running.
Each iteration also records (:class:`Log`) the gradient ∂J/∂u of the current trajectory by
the adjoint recursion λ_T = ℓ_T,x, λₖ = ℓₓ + Fₓᵀλₖ₊₁, ∂J/∂uₖ = ℓᵤ + Fᵤᵀλₖ₊₁ on the same
linearisation (with gaps: the gradient of the Lagrangian J + Σ λₖ₊₁ᵀ(F(xₖ, uₖ) − xₖ₊₁)),
projected on the box (components at a bound that point outwards zeroed), and the gaps'
‖f̄‖∞ (Crocoddyl's ffeas).
"""

from __future__ import annotations

import functools
from typing import Callable, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from lietorch_cartan.dynamics import gravity_torques
from lietorch_cartan.optim import _dynamics, _progress, _riccati
from lietorch_cartan.optim import _forward as _forward_native
from lietorch_cartan.optim.problem import Problem, quadratic_model, residual_jacobian

ALPHAS = tuple(0.5 ** i for i in range(10))
ACCEPT_NEGATIVE = 2.0  # Crocoddyl's th_acceptnegstep


class Log(NamedTuple):
    """Per-iteration record, each (max_iter + 1,), NaN past the end: row i is iteration i
    (row ``iterations`` the final trajectory): cost at its start, stop (its d₁), grad_norm
    (‖projected ∂J/∂u‖∞), reg (the μ it used), step (accepted α; 0 if rejected, NaN when
    none was tried), gap (‖f̄‖∞ of its gaps, 0 once feasible). Without the last stop check
    (max_iter reached, failure) the last row holds only the cost and the gap."""
    cost: jax.Array
    stop: jax.Array
    grad_norm: jax.Array
    reg: jax.Array
    step: jax.Array
    gap: jax.Array


class Solution(NamedTuple):
    """x (T+1, nx), u (T, nu), K (T, nu, nx) and k (T, nu) of the last backward pass (the
    feedback law u = u* − K (x̂ − x*)), cost, iterations (accepted or rejected steps),
    converged (d₁ < tol reached on a feasible trajectory), failed (regularisation exceeded
    μ_max, or the cost of the start is not finite), stop (final d₁), reg (final μ), log
    (:class:`Log`)."""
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


class Objective(NamedTuple):
    """The cost the DDP minimises: cost(xs, us) a scalar, quadratic(xs, us) the stage models
    (running: each field of `quadratic_model` stacked over the T steps; terminal)."""
    cost: Callable
    quadratic: Callable


def objective(problem: Problem, params) -> Objective:
    """``problem``'s own cost with ``params`` (step k's terms with
    ``problem.node_params(params, k)``)."""
    def quadratic(xs, us):
        return problem.by_node(
            xs, us, params, residual_jacobian,
            lambda x, u, q, given: quadratic_model(problem.running, x, u, q, problem.dt, given),
            lambda x, u, q, given: quadratic_model(problem.terminal, x, u, q, 1.0, given))

    return Objective(lambda xs, us: problem.total_cost(xs, us, params), quadratic)


def _linearise(problem: Problem, xs, us, obj: Objective):
    """(Fₓ (T, nx, nx), Fᵤ (T, nx, nu), the semi-implicit Euler step's factors
    (∂q̈/∂q, ∂q̈/∂q̇, M⁻¹) (each (T, nv, nv); None for RK4), the running stage models, the
    terminal one) along (xs, us); XLA drops whichever of the first three is not used."""
    if problem.integrator == "rk4":
        fx, fu = jax.vmap(lambda x, u: _dynamics.step_derivatives(problem, x, u)[1:])(
            xs[:-1], us)
        factors = None
    else:
        factors = jax.vmap(lambda x, u: _dynamics.euler_factors(problem, x, u))(xs[:-1], us)
        fx, fu = _dynamics.euler_jacobians(problem.dt, *factors)
    return (fx, fu, factors) + obj.quadratic(xs, us)


def _backward(problem: Problem, us, gaps, lin, reg, lo, hi, boxed: bool):
    """Riccati pass: (k, K, d₁, d₂, Vₓₓf̄ (T+1, nx), ok, ∂J/∂u (T, nu)) with ok False when
    some Q_uu + μI is not SPD; d₁, d₂ include the gaps' terms (module docstring; gaps None:
    a feasible solve, no gap terms traced, Vₓₓf̄ None); ``boxed`` False (no finite bound):
    k = Q_uu⁻¹Q_u, K = Q_uu⁻¹Q_ux without the QP."""
    fx, fu, factors, (_, lx, lu, lxx, lux, luu), term = lin
    _, Vx, _, Vxx, _, _ = term
    nx = problem.nx
    eye_x = jnp.eye(nx, dtype=us.dtype)
    Vxx = Vxx + reg * eye_x
    Vx_T, Vxx_f_T = Vx, None
    if gaps is not None:
        Vxx_f_T = Vxx @ gaps[-1]
        Vx_T = Vx + Vxx_f_T  # at the rolled-out terminal state

    f = None if gaps is None else gaps[:-1]
    if _riccati.available(us.dtype, nx + problem.nu):  # the scan below, natively
        zeros = jnp.zeros((problem.horizon, nx), us.dtype)
        step = (fx, fu) if factors is None else (*factors, problem.dt)
        k, K, d1, d2, grad, Vxx_f = _riccati.backward(step, lx, lu, lxx, lux, luu, Vx_T, Vxx,
                                                      Vx, zeros if f is None else f, reg,
                                                      (us, lo, hi) if boxed else None)
        return _backward_totals(k, K, d1, d2, grad, Vxx_f, Vx_T, Vxx_f_T, gaps)

    # the stage models on z = (x, u): F = [Fₓ Fᵤ] (T, nx, nz), ℓ_z (T, nz), ℓ_zz + μ on uu
    F = jnp.concatenate([fx, fu], axis=2)
    lz = jnp.concatenate([lx, lu], axis=1)
    lzz = jnp.concatenate([jnp.concatenate([lxx, jnp.swapaxes(lux, 1, 2)], axis=2),
                           jnp.concatenate([lux, luu + reg * jnp.eye(problem.nu, dtype=us.dtype)],
                                           axis=2)], axis=1)

    def body(carry, z):  # few, larger products: XLA:CPU's time here is per operation
        Vx, Vxx, lam = carry
        F, lz, lzz, u, f = z
        g = lz[:, None] + F.T @ jnp.stack([Vx, lam], axis=1)  # (Q_z, ∂J/∂z)
        Qz, lam, grad = g[:, 0], g[:nx, 1], g[nx:, 1]
        Qzz = lzz + F.T @ (Vxx @ F)
        Qx, Qu, Qxx, Qux, Quu = Qz[:nx], Qz[nx:], Qzz[:nx, :nx], Qzz[nx:, :nx], Qzz[nx:, nx:]
        if boxed:
            d, free, L = box_qp(Quu, Qu, lo - u, hi - u)
            k = -d
            K = jax.scipy.linalg.cho_solve((L, True), jnp.where(free[:, None], Qux, 0.0))
            Vx = Qx - K.T @ Qu - Qux.T @ k + K.T @ (Quu @ k)
            Vxx = Qxx - K.T @ Qux - Qux.T @ K + K.T @ Quu @ K
            d1, d2 = Qu @ k, -k @ Quu @ k
        else:  # k = Q_uu⁻¹Q_u, K = Q_uu⁻¹Q_ux: V = Q_x − Q_uxᵀk, Vₓₓ = Q_xx − Q_uxᵀK
            kK = jax.scipy.linalg.cho_solve((jnp.linalg.cholesky(Quu), True),
                                            jnp.concatenate([Qu[:, None], Qux], axis=1))
            k, K = kK[:, 0], kK[:, 1:]
            V = jnp.concatenate([Qx[:, None], Qxx], axis=1) - Qux.T @ kK
            Vx, Vxx = V[:, 0], V[:, 1:]
            d1 = Qu @ k
            d2 = -d1
        Vxx = 0.5 * (Vxx + Vxx.T) + reg * eye_x
        if gaps is None:
            return (Vx, Vxx, lam), (k, K, d1, d2, grad)
        Vxx_f = Vxx @ f
        Vx = Vx + Vxx_f
        return (Vx, Vxx, lam), (k, K, d1 - Vx @ f, d2 + f @ Vxx_f, grad, Vxx_f)

    _, (k, K, d1, d2, grad, *Vxx_f) = jax.lax.scan(
        body, (Vx_T, Vxx, Vx), (F, lz, lzz, us, f), reverse=True)
    return _backward_totals(k, K, d1, d2, grad, Vxx_f[0] if Vxx_f else None, Vx_T, Vxx_f_T,
                            gaps)


def _backward_totals(k, K, d1, d2, grad, Vxx_f, Vx_T, Vxx_f_T, gaps):
    """:func:`_backward`'s result from the per-node (k, K, d₁, d₂, ∂J/∂u, Vₓₓf̄) of the pass
    and the terminal node's V′ₓ, V′ₓₓf̄_T."""
    ok = jnp.all(jnp.isfinite(k)) & jnp.all(jnp.isfinite(K))
    d1 = jnp.sum(d1)
    if gaps is None:
        return k, K, d1, jnp.sum(d2), None, ok, grad
    Vxx_f = jnp.concatenate([Vxx_f, Vxx_f_T[None]])
    f_T = gaps[-1]
    return k, K, d1 - Vx_T @ f_T, jnp.sum(d2) + f_T @ Vxx_f_T, Vxx_f, ok, grad


def _forward(problem: Problem, x0, xs, us, gaps, k, K, alpha, obj: Objective, lo, hi):
    """(x̂ (T+1, nx), û (T, nu), their gaps (T+1, nx) (None when gaps is None: a
    rollout), cost) of step α; on the CPU (fixed base, semi-implicit Euler) one native
    kernel (:mod:`._forward`)."""
    f = None if gaps is None else gaps[:-1]
    if _forward_native.available(problem, us.dtype):
        x_new, u_new, nxt = _forward_native.forward(
            problem, x0, xs, us, k, K, jnp.zeros_like(xs[:-1]) if f is None else f, alpha,
            lo, hi)
        x_last = nxt[-1]
    else:
        def body(x_next, z):
            x, u, k, K, f = z
            x_new = x_next if f is None else x_next - (1 - alpha) * f
            u_new = jnp.clip(u - alpha * k - K @ _dynamics.difference(problem.model, x_new, x),
                             lo, hi)
            nxt = _dynamics.step(problem, x_new, u_new)
            return nxt, (x_new, u_new, nxt)

        x_last, (x_new, u_new, nxt) = jax.lax.scan(body, x0, (xs[:-1], us, k, K, f))
    if gaps is None:
        x_new = jnp.concatenate([x_new, x_last[None]])
        return x_new, u_new, None, obj.cost(x_new, u_new)
    x_new = jnp.concatenate([x_new, (x_last - (1 - alpha) * gaps[-1])[None]])
    gaps_new = _dynamics.difference(problem.model, jnp.concatenate([x0[None], nxt]), x_new)
    return x_new, u_new, gaps_new, obj.cost(x_new, u_new)


def _start(problem: Problem, x0, u_init, u_lower, u_upper, constrained: bool = False):
    """Checked (x0 (nx,), clipped u_init (T, nu), lo (nu,), hi (nu,), boxed) of a solve;
    u_init None: the gravity torques at q0. ``boxed``: some bound is finite or given.
    A problem with constraints is refused unless ``constrained`` (its solver's call)."""
    T, nu, nx = problem.horizon, problem.nu, problem.nx
    if problem.constrained and not constrained:
        raise ValueError("the problem has path or terminal constraints: solve it with "
                         "optim.solve_constrained")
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


def _initial_states(problem: Problem, x0, us, x_init):
    """(xs (T+1, nx), gaps (T+1, nx)): the rollout of us and None (a feasible solve) when
    x_init is None, else x_init and its gaps f̄₀ = x0 ⊖ x_init[0],
    f̄ₖ₊₁ = F(x_initₖ, uₖ) ⊖ x_initₖ₊₁ (:func:`~._dynamics.difference`)."""
    shape = (problem.horizon + 1, problem.nx)
    if x_init is None:
        if _forward_native.available(problem, us.dtype):  # the scan: 100 steps of small thunks
            return _forward_native.rollout(problem, x0, us), None
        return _dynamics.rollout(problem, x0, us), None
    xs = jnp.asarray(x_init, x0.dtype)
    if xs.shape != shape:
        raise ValueError(f"x_init must have shape {shape}, got {xs.shape}")
    nxt = jax.vmap(lambda x, u: _dynamics.step(problem, x, u))(xs[:-1], us)
    return xs, _dynamics.difference(problem.model, jnp.concatenate([x0[None], nxt]), xs)


@functools.partial(jax.jit, static_argnames=("problem", "max_iter", "progress"))
def solve(problem: Problem, x0, params, u_init=None, x_init=None, *, u_lower=None,
          u_upper=None, max_iter: int = 200, tol: float = 1e-9, reg_init: float = 1e-9,
          reg_min: float = 1e-9, reg_max: float = 1e9, reg_factor: float = 10.0,
          accept: float = 0.1, progress: bool = False) -> Solution:
    """Solve ``problem`` from x0 (nx,) with parameters ``params`` (the pytree the cost
    terms read) from the controls ``u_init`` (T, nu) (default: the gravity torques at q0,
    clipped to the box; a previous solution's ``u`` or :func:`~.mpc.shift` of it
    warm-starts) and the states ``x_init`` (T+1, nx) (default: the rollout of u_init; any
    other guess, even x_init[0] ≠ x0, starts the multiple-shooting solve with its gaps).
    ``u_lower`` / ``u_upper`` (nu,) replace the problem's torque box
    (arrays: per-problem limits without recompiling). ``progress``: a tqdm bar (iteration,
    cost, stop d₁, gradient norm, μ, α), silent under ``jax.vmap``. Returns a
    :class:`Solution`; vmappable over x0, params, u_init, x_init, u_lower, u_upper.
    """
    x0, us, lo, hi, boxed = _start(problem, x0, u_init, u_lower, u_upper)
    xs, gaps = _initial_states(problem, x0, us, x_init)
    return _ddp(problem, objective(problem, params), x0, xs, us, gaps, lo, hi, boxed,
                max_iter=max_iter, tol=tol, reg_init=reg_init, reg_min=reg_min,
                reg_max=reg_max, reg_factor=reg_factor, accept=accept, progress=progress)[0]


def _ddp(problem: Problem, obj: Objective, x0, xs, us, gaps, lo, hi, boxed: bool, *,
         max_iter: int, tol, reg_init=1e-9, reg_min=1e-9, reg_max=1e9, reg_factor=10.0,
         accept=0.1, progress: bool = False):
    """The DDP loop of :func:`solve` on the objective ``obj`` from checked (xs, us, gaps)
    (gaps None: feasible, the gap terms not traced): (:class:`Solution`, its gaps)."""
    bar = _progress.Bar("ddp", max_iter, ("stop", "grad", "reg", "step")) if progress else None
    s = _state(obj, xs, us, gaps, max_iter, reg_init, bar)
    s = _iterate(problem, obj, x0, lo, hi, boxed, s, max_iter, tol=tol, reg_min=reg_min,
                 reg_max=reg_max, reg_factor=reg_factor, accept=accept, bar=bar)
    return _solution(s, bar)


def _state(obj: Objective, xs, us, gaps, max_iter: int, reg_init, bar=None) -> dict:
    """The DDP loop's state before its first iteration (a dict of arrays: the iterate, its
    cost, the last pass's gains, the counters, μ and the log)."""
    T, nu = us.shape
    dtype = xs.dtype
    cost = obj.cost(xs, us)
    nan = jnp.full(max_iter + 1, jnp.nan, dtype)
    if bar is not None:
        cost = bar.start(cost, cost)
    return dict(x=xs, u=us, gaps=gaps, cost=cost, K=jnp.zeros((T, nu, xs.shape[1]), dtype),
                k=jnp.zeros((T, nu), dtype), it=jnp.zeros((), int),
                converged=jnp.asarray(False), failed=~jnp.isfinite(cost),
                stop=jnp.asarray(jnp.inf, dtype), reg=jnp.asarray(reg_init, dtype),
                log=Log(nan, nan, nan, nan, nan, nan))


def _iterate(problem: Problem, obj: Objective, x0, lo, hi, boxed: bool, s: dict, until, *,
             tol, reg_min, reg_max, reg_factor, accept, bar=None) -> dict:
    """The DDP loop from state ``s`` (:func:`_state`) until it has converged, failed or
    reached iteration ``until`` (≤ max_iter; may be traced): iterating again from the
    returned state continues the same solve exactly."""
    dtype = x0.dtype
    feasible_start = s["gaps"] is None

    def cond(s):
        return (s["it"] < until) & ~s["converged"] & ~s["failed"]

    def body(s):
        lin = _linearise(problem, s["x"], s["u"], obj)
        k, K, d1, d2, Vxx_f, ok, grad = _backward(problem, s["u"], s["gaps"], lin, s["reg"],
                                                   lo, hi, boxed)
        gap = jnp.zeros((), dtype) if feasible_start else jnp.max(jnp.abs(s["gaps"]))
        feasible = gap == 0
        converged = ok & feasible & (jnp.abs(d1) < tol)
        grad_norm = jnp.max(jnp.abs(projected_gradient(grad, s["u"], lo, hi)))

        def line_search(carry):
            i = carry[0]
            a = jnp.asarray(ALPHAS, dtype)[i]
            x_new, u_new, gaps_new, c_new = _forward(problem, x0, s["x"], s["u"], s["gaps"],
                                                     k, K, a, obj, lo, hi)
            decrease = s["cost"] - c_new
            if feasible_start:
                expected = a * (d1 + 0.5 * a * d2)
                good = (decrease >= accept * expected) | (jnp.abs(d1) < 1e-12)
            else:
                dv = jnp.sum(Vxx_f * _dynamics.difference(problem.model, x_new, s["x"]))
                expected = a * ((d1 + dv) + 0.5 * a * (d2 - 2 * dv))
                good = jnp.where(feasible | (expected >= 0),
                                 (decrease >= accept * expected) | (jnp.abs(d1) < 1e-12),
                                 decrease >= ACCEPT_NEGATIVE * expected)
            return i + 1, jnp.isfinite(c_new) & good, x_new, u_new, gaps_new, c_new

        def searching(carry):
            i, good = carry[:2]
            return ~good & (i < len(ALPHAS))

        step = ok & ~converged
        i, good, x_new, u_new, gaps_new, c_new = jax.lax.while_loop(
            lambda c: step & searching(c), line_search,
            (0, jnp.asarray(False), s["x"], s["u"], s["gaps"], s["cost"]))
        alpha = jnp.where(good, jnp.asarray(ALPHAS, dtype)[jnp.maximum(i - 1, 0)], 0.0)
        reg = jnp.where(ok & (alpha > 0.5), jnp.maximum(s["reg"] / reg_factor, reg_min), s["reg"])
        reg = jnp.where(~ok | (~converged & (alpha <= 0.01)),
                        jnp.minimum(s["reg"] * reg_factor, reg_max), reg)
        take = good & step
        row = (s["cost"], jnp.where(ok, d1, jnp.nan), jnp.where(ok, grad_norm, jnp.nan),
               s["reg"], jnp.where(step, alpha, jnp.nan), gap)
        log = Log(*(buf.at[s["it"]].set(v) for buf, v in zip(s["log"], row)))
        it = s["it"] + jnp.where(converged, 0, 1)
        cost = jnp.where(take, c_new, s["cost"])
        if bar is not None:
            it = bar.update(it, it, cost, *row[1:5])
        return dict(x=jnp.where(take, x_new, s["x"]), u=jnp.where(take, u_new, s["u"]),
                    gaps=None if feasible_start else jnp.where(take, gaps_new, s["gaps"]),
                    cost=cost, K=jnp.where(ok, K, s["K"]), k=jnp.where(ok, k, s["k"]),
                    it=it, converged=converged,
                    failed=~converged & (reg >= reg_max), stop=jnp.where(ok, d1, s["stop"]),
                    reg=reg, log=log)

    return jax.lax.while_loop(cond, body, s)


def _solution(s: dict, bar=None):
    """(:class:`Solution`, gaps) of the final state ``s`` of :func:`_iterate`: the log's
    last row gets the final cost and gap."""
    cost = s["cost"]
    if bar is not None:
        cost = bar.close(cost, s["it"], cost, s["converged"], s["failed"])
    gap = (jnp.zeros((), cost.dtype) if s["gaps"] is None
           else jnp.max(jnp.abs(s["gaps"])))
    log = s["log"]._replace(cost=s["log"].cost.at[s["it"]].set(cost),
                            gap=s["log"].gap.at[s["it"]].set(gap))
    return Solution(s["x"], s["u"], s["K"], s["k"], cost, s["it"], s["converged"],
                    s["failed"], s["stop"], s["reg"], log), s["gaps"]
