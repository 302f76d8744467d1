"""Lie algebras: brackets vs matrix commutators, structure constants, Killing forms, Q_p,
dexp/dexp⁻¹ series vs closed forms and vs the definition, BCH vs log(exp·exp)."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.linalg as sla

from lietorch_cartan import SE3, algebra

ALGEBRAS = ["so3", "su2", "se3", "se2"]
rng = np.random.default_rng(1)


def rand(name, n=16, scale=1.0):
    return jnp.asarray(scale * rng.normal(size=(n, algebra.group_of(name).tangent_dim)))


@pytest.mark.parametrize("name", ALGEBRAS)
def test_bracket_is_commutator(name):
    G = algebra.group_of(name)
    x, y = rand(name), rand(name)
    H = lambda v: np.asarray(G.hat(v))  # noqa: E731
    want = np.asarray(G.vee(H(x) @ H(y) - H(y) @ H(x)))
    np.testing.assert_allclose(algebra.bracket(x, y, name), want, atol=1e-13)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", G.ad(x), y), want, atol=1e-13)


@pytest.mark.parametrize("name", ALGEBRAS)
def test_bracket_axioms(name):
    x, y, z = rand(name), rand(name), rand(name)
    b = lambda u, v: algebra.bracket(u, v, name)  # noqa: E731
    np.testing.assert_allclose(b(x, y), -b(y, x), atol=1e-14)
    jacobi = b(x, b(y, z)) + b(y, b(z, x)) + b(z, b(x, y))
    np.testing.assert_allclose(jacobi, 0, atol=1e-12)


def test_se3_bracket_formula():
    x, y = rand("se3"), rand("se3")
    w1, v1, w2, v2 = (np.asarray(a) for a in (x[:, :3], x[:, 3:], y[:, :3], y[:, 3:]))
    want = np.concatenate([np.cross(w1, w2), np.cross(w1, v2) - np.cross(w2, v1)], -1)
    np.testing.assert_allclose(algebra.bracket_se3(x, y), want, atol=1e-14)
    np.testing.assert_allclose(algebra.bracket_so3(x[:, :3], y[:, :3]), np.cross(w1, w2))


@pytest.mark.parametrize("name", ALGEBRAS)
def test_structure_constants_reproduce_ad(name):
    """ad(e_i)_{kl} = C_ilk; and C is antisymmetric in (i, j)."""
    G = algebra.group_of(name)
    C = algebra.structure_constants(name)
    n = G.tangent_dim
    for i in range(n):
        np.testing.assert_allclose(G.ad(jnp.eye(n)[i]), C[i].T, atol=1e-14)
    np.testing.assert_allclose(C, -np.swapaxes(C, 0, 1), atol=1e-15)


def test_killing_forms():
    """K(σ̄ᵢ, σ̄ⱼ) = −2δᵢⱼ for su(2) and so(3); se(3): [[−4I, 0], [0, 0]]; also tr(ad ad)."""
    np.testing.assert_allclose(algebra.killing_form("su2"), -2 * np.eye(3), atol=1e-14)
    np.testing.assert_allclose(algebra.killing_form("so3"), -2 * np.eye(3), atol=1e-14)
    np.testing.assert_allclose(algebra.killing_form("se3"), np.diag([-4.0] * 3 + [0.0] * 3),
                               atol=1e-14)
    # K(x, y) = tr(ad x ad y) for random x, y (independent of the structure-constant route)
    for name in ALGEBRAS:
        G = algebra.group_of(name)
        x, y = rand(name, 4), rand(name, 4)
        K = algebra.killing_form(name)
        tr = np.trace(np.asarray(G.ad(x)) @ np.asarray(G.ad(y)), axis1=-2, axis2=-1)
        np.testing.assert_allclose(np.einsum("ni,ij,nj->n", x, K, y), tr, atol=1e-12)


def test_su2_metric_positive_definite():
    """Colón: ⟨Ξ₁, Ξ₂⟩ = −½ K is the Euclidean dot product; −½K(X,Y) = −2 tr(XY) for 2×2."""
    K = algebra.killing_form("su2")
    np.testing.assert_allclose(-0.5 * K, np.eye(3), atol=1e-14)
    x, y = rand("su2", 4), rand("su2", 4)
    X, Y = np.asarray(algebra.group_of("su2").hat(x)), np.asarray(algebra.group_of("su2").hat(y))
    np.testing.assert_allclose(-2 * np.trace(X @ Y, axis1=-2, axis2=-1).real,
                               np.sum(np.asarray(x * y), -1), atol=1e-13)


@pytest.mark.parametrize("ab", [(1.0, 0.0), (0.0, 1.0), (1.0, 1.0), (-0.7, 2.5)])
def test_bi_invariant_metric(ab):
    """Selig eqs. 19, 22: Ad(G)ᵀ Q_p Ad(G) = Q_p, and ad-invariance ⟨[x,y],z⟩ = ⟨x,[y,z]⟩."""
    alpha, beta = ab
    Qp = np.asarray(algebra.bi_invariant_metric(alpha, beta))
    np.testing.assert_array_equal(Qp[:3, :3], -2 * alpha * np.eye(3))
    np.testing.assert_array_equal(Qp[:3, 3:], beta * np.eye(3))
    np.testing.assert_array_equal(Qp[3:, 3:], 0)
    G = SE3.sample_uniform(jax.random.PRNGKey(0), (50,))
    G = SE3(G.rotation, 4 * G.translation)
    Ad = np.asarray(G.adjoint())
    np.testing.assert_allclose(np.swapaxes(Ad, -1, -2) @ Qp @ Ad, np.broadcast_to(Qp, Ad.shape),
                               atol=1e-13)
    x, y, z = rand("se3"), rand("se3"), rand("se3")
    b = algebra.bracket_se3
    np.testing.assert_allclose(algebra.inner(SE3, b(x, y), z, alpha, beta),
                               algebra.inner(SE3, x, b(y, z), alpha, beta), atol=1e-12)
    # a non-invariant form fails the same test (the test can fail)
    Bad = Qp + np.diag([0, 0, 0, 1.0, 0, 0])
    assert np.abs(np.swapaxes(Ad, -1, -2) @ Bad @ Ad - Bad).max() > 1e-3


def test_bi_invariant_metric_traced():
    f = jax.jit(lambda a, b: algebra.bi_invariant_metric(a, b).sum())
    assert float(f(1.0, 2.0)) == pytest.approx(-6.0 + 12.0)
    assert jax.grad(lambda a: algebra.bi_invariant_metric(a, 0.0).sum())(1.0) == -6.0


@pytest.mark.parametrize("name", ALGEBRAS)
def test_dexp_series_converge_to_closed_form(name):
    xi = rand(name, 12, scale=0.8)
    closed, closed_inv = algebra.dexp(xi, name), algebra.dexp_inv(xi, name)
    errs = [float(jnp.abs(algebra.dexp(xi, name, k) - closed).max()) for k in (2, 6, 12, 30)]
    errs_inv = [float(jnp.abs(algebra.dexp_inv(xi, name, k) - closed_inv).max())
                for k in (2, 6, 12, 30)]
    assert errs == sorted(errs, reverse=True) and errs[-1] < 1e-13, errs
    assert errs_inv == sorted(errs_inv, reverse=True) and errs_inv[-1] < 1e-11, errs_inv


def test_dexp_is_the_spatial_velocity():
    """Selig eq. 16/17: for G(t) = exp(ξ(t)), Ġ G⁻¹ = hat(dexp(ξ) ξ̇) (finite differences of
    scipy.linalg.expm, independent of the closed form)."""
    for name in ("so3", "se3", "se2"):
        G = algebra.group_of(name)
        xi, xid = np.asarray(rand(name, 1, 1.2))[0], np.asarray(rand(name, 1))[0]
        h = 1e-6
        E = lambda s: sla.expm(np.asarray(G.hat(xi + s * xid)))  # noqa: E731
        Gd = (E(h) - E(-h)) / (2 * h)
        V = np.asarray(G.vee(Gd @ np.linalg.inv(E(0.0))))
        np.testing.assert_allclose(algebra.dexp(xi, name) @ xid, V, atol=1e-8)
        np.testing.assert_allclose(algebra.dexp_inv(xi, name) @ V, xid, atol=1e-8)


def test_series_on_any_ad_matrix():
    """The series only need an ad matrix: a random gl(n) matrix gives expm-based identities
    dexp(A) = Σ Aⁱ/(i+1)! = A⁻¹(e^A − I) and dexp⁻¹ = its inverse."""
    A = rng.normal(size=(5, 5)) * 0.4
    want = np.linalg.solve(A, sla.expm(A) - np.eye(5))
    np.testing.assert_allclose(algebra.dexp_series(A, 30), want, atol=1e-13)
    np.testing.assert_allclose(algebra.dexp_inv_series(A, 40), np.linalg.inv(want), atol=1e-12)
    with pytest.raises(ValueError, match="order"):
        algebra.dexp_series(A, -1)
    with pytest.raises(ValueError, match="ad"):
        algebra.dexp_series(np.zeros((3, 4)), 3)


@pytest.mark.parametrize("name", ["so3", "se3", "se2"])
def test_bch(name):
    """log(exp(x) exp(y)) − bch(x, y, order) = O(ε^{order+1})."""
    G = algebra.group_of(name)
    x0, y0 = rand(name, 1)[0], rand(name, 1)[0]
    for order in (1, 2, 3, 4):
        errs = []
        for eps in (1e-1, 5e-2):
            x, y = eps * x0, eps * y0
            z = (G.exp(x) @ G.exp(y)).log()
            errs.append(float(jnp.linalg.norm(z - algebra.bch(x, y, name, order))))
        rate = math.log(errs[0] / errs[1]) / math.log(2)
        assert rate > order + 0.7, (order, errs, rate)


def test_bad_algebra_name():
    with pytest.raises(ValueError, match="unknown algebra"):
        algebra.bracket(jnp.zeros(3), jnp.zeros(3), "so4")
    with pytest.raises(ValueError, match="trailing shape"):
        algebra.bracket_se3(jnp.zeros(3), jnp.zeros(6))
    with pytest.raises(TypeError, match="real"):
        algebra.bracket_so3(jnp.zeros(3, jnp.complex64), jnp.zeros(3))


def test_algebra_jit_vmap():
    x, y = rand("se3", 8), rand("se3", 8)
    f = lambda a, b: (algebra.bracket(a, b, "se3"), algebra.dexp(a, "se3", 6),  # noqa: E731
                      algebra.dexp_inv(a, "se3"), algebra.bch(a, b, "se3"))
    for out in (jax.jit(f)(x, y), jax.vmap(f)(x, y)):
        for a, b in zip(out, f(x, y)):
            np.testing.assert_allclose(a, b, atol=1e-13)


def test_group_classes_name_algebras():
    """Every algebra function takes a group class as ``curves`` does (DualQuaternion: se(3))."""
    from lietorch_cartan import SE2, SO3, SU2, DualQuaternion

    pairs = [(SO3, "so3"), (SU2, "su2"), (SE3, "se3"), (SE2, "se2"), (DualQuaternion, "se3")]
    for G, name in pairs:
        assert algebra.algebra_name(G) == name
        assert algebra.group_of(G) is algebra.group_of(name)
        x, y = rand(name, 4), rand(name, 4)
        np.testing.assert_array_equal(algebra.bracket(x, y, G), algebra.bracket(x, y, name))
        np.testing.assert_array_equal(algebra.bch(x, y, G), algebra.bch(x, y, name))
        np.testing.assert_array_equal(algebra.dexp(x, G), algebra.dexp(x, name))
        np.testing.assert_array_equal(algebra.dexp_inv(x, G, order=6),
                                      algebra.dexp_inv(x, name, order=6))
        np.testing.assert_array_equal(algebra.structure_constants(G),
                                      algebra.structure_constants(name))
        np.testing.assert_array_equal(algebra.killing_form(G), algebra.killing_form(name))
        np.testing.assert_array_equal(algebra.basis_matrices(G), algebra.basis_matrices(name))
    with pytest.raises(ValueError, match="no algebra registered"):
        algebra.group_of(type("Other", (SE3,), {}))
