"""Invariants and costs: the covariant derivative checked against the embedded SO(3) ⊂ ℝ³ˣ³
(eq. 39 and the corrected eq. 40), bi-invariance of the forms, first integrals, costs."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from lietorch_cartan.curves import closed_form as cf
from lietorch_cartan.curves import invariants as inv
from lietorch_cartan.curves.solvers import group_bracket
from lietorch_cartan.curves.stationary import (
    integrate_lie_quadratic,
    integrate_stationary_acceleration,
)
from lietorch_cartan.groups import SE2, SE3, SO3, SU2

A0, A1, A2 = (np.array(v) for v in ([0.3, -0.2, 0.5], [0.7, 0.4, -0.6], [-0.5, 0.9, 0.3]))


def _R(t):
    """A generic (non-stationary) rotation curve R(t) = exp(a₀ + a₁t + a₂t²)."""
    return SO3.exp(jnp.asarray(A0) + t * A1 + t * t * A2).as_matrix()


def _proj(R, M):
    """Tangential projection onto T_R SO(3) for the Frobenius metric: ½(M − R Mᵀ R)."""
    return 0.5 * (M - R @ M.T @ R)


def test_covariant_derivatives_on_embedded_so3():
    """The Levi-Civita connection of the bi-invariant (Frobenius) metric on SO(3) ⊂ ℝ³ˣ³ is
    the projected derivative. With V = Ṙ Rᵀ: ∇_Ṙ Ṙ ↔ V̇ (eq. 39) and ∇∇Ṙ ↔ V̈ − ½[V, V̇]
    (not eq. 40's V̈ + ½[V, V̇], which holds for the body velocity Ω = RᵀṘ)."""
    dR = jax.jacfwd(_R)
    acc = lambda t: _proj(_R(t), jax.jacfwd(dR)(t))  # noqa: E731   ∇_t Ṙ
    jerk = lambda t: _proj(_R(t), jax.jacfwd(acc)(t))  # noqa: E731   ∇_t ∇_t Ṙ
    V = lambda t: SO3.vee(dR(t) @ _R(t).T)  # noqa: E731
    W = lambda t: SO3.vee(_R(t).T @ dR(t))  # noqa: E731
    jet = lambda f, t: (f(t), jax.jacfwd(f)(t), jax.jacfwd(jax.jacfwd(f))(t))  # noqa: E731

    @jax.jit
    def quantities(t):
        return _R(t), acc(t), jerk(t), jet(V, t), jet(W, t)

    for t in (0.0, 0.4, 1.1):
        R, a, j, (v, dv, ddv), (w, dw, ddw) = quantities(t)
        np.testing.assert_allclose(SO3.vee(a @ R.T), inv.acceleration(v, dv), atol=1e-12)
        spatial_jerk = SO3.vee(j @ R.T)
        np.testing.assert_allclose(spatial_jerk, inv.jerk(SO3, v, dv, ddv), atol=1e-12)
        printed = ddv + 0.5 * group_bracket(SO3, v, dv)  # eq. 40 as printed
        assert np.abs(spatial_jerk - printed).max() > 1e-2
        np.testing.assert_allclose(SO3.vee(R.T @ j), ddw + 0.5 * jnp.cross(w, dw), atol=1e-12)


GROUPS = [SE3, SO3, SU2, SE2]


@pytest.mark.parametrize("group", GROUPS, ids=lambda g: g.__name__)
def test_forms_are_bi_invariant(group):
    """Ad(G)ᵀ Q Ad(G) = Q (eq. 22) and ⟨[x, y], z⟩ = ⟨x, [y, z]⟩ (eq. 49)."""
    G = group.sample_uniform(jax.random.PRNGKey(0), (5,))
    x, y, z = jax.random.normal(jax.random.PRNGKey(1), (3, 5, group.tangent_dim))
    for alpha, beta in [(1.0, 0.0), (0.0, 1.0), (0.8, -1.7)]:
        Q = inv.bi_invariant_form(group, alpha, beta)
        Ad = G.adjoint()
        np.testing.assert_allclose(jnp.swapaxes(Ad, -1, -2) @ Q @ Ad,
                                   jnp.broadcast_to(Q, Ad.shape), atol=1e-13)
        lhs = inv.inner(group, group_bracket(group, x, y), z, alpha, beta)
        rhs = inv.inner(group, x, group_bracket(group, y, z), alpha, beta)
        np.testing.assert_allclose(lhs, rhs, atol=1e-13)


def test_lie_quadratic_form_reproduces_the_curve():
    """Eq. 57 with C = V̈₀ + [V̇₀, V₀] gives the same curve as eq. 56, and C is constant."""
    G0 = SE3.exp(jnp.array([0.2, -0.1, 0.4, 0.3, 0.5, -0.2]))
    V0, dV0, ddV0 = jax.random.normal(jax.random.PRNGKey(2), (3, 6))
    C = inv.lie_quadratic_constant(SE3, V0, dV0, ddV0)
    ts = jnp.linspace(0.0, 2.0, 9)
    a = integrate_stationary_acceleration(G0, V0, dV0, ddV0, ts, dt=1e-3)
    b = integrate_lie_quadratic(G0, V0, dV0, C, ts, dt=1e-3)
    assert float(np.abs((a.G @ b.G.inverse()).log()).max()) < 1e-11
    np.testing.assert_allclose(b.ddV, a.ddV, atol=1e-10)
    np.testing.assert_allclose(inv.lie_quadratic_constant(SE3, a.V, a.dV, a.ddV),
                               jnp.broadcast_to(C, a.V.shape), atol=1e-10)


def test_null_lie_quadratic_has_conjugate_constant_acceleration():
    """C = 0: V̇ = G Y G⁻¹ with Y constant and ⟨V̇, V̇⟩ constant (Selig §5, after eq. 61)."""
    G0 = SE3.exp(jnp.array([0.1, 0.6, -0.3, 0.0, 0.4, 0.8]))
    V0, dV0 = jax.random.normal(jax.random.PRNGKey(5), (2, 6))
    r = integrate_lie_quadratic(G0, V0, dV0, jnp.zeros(6), jnp.linspace(0.0, 2.0, 9), dt=1e-3)
    Y = inv.first_integral(r.G, r.dV)
    np.testing.assert_allclose(Y, jnp.broadcast_to(Y[0], Y.shape), atol=1e-10)
    for alpha, beta in [(1.0, 0.0), (0.0, 1.0)]:
        q = inv.inner(SE3, r.dV, r.dV, alpha, beta)
        np.testing.assert_allclose(q, jnp.full_like(q, q[0]), atol=1e-10)


def test_costs_of_the_cubic_screw():
    """Eq. 62: V̇ = θ̈X, θ̈ = t + 2c₂, jerk = X, so J = ½⟨X,X⟩∫(t + 2c₂)²dt and
    ½∫⟨jerk, jerk⟩ = ½⟨X,X⟩T; Simpson is exact for these polynomials."""
    X = jnp.array([0.3, -0.4, 0.5, 0.2, 0.7, -0.1])
    c2, T = -0.2, 2.0
    ts = jnp.linspace(0.0, T, 11)
    f = lambda t: cf.cubic_screw(t, X, (0.1, 0.5, c2))[1]  # noqa: E731
    V, dV, ddV = jax.jit(jax.vmap(lambda t: (f(t), jax.jacfwd(f)(t),
                                             jax.jacfwd(jax.jacfwd(f))(t))))(ts)
    for alpha, beta in [(1.0, 0.0), (0.0, 1.0), (1.0, 2.0)]:
        xx = float(inv.inner(SE3, X, X, alpha, beta))
        exact = 0.5 * xx * ((T + 2 * c2) ** 3 - (2 * c2) ** 3) / 3
        np.testing.assert_allclose(inv.acceleration_cost(SE3, dV, ts, alpha, beta), exact,
                                   rtol=1e-13)
        np.testing.assert_allclose(inv.jerk_cost(SE3, V, dV, ddV, ts, alpha, beta),
                                   0.5 * xx * T, rtol=1e-13)
    with pytest.raises(ValueError, match="odd"):
        inv.simpson(jnp.ones(4), jnp.linspace(0, 1, 4))
