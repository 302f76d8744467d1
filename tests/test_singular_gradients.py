"""Gradients on the singular set: θ = 0, 1e-8, π − 1e-7, π and 2π, for exp, log and the four
Jacobians of every group, float32 and float64, and the curve integrator at zero initial twist.

References (float64): central finite differences of the function itself (h = 1e-6, error
~1e-10), and for log the analytic d log(g exp(δ))/dδ = J_r(log g)⁻¹ (log is not smooth across
its cut at θ = π, so a central difference there straddles two branches); the values of the
Jacobians at these points against their power series. The float32 gradients are compared with
the float64 reference at the same (float32-rounded) point.

Excluded as genuinely singular (the function is not differentiable there, not a defect):
J_l⁻¹ and J_r⁻¹ at θ = 2π (J_l(2π n) has rank 1 on so(3)), and log of the double covers
SU2/DualQuaternion at θ = 2π (r = −1, the axis is undefined): there only finiteness is asserted.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from lietorch_cartan import SE2, SE3, SO3, SU2, DualQuaternion
from lietorch_cartan.algebra import dexp_inv_series, dexp_series

GROUPS = [SO3, SU2, SE3, SE2, DualQuaternion]
PI = math.pi
THETAS = np.array([0.0, 1e-8, PI - 1e-7, PI, 2 * PI])
H = 1e-6
#: |AD − reference| ≤ TOL (1 + |reference|): float64 is limited by the finite difference
#: (≤ 2e-10 measured), float32 by its rounding (eps 1.2e-7) amplified by the cancellation of
#: the closed forms (≤ ~200 at θ = 1, see groups._series): 200 eps ≈ 3e-5 (≤ 4e-7 measured)
TOL = {jnp.float64: 1e-8, jnp.float32: 3e-5}


def compile_fast(f, *args):
    """jit without LLVM optimisation (same numbers, much faster to compile on a small CPU)."""
    return jax.jit(f).lower(*args).compile(
        compiler_options={"xla_backend_optimization_level": 0})(*args)


def singular_points(G):
    """(N, n) tangents: each θ of THETAS along two axes, with zero and non-zero translation,
    and a flag (N,) marking θ = 2π."""
    n, k = G.tangent_dim, 1 if G is SE2 else 3
    axes = np.array([[0.0, 0.0, 1.0], [2.0, -1.0, 2.0]]) / np.array([[1.0], [3.0]])
    axes = np.array([[1.0], [-1.0]]) if k == 1 else axes
    rows, at_2pi = [], []
    for theta in THETAS:
        for a in axes:
            for v in ([0.0] * (n - k), [0.3, -0.7, 0.2][: n - k]):
                rows.append(np.concatenate([theta * a, v]))
                at_2pi.append(theta == 2 * PI)
    return np.array(rows), np.array(at_2pi)


def flat(tree):
    return jnp.concatenate([jnp.ravel(x) for x in jax.tree_util.tree_leaves(tree)])


def tangent_functions(G):
    """ξ ↦ (exp parameters, J_l, J_r, J_l⁻¹, J_r⁻¹), flattened."""
    def f(x):
        return (flat(G.exp(x)), jnp.ravel(G.jacobian_left(x)), jnp.ravel(G.jacobian_right(x)),
                jnp.ravel(G.jacobian_left_inverse(x)), jnp.ravel(G.jacobian_right_inverse(x)))
    return f


NAMES = ["exp", "jacobian_left", "jacobian_right", "jacobian_left_inverse",
         "jacobian_right_inverse"]


def central_differences(f, x):
    """(N, m, n) Jacobians of f (n,) → tuple of (m,) by central differences, vmapped."""
    n = x.shape[-1]
    steps = H * np.eye(n)

    def one(x):
        plus = jax.vmap(lambda e: f(x + e))(steps)
        minus = jax.vmap(lambda e: f(x - e))(steps)
        return tuple(((p - m) / (2 * H)).T for p, m in zip(plus, minus))

    return compile_fast(jax.vmap(one), x)


@pytest.mark.parametrize("G", GROUPS, ids=lambda G: G.__name__)
def test_tangent_side_gradients(G):
    """exp and the Jacobians: jacfwd at the singular points against central differences
    (float64), no NaN/Inf, both dtypes; the Jacobians' values against their power series."""
    x64, at_2pi = singular_points(G)
    f = tangent_functions(G)
    x32 = jnp.asarray(x64, jnp.float32)
    # one reference for both: at the points and at their float32 roundings
    both = central_differences(f, jnp.concatenate([jnp.asarray(x64), x32.astype(jnp.float64)]))
    refs = {jnp.float64: [r[: len(x64)] for r in both], jnp.float32: [r[len(x64):] for r in both]}
    failures = []
    for dtype, x in ((jnp.float64, jnp.asarray(x64)), (jnp.float32, x32)):
        ad = compile_fast(jax.vmap(jax.jacfwd(f)), x)
        for name, a, b in zip(NAMES, ad, refs[dtype]):
            a, b = np.asarray(a), np.asarray(b)
            assert a.dtype == dtype
            keep = ~at_2pi if name.endswith("inverse") else np.ones_like(at_2pi)
            if not np.all(np.isfinite(a[keep])):
                failures.append(f"{dtype.__name__} {name}: non-finite gradient")
            err = np.abs(a - b)[keep] / (1 + np.abs(b[keep]))
            if not err.max() <= TOL[dtype]:  # NaN in the reference fails too
                i = np.unravel_index(np.argmax(err), err.shape)[0]
                failures.append(f"{dtype.__name__} {name}: error {err.max():.2e} at "
                                f"ξ = {x64[keep][i]}")
    assert not failures, failures
    # values: J_l = Σ adᵏ/(k+1)!, J_l⁻¹ = Σ B_k adᵏ/k! (converges for θ < 2π; 80 terms ≤ 1e-20)
    ad = np.asarray(G.ad(x64))
    np.testing.assert_allclose(G.jacobian_left(x64), dexp_series(ad, 40), atol=1e-12)
    inside = ~at_2pi
    np.testing.assert_allclose(G.jacobian_left_inverse(x64[inside]),
                               dexp_inv_series(ad[inside], 80), atol=1e-10)


@pytest.mark.parametrize("G", GROUPS, ids=lambda G: G.__name__)
def test_log_gradients(G):
    """d log(g exp(δ))/dδ at δ = 0 equals J_r(log g)⁻¹ for g = exp(ξ) at the singular points
    (float64 reference on the same element); the quaternion groups' log is blind to |q|
    (d/ds log((1 + s) q) = 0). No NaN/Inf anywhere, including the excluded cut locus."""
    x64, at_2pi = singular_points(G)
    cut = at_2pi if G in (SU2, DualQuaternion) else np.zeros_like(at_2pi)
    n = G.tangent_dim

    def dlog(g):
        return jax.jacfwd(lambda d: (g @ G.exp(d)).log())(jnp.zeros(n, g.dtype))

    def reference(leaves):
        g = jax.tree_util.tree_unflatten(jax.tree_util.tree_structure(G.identity()), leaves)
        return G.jacobian_right_inverse(g.log())

    elements = {dtype: G.exp(jnp.asarray(x64, dtype)) for dtype in (jnp.float64, jnp.float32)}
    # one float64 reference for both dtypes' elements
    leaves = [jnp.concatenate([a, b.astype(jnp.float64)]) for a, b in zip(
        *(jax.tree_util.tree_leaves(g) for g in elements.values()))]
    want = np.asarray(compile_fast(jax.vmap(reference), leaves))
    for k, (dtype, g) in enumerate(elements.items()):
        got = np.asarray(compile_fast(jax.vmap(dlog), g))
        assert np.all(np.isfinite(got)), (dtype, got)
        w = want[k * len(x64):(k + 1) * len(x64)][~cut]
        err = np.abs(got[~cut] - w) / (1 + np.abs(w))
        assert err.max() <= TOL[dtype], (dtype.__name__, err.max(), x64[~cut][np.argmax(
            err.reshape(len(err), -1).max(-1))])
        if G in (SO3, SU2):
            radial = jax.vmap(lambda q: jax.jvp(lambda q: G(q).log(), (q,), (q,))[1])(g.wxyz)
            np.testing.assert_allclose(radial, 0.0, atol=TOL[dtype])


@pytest.mark.slow
def test_curve_gradients_at_zero_twist():
    """integrate_stationary_acceleration on SE3 from the identity: jacrev of the end state
    (log G, V, V̇) w.r.t. (V0, V̇0, V̈0) at V0 = 0 (all zero, and V0 = 0 with V̇0, V̈0 ≠ 0),
    float32 and float64, against central differences in float64."""
    from lietorch_cartan.curves import integrate_stationary_acceleration

    def end_state(z):
        r = integrate_stationary_acceleration(SE3.identity(dtype=z.dtype), z[:6], z[6:12],
                                              z[12:], jnp.asarray([0.0, 0.5], z.dtype), dt=0.125)
        return jnp.concatenate([r.G[-1].log(), r.V[-1], r.dV[-1]])

    z64 = np.zeros((2, 18))
    z64[1, 6:] = np.random.default_rng(4).normal(size=12)
    steps = H * np.eye(18)
    fd = np.asarray(compile_fast(jax.vmap(lambda z: jax.vmap(
        lambda e: (end_state(z + e) - end_state(z - e)) / (2 * H))(steps).T), jnp.asarray(z64)))
    for dtype in (jnp.float64, jnp.float32):
        got = np.asarray(compile_fast(jax.vmap(jax.jacrev(end_state)), jnp.asarray(z64, dtype)))
        assert np.all(np.isfinite(got)), dtype
        err = np.abs(got - fd) / (1 + np.abs(fd))
        assert err.max() <= TOL[dtype], (dtype.__name__, err.max())
