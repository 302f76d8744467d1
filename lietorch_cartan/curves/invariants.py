"""Invariants and costs of curves in a Lie group with a bi-invariant form (Selig §2–5).

Conventions: V = Ġ G⁻¹ (spatial). The Levi-Civita connection of any bi-invariant metric is
∇_X Y = ½[X, Y] on *left*-invariant fields; a spatial V identifies the tangent Ġ = V G with a
*right*-invariant field, whose vector-field bracket is −[·,·]. Along the curve, for a field W
given by its spatial coordinates, therefore ∇_V W = Ẇ − ½[V, W]. Hence

- acceleration ∇_V V = V̇ (eq. 39, unchanged: [V, V] = 0);
- jerk ∇_V∇_V V = V̈ − ½[V, V̇]. **Erratum:** Selig's eq. 40 prints V̈ + ½[V, V̇], which is the
  formula for the *body* velocity G⁻¹Ġ. Found by a numerical check
  (tests/test_curves_invariants.py):
  on SO(3) ⊂ ℝ³ˣ³ with the Frobenius (bi-invariant) metric the covariant derivative along
  R(t) is the tangential projection of d/dt, and P(d/dt P(R̈)) R⁻¹ equals V̈ − ½[V, V̇].

Bi-invariant forms: SE(3): the pencil Q_p (eq. 19, ``algebra.bi_invariant_metric``); SO(3),
SU(2): −2α I (the rotational block of Q_p, ∝ the Killing form); SE(2): diag(−2α, 0, 0) (se(2)
has no non-degenerate invariant form).
"""

from __future__ import annotations

import jax.numpy as jnp

from lietorch_cartan.algebra import bi_invariant_form, inner  # noqa: F401 (re-exported)
from lietorch_cartan.groups import LieGroup

from .solvers import group_bracket

__all__ = [
    "acceleration",
    "acceleration_cost",
    "bi_invariant_form",
    "first_integral",
    "inner",
    "jerk",
    "jerk_cost",
    "lie_quadratic_constant",
    "simpson",
]


def lie_quadratic_constant(group: type[LieGroup], V, dV, ddV):
    """C = V̈ + [V̇, V] (eq. 57); constant along a stationary curve, 0 for null Lie quadratics."""
    return ddV + group_bracket(group, dV, V)


def first_integral(G: LieGroup, ddV):
    """X = G⁻¹ V̈ G = Ad(G⁻¹) V̈ (eq. 59); constant exactly on stationary curves."""
    return jnp.einsum("...ij,...j->...i", G.inverse().adjoint(), ddV)


def acceleration(V, dV):
    """∇_V V = V̇ (eq. 39); ``V`` is accepted to make the signature explicit."""
    del V
    return dV


def jerk(group: type[LieGroup], V, dV, ddV):
    """∇_V∇_V V = V̈ − ½[V, V̇] for spatial V (eq. 40 with its sign corrected, module doc)."""
    return ddV - 0.5 * group_bracket(group, V, dV)


def simpson(values, ts):
    """Composite Simpson rule of samples (T, ...) on the uniform grid ``ts`` (T odd)."""
    T = values.shape[0]
    if T < 3 or T % 2 == 0:
        raise ValueError(f"simpson: need an odd number ≥ 3 of samples, got {T}")
    h = (ts[-1] - ts[0]) / (T - 1)
    w = jnp.ones(T, values.dtype).at[1:-1:2].set(4.0).at[2:-1:2].set(2.0)
    return h / 3.0 * jnp.tensordot(w, values, axes=1)


def acceleration_cost(group: type[LieGroup], dV, ts, alpha=1.0, beta=1.0, Q=None):
    """J = ½∫⟨∇_V V, ∇_V V⟩dt = ½∫⟨V̇, V̇⟩dt (eq. 41) by Simpson's rule on samples (T, n).

    ``Q`` overrides the form (e.g. ``jnp.eye(n)`` for the plain Euclidean norm of V̇)."""
    Q = bi_invariant_form(group, alpha, beta, dV.dtype) if Q is None else Q
    return 0.5 * simpson(jnp.einsum("ti,ij,tj->t", dV, Q, dV), ts)


def jerk_cost(group: type[LieGroup], V, dV, ddV, ts, alpha=1.0, beta=1.0, Q=None):
    """½∫⟨∇_V∇_V V, ∇_V∇_V V⟩dt by Simpson's rule (same conventions as acceleration_cost)."""
    j = jerk(group, V, dV, ddV)
    Q = bi_invariant_form(group, alpha, beta, j.dtype) if Q is None else Q
    return 0.5 * simpson(jnp.einsum("ti,ij,tj->t", j, Q, j), ts)
