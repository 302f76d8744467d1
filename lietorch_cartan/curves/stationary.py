"""Curves of stationary acceleration (Selig §4–5) integrated on the group.

With the spatial velocity V = Ġ G⁻¹ (Selig eq. 17; Ġ = V G) the Euler–Lagrange equation of
J = ½∫⟨∇_V V, ∇_V V⟩dt for a bi-invariant metric is (eq. 56)

    V⃛ + [V̈, V] = 0,                                            (third-order form)

with the first integrals (eq. 57, 59)

    V̈ + [V̇, V] = C        (Lie quadratic; null when C = 0),    (second-order form)
    V̈ = G X G⁻¹ = Ad(G) X  (X constant),                         (second-order form)

the last two both in the state (G, V, V̇). (Derivation checked: differentiating eq. 59 with
Ġ = V G gives V⃛ = [V, V̈], i.e. eq. 56 — the sign of eq. 56 is right for spatial V.)

The state is the tuple (G, V, V̇[, V̈]); G is any ``LieGroup`` element (SE3, SO3, SU2, SE2), the
velocities are (..., n) arrays in its tangent basis. Every function takes one curve; batch with
``jax.vmap``.
"""

from __future__ import annotations

import diffrax
import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float

from lietorch_cartan.groups import LieGroup, checks
from lietorch_cartan.groups.base import as_real

from .solvers import RKMK4, LieODETerm, group_bracket

__all__ = [
    "StationaryAccelerationResult",
    "adjoint_apply",
    "first_integral_vf",
    "integrate_first_integral",
    "integrate_lie_quadratic",
    "integrate_stationary_acceleration",
    "lie_quadratic_vf",
    "stationary_acceleration_vf",
]


def stationary_acceleration_vf(t, y, args):
    """(G, V, V̇, V̈) ↦ (V, V̇, V̈, [V, V̈]): eq. 56 as a first-order system, Ġ = V G."""
    del t, args
    G, V, dV, ddV = y
    return (V, dV, ddV, group_bracket(type(G), V, ddV))


def lie_quadratic_vf(t, y, C):
    """(G, V, V̇) ↦ (V, V̇, C + [V, V̇]): the Lie quadratic V̈ + [V̇, V] = C (eq. 57)."""
    del t
    G, V, dV = y
    return (V, dV, C + group_bracket(type(G), V, dV))


def adjoint_apply(G: LieGroup, x):
    """Ad(G) x = G x G⁻¹ (..., n): ``G.adjoint_action(x)`` (SE3 without forming the 6×6
    matrix)."""
    return G.adjoint_action(x)


def first_integral_vf(t, y, X):
    """(G, V, V̇) ↦ (V, V̇, Ad(G) X): the first integral V̈ = G X G⁻¹ (eq. 59)."""
    del t
    G, V, dV = y
    return (V, dV, adjoint_apply(G, X))


class StationaryAccelerationResult(eqx.Module):
    """Samples of a stationary-acceleration curve at ``ts``.

    ``G``: group element with leading axis len(ts); ``V``, ``dV``, ``ddV``: (len(ts), n);
    ``result``: ``diffrax.RESULTS`` and ``converged`` its success flag (the toolkit's one
    convention for anything that iterates, as ``solve_bvp`` and ``ik.solve_ik``);
    ``num_steps``: steps taken.
    """

    ts: Float[Array, " T"]
    G: LieGroup
    V: Float[Array, "T n"]
    dV: Float[Array, "T n"]
    ddV: Float[Array, "T n"]
    result: diffrax.RESULTS
    num_steps: Array

    @property
    def converged(self):
        return self.result == diffrax.RESULTS.successful


def _check(G0, vectors: dict, where: str):
    """The vectors as (..., n) float arrays of G0's tangent (ints promoted to G0's dtype;
    float16 and complex refused; finite in debug mode)."""
    if not isinstance(G0, LieGroup):
        raise TypeError(f"{where}: G0 must be a LieGroup element, got {type(G0).__name__}")
    n = type(G0).tangent_dim
    out = []
    for name, v in vectors.items():
        v = jnp.asarray(v)
        if v.shape[-1:] != (n,):
            raise ValueError(
                f"{where}: {name} must have trailing size {n} (tangent of {type(G0).__name__}), "
                f"got shape {v.shape}")
        if not jnp.issubdtype(v.dtype, jnp.inexact):
            v = v.astype(G0.dtype)
        out.append(as_real(v, (n,), f"{where}: {name}"))
    shapes = {"G0": tuple(G0.batch_shape)} | {k: v.shape[:-1] for k, v in zip(vectors, out)}
    if len(set(shapes.values())) > 1:
        raise ValueError(f"{where}: the initial state must have one batch shape, got "
                         + ", ".join(f"{k} {s}" for k, s in shapes.items())
                         + " (broadcast them, or jax.vmap over the curves)")
    return out


def _check_times(ts, dt, where: str):
    """ts: a non-empty 1-D array, finite and non-decreasing; dt (if given): finite and > 0.
    Static problems raise at trace time, values when concrete (or under ``groups.debug``)."""
    ts = jnp.asarray(ts)
    if ts.ndim != 1 or ts.shape[0] < 1:
        raise ValueError(
            f"{where}: ts must be a non-empty 1-D array of increasing times, got shape {ts.shape}")
    (ts,) = checks.check_values((ts,), [
        (lambda xp, t: ~xp.all(xp.isfinite(t)), "ts has a non-finite value (NaN or Inf)"),
        (lambda xp, t: xp.any(t[1:] < t[:-1]), "ts must be non-decreasing"),
    ], where)
    if dt is not None:
        (dt,) = checks.check_values((jnp.asarray(dt, ts.dtype),), [
            (lambda xp, h: ~(xp.isfinite(h) & (h > 0)), "dt must be finite and > 0"),
        ], f"{where}: dt")
    return ts, dt


def _solve(vf, y0, args, ts, solver, dt, stepsize_controller, max_steps, throw, where):
    ts, dt = _check_times(ts, dt, where)
    t0, t1 = ts[0], ts[-1]
    if dt is None:
        dt = (t1 - t0) / 256
    if stepsize_controller is None:
        if isinstance(solver, diffrax.AbstractAdaptiveSolver):
            stepsize_controller = diffrax.PIDController(rtol=1e-10, atol=1e-12)
        else:
            stepsize_controller = diffrax.ConstantStepSize()
    sol = diffrax.diffeqsolve(
        LieODETerm(vf), solver, t0, t1, dt, y0, args=args,
        saveat=diffrax.SaveAt(ts=ts), stepsize_controller=stepsize_controller,
        max_steps=max_steps, throw=throw)
    return sol


def integrate_stationary_acceleration(G0: LieGroup, V0, dV0, ddV0, ts, solver=None, dt=None, *,
                                      form: str = "first_integral", stepsize_controller=None,
                                      max_steps: int = 65536,
                                      throw: bool = False) -> StationaryAccelerationResult:
    """The curve of stationary acceleration (Selig eq. 56, Ġ = V G) from (G0, V0, V̇0, V̈0) at
    ts[0], sampled at ``ts``.

    ``form="first_integral"`` (default) integrates the equivalent (G, V, V̇) system
    V̈ = Ad(G) X with X = Ad(G0⁻¹) V̈0 (eq. 59): since G stays on the group, X and every
    ⟨V̈, V̈⟩_Q are conserved to rounding. ``form="third_order"`` integrates eq. 56 literally on
    (G, V, V̇, V̈). ``solver``: any solver of :mod:`lietorch_cartan.curves.solvers` (default
    RKMK4); ``dt``: the (initial) step, default (ts[-1] − ts[0])/256; adaptive solvers get a
    PIDController (rtol 1e-10, atol 1e-12) unless ``stepsize_controller`` is given. Samples
    come from the solver's dense output on the group; ``throw=False`` reports failures in
    ``result``.
    """
    where = "integrate_stationary_acceleration"
    V0, dV0, ddV0 = _check(G0, dict(V0=V0, dV0=dV0, ddV0=ddV0), where)
    ts, dt = _check_times(ts, dt, where)
    solver = RKMK4() if solver is None else solver
    if form == "first_integral":
        X = adjoint_apply(G0.inverse(), ddV0)
        return integrate_first_integral(G0, V0, dV0, X, ts, solver, dt,
                                        stepsize_controller=stepsize_controller,
                                        max_steps=max_steps, throw=throw)
    if form != "third_order":
        raise ValueError(f"integrate_stationary_acceleration: form must be 'first_integral' or "
                         f"'third_order', got {form!r}")
    sol = _solve(stationary_acceleration_vf, (G0, V0, dV0, ddV0), None, ts, solver, dt,
                 stepsize_controller, max_steps, throw, where)
    G, V, dV, ddV = sol.ys
    return StationaryAccelerationResult(sol.ts, G, V, dV, ddV, sol.result, sol.stats["num_steps"])


def integrate_lie_quadratic(G0: LieGroup, V0, dV0, C, ts, solver=None, dt=None, *,
                            stepsize_controller=None, max_steps: int = 65536,
                            throw: bool = False) -> StationaryAccelerationResult:
    """Integrate the Lie quadratic V̈ + [V̇, V] = C, Ġ = V G (eq. 57; C = 0: null). ``ddV`` is
    C + [V, V̇] at the samples. Arguments as :func:`integrate_stationary_acceleration`."""
    V0, dV0, C = _check(G0, dict(V0=V0, dV0=dV0, C=C), "integrate_lie_quadratic")
    sol = _solve(lie_quadratic_vf, (G0, V0, dV0), C, ts, RKMK4() if solver is None else solver,
                 dt, stepsize_controller, max_steps, throw, "integrate_lie_quadratic")
    G, V, dV = sol.ys
    ddV = C + group_bracket(type(G0), V, dV)
    return StationaryAccelerationResult(sol.ts, G, V, dV, ddV, sol.result, sol.stats["num_steps"])


def integrate_first_integral(G0: LieGroup, V0, dV0, X, ts, solver=None, dt=None, *,
                             stepsize_controller=None, max_steps: int = 65536,
                             throw: bool = False) -> StationaryAccelerationResult:
    """Integrate V̈ = G X G⁻¹, Ġ = V G (eq. 59). ``ddV`` is Ad(G) X at the samples. Arguments as
    :func:`integrate_stationary_acceleration`; V̈(0) = Ad(G0) X."""
    V0, dV0, X = _check(G0, dict(V0=V0, dV0=dV0, X=X), "integrate_first_integral")
    sol = _solve(first_integral_vf, (G0, V0, dV0), X, ts, RKMK4() if solver is None else solver,
                 dt, stepsize_controller, max_steps, throw, "integrate_first_integral")
    G, V, dV = sol.ys
    ddV = adjoint_apply(G, X)
    return StationaryAccelerationResult(sol.ts, G, V, dV, ddV, sol.result, sol.stats["num_steps"])

