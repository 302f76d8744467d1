"""Boundary-value problems for curves of stationary acceleration: two-point interpolation by
shooting and C² splines through keyframes.

A curve is represented by its initial state (G₀, V₀, V̇₀, V̈₀) and integrated by the
third-order form of eq. 56 with ``n_steps`` fixed steps of ``solver`` (default RKMK4 with
512 steps: end conditions met to ~1e-11 for unit-size data over unit time; RKMK45 gets there
with 64 steps but compiles about twice as slowly). Unknown initial data are found by
``optimistix.root_find`` (Newton by default); its implicit adjoint differentiates the
solution with respect to the end conditions exactly (implicit function theorem), without
differentiating through the Newton iterations.

Failure is reported, never hidden: every result carries ``result`` (``optimistix.RESULTS``),
``converged`` and the end-condition ``residual``; ``throw=True`` raises instead. Bad data
(T ≤ 0, non-finite or non-increasing spline times) raise a ValueError when concrete, under
jit only in ``lietorch_cartan.groups.debug`` mode.
"""

from __future__ import annotations

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import optimistix as optx
from jaxtyping import Array, Float

from lietorch_cartan.groups import SE3, SO3, LieGroup, checks

from .solvers import RKMK4, LieODETerm, fixed_step_solve, group_bracket
from .stationary import stationary_acceleration_vf

__all__ = [
    "Spline", "StationaryCurve", "hermite_so3xr3", "solve_bvp", "screw_motion", "spline",
]

_TERM = LieODETerm(stationary_acceleration_vf)


def _flow(solver, n_steps: int, G, V, dV, ddV, tau):
    """The state after time ``tau`` (any sign, 0 allowed) from (G, V, V̇, V̈)."""
    return fixed_step_solve(solver, _TERM, (G, V, dV, ddV), jnp.zeros_like(tau), tau, n_steps)


def _hermite_guess(G0: LieGroup, G1: LieGroup, V0, V1, T):
    """(V̇₀, V̈₀) of the cubic Θ(t) in the algebra with exp(Θ(t)) G0 matching G0, V0 at 0 and
    G1, V1 at T (Θ(T) = log(G1 G0⁻¹), Θ'(T) = dexp⁻¹ V1): V̇(0) = Θ''(0),
    V̈(0) = Θ'''(0) + [Θ'(0), Θ''(0)]. Exact for commuting data (e.g. pure translations)."""
    group = type(G0)
    delta = (G1 @ G0.inverse()).log()
    W1 = jnp.einsum("...ij,...j->...i", group.jacobian_left_inverse(delta), V1)
    D = delta - V0 * T
    E = W1 - V0
    b = (E * T - 2.0 * D) / T**3
    a = (3.0 * D - E * T) / T**2
    return 2.0 * a, 6.0 * b + group_bracket(group, V0, 2.0 * a)


def _default_root_finder(dtype):
    tol = 1e-12 if jnp.dtype(dtype) == jnp.float64 else 1e-5
    return optx.Newton(rtol=tol, atol=tol)


class StationaryCurve(eqx.Module):
    """A stationary-acceleration curve on [0, T] given by its initial state.

    ``curve(t)`` returns (G, V, V̇, V̈) at time t (scalar; vmap over t). ``result``,
    ``converged`` and ``residual`` (log(G(T) G₁⁻¹), V(T) − V₁ of the discrete flow) report the
    boundary-value solve."""

    G0: LieGroup
    V0: Float[Array, " n"]
    dV0: Float[Array, " n"]
    ddV0: Float[Array, " n"]
    T: Float[Array, ""]
    result: optx.RESULTS
    residual: Float[Array, " m"]
    num_newton_steps: Array
    solver: diffrax.AbstractSolver = eqx.field(static=True)
    n_steps: int = eqx.field(static=True)

    @property
    def converged(self):
        return self.result == optx.RESULTS.successful

    def __call__(self, t):
        return _flow(self.solver, self.n_steps, self.G0, self.V0, self.dV0, self.ddV0,
                     jnp.asarray(t, self.V0.dtype))


def _shoot(z, args):
    solver, n_steps, G0, G1, V0, V1, T = args
    n = V0.shape[-1]
    G, V, _, _ = _flow(solver, n_steps, G0, V0, z[:n], z[n:], T)
    return jnp.concatenate([(G @ G1.inverse()).log(), V - V1])


def _check_pair(G0, G1, V0, V1, where):
    if not isinstance(G0, LieGroup) or type(G1) is not type(G0):
        raise TypeError(f"{where}: G0 and G1 must be elements of the same LieGroup, got "
                        f"{type(G0).__name__} and {type(G1).__name__}")
    n = type(G0).tangent_dim
    for name, v in (("V0", V0), ("V1", V1)):
        if jnp.shape(v)[-1:] != (n,):
            raise ValueError(f"{where}: {name} must have shape ({n},) for {type(G0).__name__}, "
                             f"got {jnp.shape(v)}")


def solve_bvp(G0: LieGroup, G1: LieGroup, V0, V1, T=1.0, *, solver=None,
                n_steps: int = 512, root_finder=None, max_steps: int = 32,
                throw: bool = False) -> StationaryCurve:
    """The stationary-acceleration curve from (G0, V0) at t = 0 to (G1, V1) at t = T.

    Shooting on (V̇(0), V̈(0)) ∈ ℝ²ⁿ: the residual (log(G(T) G1⁻¹), V(T) − V1) of the flow of
    eq. 56 is driven to zero by ``root_finder`` (default ``optx.Newton`` with tolerance 1e-12 in
    float64, 1e-5 in float32) from the algebra-cubic guess. Gradients with respect to G0, G1,
    V0, V1, T come from the implicit function theorem. One problem per call; vmap for batches.
    """
    _check_pair(G0, G1, V0, V1, "solve_bvp")
    dtype = jnp.result_type(G0.dtype, V0, V1)
    V0 = jnp.asarray(V0, dtype)
    V1 = jnp.asarray(V1, dtype)
    T = jnp.asarray(T, dtype)
    if T.ndim != 0:
        raise ValueError(f"solve_bvp: T must be a scalar, got shape {T.shape}")
    (T,) = checks.check_values((T,), [(lambda xp, T: ~(xp.isfinite(T) & (T > 0)),
                                       "T must be finite and > 0")], "solve_bvp: T")
    solver = RKMK4() if solver is None else solver
    dV0, ddV0 = _hermite_guess(G0, G1, V0, V1, T)
    args = (solver, n_steps, G0, G1, V0, V1, T)
    sol = optx.root_find(_shoot, root_finder or _default_root_finder(dtype),
                         jnp.concatenate([dV0, ddV0]), args=args, max_steps=max_steps,
                         throw=throw)
    n = V0.shape[-1]
    z = sol.value
    return StationaryCurve(G0, V0, z[:n], z[n:], T, sol.result, _shoot(z, args),
                           sol.stats["num_steps"], solver, n_steps)


class Spline(eqx.Module):
    """A C² piecewise stationary-acceleration curve through keyframes.

    ``times`` (K+1,), ``knots``: the keyframes (group batch K+1), ``states``: (K, 3, n) the
    (V, V̇, V̈) of each segment at its left knot. ``spline(t)`` → (G, V, V̇, V̈) (scalar t;
    vmap over t; t outside [t₀, t_K] extrapolates the end segments)."""

    times: Float[Array, " K1"]
    knots: LieGroup
    states: Float[Array, "K 3 n"]
    result: optx.RESULTS
    residual: Float[Array, " m"]
    solver: diffrax.AbstractSolver = eqx.field(static=True)
    n_steps: int = eqx.field(static=True)

    @property
    def converged(self):
        return self.result == optx.RESULTS.successful

    def __call__(self, t):
        t = jnp.asarray(t, self.states.dtype)
        K = self.states.shape[0]
        k = jnp.clip(jnp.searchsorted(self.times, t, side="right") - 1, 0, K - 1)
        s = self.states[k]
        return _flow(self.solver, self.n_steps, self.knots[k], s[0], s[1], s[2], t - self.times[k])


def _spline_residual(Z, args):
    solver, n_steps, knots, times, V_start, V_end = args
    K = Z.shape[0]
    h = times[1:] - times[:-1]
    left = knots[:-1]
    G, V, dV, _ = jax.vmap(lambda g, z, tau: _flow(solver, n_steps, g, z[0], z[1], z[2], tau))(
        left, Z, h)
    pose = (G @ knots[1:].inverse()).log().reshape(-1)
    cont = jnp.concatenate([(V[:-1] - Z[1:, 0]).reshape(-1), (dV[:-1] - Z[1:, 1]).reshape(-1)])
    start = Z[0, 1] if V_start is None else Z[0, 0] - V_start
    end = dV[K - 1] if V_end is None else V[K - 1] - V_end
    return jnp.concatenate([pose, cont, start, end])


def spline(keyframes: LieGroup, times, V_start=None, V_end=None, *, solver=None,
           n_steps: int = 128, root_finder=None, max_steps: int = 32,
           throw: bool = False) -> Spline:
    """C² piecewise curve of stationary acceleration through ``keyframes`` (group batch K+1) at
    increasing ``times`` (K+1,).

    Formulation (global shooting): the unknowns are (V, V̇, V̈) at the left knot of each of the
    K segments (3nK numbers). Each segment is the flow of eq. 56 over its interval; the
    equations are: every segment ends at the next keyframe (nK), V and V̇ are continuous at the
    K − 1 interior knots (2n(K − 1)), and two end conditions (2n): the clamped V(t₀) = V_start,
    V(t_K) = V_end where given, else the natural V̇(t₀) = 0, V̇(t_K) = 0. So G is C²
    (V is C¹); V̈ jumps at the knots, as the third derivative of a cubic spline does — asking
    for V̈ continuity as well would leave one single stationary curve, which cannot pass through
    arbitrary keyframes. For pure translations this is exactly the cubic spline (natural or
    clamped). The square system is solved by Newton from per-segment algebra cubics with
    Catmull–Rom velocities.
    """
    if not isinstance(keyframes, LieGroup) or len(keyframes.batch_shape) != 1:
        raise ValueError("spline: keyframes must be a LieGroup element with one batch axis (K+1,)")
    times = jnp.asarray(times, keyframes.dtype)
    K1 = keyframes.batch_shape[0]
    if times.shape != (K1,) or K1 < 2:
        raise ValueError(f"spline: times must have shape ({K1},) matching the keyframes "
                         f"(at least 2), got {times.shape}")
    (times,) = checks.check_values((times,), [
        (lambda xp, t: ~xp.all(xp.isfinite(t)), "times has a non-finite value (NaN or Inf)"),
        (lambda xp, t: xp.any(t[1:] <= t[:-1]), "times must be strictly increasing"),
    ], "spline: times")
    group = type(keyframes)
    n = group.tangent_dim
    for name, v in (("V_start", V_start), ("V_end", V_end)):
        if v is not None and jnp.shape(v) != (n,):
            raise ValueError(f"spline: {name} must have shape ({n},), got {jnp.shape(v)}")
    dtype = keyframes.dtype
    V_start = None if V_start is None else jnp.asarray(V_start, dtype)
    V_end = None if V_end is None else jnp.asarray(V_end, dtype)
    solver = RKMK4() if solver is None else solver

    # Initial guess: chord velocities Δ_k/h_k (spatial), Catmull–Rom averages at interior knots.
    h = times[1:] - times[:-1]
    chords = (keyframes[1:] @ keyframes[:-1].inverse()).log() / h[:, None]
    Vk = jnp.concatenate([chords[:1], 0.5 * (chords[1:] + chords[:-1]), chords[-1:]])
    if V_start is not None:
        Vk = Vk.at[0].set(V_start)
    if V_end is not None:
        Vk = Vk.at[-1].set(V_end)
    dV, ddV = jax.vmap(_hermite_guess)(keyframes[:-1], keyframes[1:], Vk[:-1], Vk[1:], h)
    Z0 = jnp.stack([Vk[:-1], dV, ddV], axis=1)

    args = (solver, n_steps, keyframes, times, V_start, V_end)
    sol = optx.root_find(_spline_residual, root_finder or _default_root_finder(dtype), Z0,
                         args=args, max_steps=max_steps, throw=throw)
    return Spline(times, keyframes, sol.value, sol.result, _spline_residual(sol.value, args),
                  solver, n_steps)


# ---- baselines for comparison (same end data) -------------------------------------------------


def screw_motion(t, G0: LieGroup, G1: LieGroup, T=1.0):
    """The geodesic (screw motion) G(t) = exp((t/T) Δ) G0, Δ = log(G1 G0⁻¹), and its constant
    spatial velocity Δ/T. It joins the poses but ignores end velocities."""
    delta = (G1 @ G0.inverse()).log()
    s = jnp.asarray(t, delta.dtype) / T
    V = jnp.broadcast_to(delta / T, s.shape + delta.shape)
    return type(G0).exp(s[..., None] * delta) @ G0, V


def _cubic_hermite(t, T, y0, m0, y1, m1):
    """Cubic Hermite value and derivative on [0, T] (slopes m in units per time)."""
    s = (t / T)[..., None]
    s2, s3 = s * s, s * s * s
    h00, h10, h01, h11 = 2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s, -2 * s3 + 3 * s2, s3 - s2
    d00, d10, d01, d11 = 6 * s2 - 6 * s, 3 * s2 - 4 * s + 1, -6 * s2 + 6 * s, 3 * s2 - 2 * s
    y = h00 * y0 + h10 * T * m0 + h01 * y1 + h11 * T * m1
    dy = (d00 * y0 + d01 * y1) / T + d10 * m0 + d11 * m1
    return y, dy


def hermite_so3xr3(t, G0: SE3, G1: SE3, V0, V1, T=1.0):
    """The cubic Hermite curve in SO(3) × ℝ³ through the same data (a common spline baseline):
    R(t) = exp(θ(t)) R0 with θ the cubic Hermite in so(3) (θ(0) = 0, θ'(0) = ω0,
    θ(T) = log(R1 R0ᵀ), θ'(T) = J_l(θ(T))⁻¹ ω1) and p(t) the cubic Hermite of the positions
    (ṗ = v + ω × p). Returns (G(t), spatial V(t)); matches G, V at both ends."""
    t = jnp.asarray(t, G0.dtype)
    R0, R1, p0, p1 = G0.rotation, G1.rotation, G0.translation, G1.translation
    w0, w1 = V0[:3], V1[:3]
    th1 = (R1 @ R0.inverse()).log()
    z = jnp.zeros_like(th1)
    th, dth = _cubic_hermite(t, T, z, w0, th1, SO3.jacobian_left_inverse(th1) @ w1)
    p, dp = _cubic_hermite(t, T, p0, V0[3:] + jnp.cross(w0, p0), p1, V1[3:] + jnp.cross(w1, p1))
    w = jnp.einsum("...ij,...j->...i", SO3.jacobian_left(th), dth)
    G = SE3(SO3.exp(th) @ R0, p)
    return G, jnp.concatenate([w, dp - jnp.cross(w, p)], axis=-1)
