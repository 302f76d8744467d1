"""The stage models' native Gauss–Newton products (`optim._gauss_newton`) against XLA's,
float64 and float32, under jax.vmap, with their derivatives, and where XLA takes over."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from lietorch_cartan.dynamics._fast import native
from lietorch_cartan.optim import _gauss_newton

pytestmark = pytest.mark.skipif(not native.available(), reason="needs a C++ compiler")


def _case(seed, shape, m, n, dtype):
    rng = np.random.default_rng(seed)
    return (jnp.asarray(rng.normal(size=shape + (m, n)), dtype),
            jnp.asarray(rng.normal(size=shape + (m,)), dtype))


@pytest.mark.parametrize("dtype, tol", [(jnp.float64, 1e-14), (jnp.float32, 1e-5)])
@pytest.mark.parametrize("m, n", [(6, 6), (6, 9), (3, 1), (12, 18)])
def test_native_products_are_J_transpose_r_and_J_transpose_J(dtype, tol, m, n):
    J, r = _case(0, (7, 5), m, n, dtype)
    g, H = jax.jit(_gauss_newton._native_products)(J, r)
    Jd, rd = np.asarray(J, np.float64), np.asarray(r, np.float64)
    want_g = np.einsum("...ki,...k->...i", Jd, rd)
    want_H = np.einsum("...ki,...kj->...ij", Jd, Jd)
    assert g.dtype == H.dtype == dtype and g.shape == (7, 5, n) and H.shape == (7, 5, n, n)
    np.testing.assert_allclose(g, want_g, rtol=0, atol=tol * np.abs(want_g).max())
    np.testing.assert_allclose(H, want_H, rtol=0, atol=tol * np.abs(want_H).max())
    vg, vH = jax.vmap(_gauss_newton._native_products)(J[:, 0], r[:, 0])
    np.testing.assert_array_equal(vg, g[:, 0])
    np.testing.assert_array_equal(vH, H[:, 0])


def test_products_dispatch_and_derivatives():
    """`products` is the kernel at ≤ MAX_ROWS rows on the CPU and XLA's above (equal to
    rounding), and the kernel's JVP is the XLA products'."""
    J, r = _case(1, (4,), 6, 6, jnp.float64)
    assert "ffi_call" in str(jax.make_jaxpr(_gauss_newton.products)(J, r))
    big = _case(2, (4,), _gauss_newton.MAX_ROWS + 1, 5, jnp.float64)
    assert "ffi_call" not in str(jax.make_jaxpr(_gauss_newton.products)(*big))
    for args in ((J, r), big):
        for a, b in zip(_gauss_newton.products(*args), _gauss_newton._xla_products(*args)):
            np.testing.assert_allclose(a, b, rtol=1e-13, atol=1e-13)
    dJ, dr = _case(3, (4,), 6, 6, jnp.float64)
    ours = jax.jvp(_gauss_newton.products, (J, r), (dJ, dr))[1]
    ref = jax.jvp(_gauss_newton._xla_products, (J, r), (dJ, dr))[1]
    for a, b in zip(ours, ref):
        np.testing.assert_allclose(a, b, rtol=1e-13, atol=1e-13)
    fd = [(a - b) / 2e-6 for a, b in zip(_gauss_newton.products(J + 1e-6 * dJ, r + 1e-6 * dr),
                                         _gauss_newton.products(J - 1e-6 * dJ, r - 1e-6 * dr))]
    for a, b in zip(ours, fd):
        np.testing.assert_allclose(a, b, rtol=1e-7, atol=1e-7)
