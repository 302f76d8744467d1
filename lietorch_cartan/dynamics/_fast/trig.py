"""sin and cos together, from multiplies and adds that every backend vectorises.

XLA:CPU lowers ``jnp.sin``/``jnp.cos`` of float64 to scalar libm calls (about 18 ns each on
the project machine, more than the whole rest of a Panda RNEA). Here: Cody–Waite reduction
by π/2 (n = nearest integer to 2x/π, three-part constant, exact products for
|x| < 2^20 π), the minimax polynomials of Cephes (``sin.c``/``sinf.c``, valid on
[−π/4, π/4]) and a quadrant select. Error about 1 ulp (tests: max |err| ≤ 4.5e-16 in
float64 on [−1e4, 1e4]); beyond |x| = 2^20 π the reduction loses bits, which joint angles
never reach. ``codegen`` emits the same algorithm, with these constants, as C++.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

# Cephes sin.c (double), in Horner order, for |r| <= pi/4
_SIN64 = (1.58962301576546568060e-10, -2.50507477628578072866e-8, 2.75573136213857245213e-6,
          -1.98412698295895385996e-4, 8.33333333332211858878e-3, -1.66666666666666307295e-1)
_COS64 = (-1.13585365213876817300e-11, 2.08757008419747316778e-9, -2.75573141792967388112e-7,
          2.48015872888517045348e-5, -1.38888888888730564116e-3, 4.16666666666665929218e-2)
_PIO2_64 = (1.57079625129699707031e0, 7.54978941586159635336e-8, 5.39030285815811905290e-15)
# Cephes sinf.c (single)
_SIN32 = (-1.9515295891e-4, 8.3321608736e-3, -1.6666654611e-1)
_COS32 = (2.443315711809948e-5, -1.388731625493765e-3, 4.166664568298827e-2)
_PIO2_32 = (1.5703125, 4.837512969970703125e-4, 7.54978995489188216e-8)


def constants(dtype):
    """(sin coefficients, cos coefficients, pi/2 in three parts) for a float dtype."""
    if jnp.dtype(dtype) == jnp.float64:
        return _SIN64, _COS64, _PIO2_64
    return _SIN32, _COS32, _PIO2_32


def _horner(coeffs, z):
    acc = coeffs[0]
    for c in coeffs[1:]:
        acc = acc * z + c
    return acc


@jax.custom_jvp
def sincos(x):
    """(sin x, cos x) for a float array x (float32 or float64 constants by dtype)."""
    sc, cc, pio2 = constants(x.dtype)
    n = jnp.floor(x * (2.0 / np.pi) + 0.5)  # nearest (Pallas' Triton lowering has no round)
    r = ((x - n * pio2[0]) - n * pio2[1]) - n * pio2[2]
    z = r * r
    s = r + r * z * _horner(sc, z)
    c = (1.0 - 0.5 * z) + z * z * _horner(cc, z)
    j = n - 4.0 * jnp.floor(n * 0.25)  # quadrant 0..3, exact
    odd = (j == 1.0) | (j == 3.0)
    sin = jnp.where(odd, c, s)
    cos = jnp.where(odd, s, c)
    sin = jnp.where(j >= 2.0, -sin, sin)
    cos = jnp.where((j == 1.0) | (j == 2.0), -cos, cos)
    return sin, cos


@sincos.defjvp
def _sincos_jvp(primals, tangents):
    (x,), (t,) = primals, tangents
    s, c = sincos(x)
    return (s, c), (c * t, -s * t)
