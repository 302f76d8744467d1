"""Boundary-value interpolation and C² splines of stationary acceleration."""

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.interpolate
from _curves_reference import stationary_curve

from lietorch_cartan.curves.interpolation import solve_bvp, spline
from lietorch_cartan.groups import SE3, SO3

XI0 = jnp.array([0.1, 0.2, -0.3, 0.5, 0.0, 0.2])
XI1 = jnp.array([0.8, -0.4, 0.6, 1.0, 1.2, -0.5])
V0 = jnp.array([0.2, 0.0, 0.5, 0.3, -0.2, 0.1])
V1 = jnp.array([-0.3, 0.4, 0.1, 0.0, 0.5, 0.2])

_interp = jax.jit(solve_bvp)
_at = jax.jit(lambda curve, t: curve(t))  # one compiled evaluation per curve type


def test_interpolate_hits_both_ends():
    """The curve's initial state, integrated independently (scipy DOP853 in 4×4 matrices),
    reaches (G1, V1) at T."""
    G0, G1 = SE3.exp(XI0), SE3.exp(XI1)
    c = _interp(G0, G1, V0, V1, 1.3)
    assert bool(c.converged)
    assert float(np.abs(c.residual).max()) < 1e-12
    X = np.asarray(G0.inverse().adjoint() @ c.ddV0)
    G, V, _ = stationary_curve(np.asarray(G0.as_matrix()), c.V0, c.dV0, X, [0.0, 1.3])
    err_G = float(np.abs((SE3.from_matrix(jnp.asarray(G[-1])) @ G1.inverse()).log()).max())
    err_V = float(np.abs(V[-1] - V1).max())
    print("solve_bvp end errors (independent re-integration):", err_G, err_V,
          "Newton steps", int(c.num_newton_steps))
    assert err_G <= 1e-10 and err_V <= 1e-10
    # evaluating the curve object at T agrees too
    G, V, _, _ = _at(c, 1.3)
    assert float(np.abs((G @ G1.inverse()).log()).max()) < 1e-12


def test_interpolate_pure_translations_is_the_cubic_hermite():
    """Translations commute: the stationary curve is the Euclidean cubic Hermite."""
    p0, p1 = jnp.array([0.1, -0.3, 0.2]), jnp.array([1.0, 0.4, -0.6])
    v0, v1 = jnp.array([0.5, 0.0, -0.2]), jnp.array([-0.1, 0.3, 0.4])
    z = jnp.zeros(3)
    G0 = SE3(SO3.identity(), p0)
    G1 = SE3(SO3.identity(), p1)
    T = 1.3
    c = _interp(G0, G1, jnp.concatenate([z, v0]), jnp.concatenate([z, v1]), T)
    spline_ = scipy.interpolate.CubicHermiteSpline([0, T], np.stack([p0, p1]), np.stack([v0, v1]))
    for t in (0.25, 0.7, 1.1):
        G, V, _, _ = _at(c, t)
        np.testing.assert_allclose(G.translation, spline_(t), atol=1e-12)
        np.testing.assert_allclose(V[3:], spline_(t, 1), atol=1e-12)
        np.testing.assert_allclose(G.rotation.wxyz, [1, 0, 0, 0], atol=1e-14)


@pytest.mark.slow
def test_interpolate_gradients_match_finite_differences():
    """Implicit differentiation: d(V̇₀, V̈₀)/d(G1, V1, T) equals central differences."""
    G0 = SE3.exp(XI0)
    w = jax.random.normal(jax.random.PRNGKey(7), (12,))

    def loss(delta, v1, T, solve=solve_bvp):
        G1 = SE3.exp(delta) @ SE3.exp(XI1)
        c = solve(G0, G1, V0, v1, T)
        return jnp.dot(w, jnp.concatenate([c.dV0, c.ddV0]))

    args = (jnp.zeros(6), V1, jnp.array(1.3))
    grads = jax.jit(jax.grad(loss, argnums=(0, 1, 2)))(*args)
    f = functools.partial(loss, solve=_interp)  # the compiled solve of the tests above
    h = 1e-5
    for k, g in enumerate(grads):
        g = np.atleast_1d(np.asarray(g))
        base = np.atleast_1d(np.asarray(args[k]))
        for j in range(0, base.size, 2 if base.size > 1 else 1):
            e = np.zeros_like(base)
            e[j] = h
            shift = lambda s: [a if m != k else jnp.asarray((base + s * e).reshape(  # noqa: E731
                np.shape(args[k]))) for m, a in enumerate(args)]
            fd = (f(*shift(1.0)) - f(*shift(-1.0))) / (2 * h)
            np.testing.assert_allclose(g[j], fd, rtol=1e-6, atol=1e-6)


def test_failure_is_reported_and_raises_on_request():
    R0, R1 = SO3.exp(jnp.array([0.1, 0.2, 0.3])), SO3.exp(jnp.array([2.0, -1.0, 1.5]))
    w0, w1 = jnp.array([0.5, -0.3, 0.2]), jnp.array([-0.4, 0.8, 0.1])
    c = jax.jit(functools.partial(solve_bvp, max_steps=1))(R0, R1, w0, w1, 1.0)
    assert not bool(c.converged)
    assert float(np.abs(c.residual).max()) > 1e-6
    with pytest.raises(Exception, match="steps"):
        jax.jit(functools.partial(solve_bvp, max_steps=1, throw=True))(R0, R1, w0, w1, 1.0)
    with pytest.raises(ValueError, match="V1"):
        solve_bvp(R0, R1, w0, w1[:2], 1.0)
    with pytest.raises(TypeError, match="same LieGroup"):
        solve_bvp(R0, SE3.identity(), w0, w1, 1.0)


def test_interpolate_vmaps():
    keys = jax.random.split(jax.random.PRNGKey(11), 3)
    R0 = SO3.sample_uniform(keys[0], (3,))
    R1 = SO3.exp(0.8 * jax.random.normal(keys[1], (3, 3))) @ R0
    W = 0.5 * jax.random.normal(keys[2], (2, 3, 3))
    batch = jax.jit(jax.vmap(lambda a, b, c, d: solve_bvp(a, b, c, d, 1.0)))(R0, R1, W[0], W[1])
    assert bool(jnp.all(batch.converged))
    single = jax.jit(solve_bvp)
    for i in range(3):
        one = single(R0[i], R1[i], W[0, i], W[1, i], 1.0)
        np.testing.assert_allclose(batch.dV0[i], one.dV0, atol=1e-10)
        np.testing.assert_allclose(batch.ddV0[i], one.ddV0, atol=1e-10)


TIMES = jnp.array([0.0, 0.8, 1.5, 2.5])
_spline = jax.jit(spline)


def _keyframes():
    xis = jnp.array([[0.0, 0.0, 0.0, 0.0, 0.0, 0.0], [0.5, -0.2, 0.3, 1.0, 0.4, -0.3],
                     [0.9, 0.3, -0.2, 1.6, -0.2, 0.5], [0.6, 0.8, 0.1, 2.4, 0.3, 0.2]])
    return SE3.exp(xis)


def _translations():
    p = jnp.array([[0.0, 0.0, 0.0], [1.0, 0.5, -0.2], [1.4, -0.3, 0.6], [2.2, 0.1, 0.3]])
    return SE3(SO3.identity((4,)), p), p


@pytest.mark.slow
@pytest.mark.parametrize("clamped", [False, True], ids=["natural", "clamped"])
def test_spline_through_keyframes_is_c2(clamped):
    K = _keyframes()
    Vs, Ve = (jnp.array([0.1, 0.0, 0.2, 0.5, 0.0, 0.1]),
              jnp.array([0.0, 0.3, 0.0, 0.4, 0.2, 0.0])) if clamped else (None, None)
    s = _spline(K, TIMES, Vs, Ve)
    assert bool(s.converged) and float(np.abs(s.residual).max()) < 1e-11
    eps = 1e-9
    for k in range(4):
        G, V, dV, _ = _at(s, TIMES[k])
        assert float(np.abs((G @ K[k].inverse()).log()).max()) < 1e-11
        if 0 < k < 3:  # left and right limits at the interior knots: V and V̇ continuous
            _, VL, dVL, _ = _at(s, TIMES[k] - eps)
            _, VR, dVR, _ = _at(s, TIMES[k] + eps)
            np.testing.assert_allclose(VL, VR, atol=1e-7)
            np.testing.assert_allclose(dVL, dVR, atol=1e-7)
    _, V0_, dV0_, _ = _at(s, TIMES[0])
    _, Vn, dVn, _ = _at(s, TIMES[-1])
    if clamped:
        np.testing.assert_allclose(V0_, Vs, atol=1e-11)
        np.testing.assert_allclose(Vn, Ve, atol=1e-11)
    else:
        np.testing.assert_allclose(dV0_, 0.0, atol=1e-11)
        np.testing.assert_allclose(dVn, 0.0, atol=1e-10)
    # pure translations: the spline is scipy's cubic spline with the same end conditions
    Kt, p = _translations()
    z = jnp.zeros(3)
    if clamped:
        st = _spline(Kt, TIMES, jnp.concatenate([z, Vs[3:]]), jnp.concatenate([z, Ve[3:]]))
        ref = scipy.interpolate.CubicSpline(TIMES, p, bc_type=((1, Vs[3:]), (1, Ve[3:])))
    else:
        st = _spline(Kt, TIMES, None, None)
        ref = scipy.interpolate.CubicSpline(TIMES, p, bc_type="natural")
    for t in (0.3, 1.0, 1.9, 2.4):
        G, V, _, _ = _at(st, t)
        np.testing.assert_allclose(G.translation, ref(t), atol=1e-12)
        np.testing.assert_allclose(V[3:], ref(t, 1), atol=1e-12)
