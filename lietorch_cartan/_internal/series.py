"""Taylor-safe scalar coefficient functions of the rotation angle (private).

Every coefficient the groups need (sin θ/θ, (1−cos θ)/θ², (θ−sin θ)/θ³, …) is evaluated with
the double-``where`` pattern: below a switch point on θ² a truncated Taylor series (exact
rational coefficients, Horner in θ²) is used, above it the closed form, and the closed form is
only ever evaluated at a safe argument so that values *and* gradients stay finite at θ = 0.

The number of Taylor terms depends on the dtype: the series is cut where the next term is below
half an ulp of the leading coefficient at the switch point, so float32 pays for fewer terms than
float64 while both are accurate to rounding. The switch point θ² < 1 bounds the cancellation
of the closed forms above it to a factor ≤ ~200 (the worst, "C3", at θ = 1).

sin and cos themselves are never called: ``cos_sinc_half`` evaluates cos(θ/2) and
sin(θ/2)/θ by their series on a reduced argument, and every other coefficient is a rational
function of those two and θ² (``closed_forms``).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from fractions import Fraction

import jax.numpy as jnp
import numpy as np

#: θ² below which the Taylor branch is used (both dtypes; see the module docstring).
SWITCH = 1.0


@functools.cache
def bernoulli(n: int) -> Fraction:
    """Bernoulli number B_n with the convention B_1 = −1/2 (exact)."""
    if n == 0:
        return Fraction(1)
    return -sum(math.comb(n + 1, k) * bernoulli(k) for k in range(n)) / (n + 1)


def _fact(n: int) -> int:
    return math.factorial(n)


# Power-series coefficients c_k of f(θ) = Σ c_k θ^{2k}, as exact fractions.
_SERIES: dict[str, Callable[[int], Fraction]] = {
    # sin θ / θ
    "sinc": lambda k: Fraction((-1) ** k, _fact(2 * k + 1)),
    # (1 − cos θ) / θ²
    "A": lambda k: Fraction((-1) ** k, _fact(2 * k + 2)),
    # (θ − sin θ) / θ³
    "B": lambda k: Fraction((-1) ** k, _fact(2 * k + 3)),
    # (θ²/2 + cos θ − 1) / θ⁴ = (θ² + 2cos θ − 2) / (2θ⁴)
    "C2": lambda k: Fraction((-1) ** k, _fact(2 * k + 4)),
    # (2θ − 3 sin θ + θ cos θ) / (2θ⁵)
    "C3": lambda k: Fraction((-1) ** k * (k + 1), _fact(2 * k + 5)),
    # (1 − (θ/2) cot(θ/2)) / θ²  (radius 2π)
    "D": lambda k: (-1) ** k * bernoulli(2 * k + 2) / _fact(2 * k + 2),
    # cos θ
    "cos": lambda k: Fraction((-1) ** k, _fact(2 * k)),
    # atan(√x)/√x as a series in x (radius 1; used on x ≤ tan²(π/8))
    "atan": lambda k: Fraction((-1) ** k, 2 * k + 1),
}


@functools.cache
def _coefficients(name: str, dtype_name: str, bound: float) -> tuple[float, ...]:
    """Coefficients c_0..c_N of ``name``, N the first with |c_{N+1}| bound^{N+1} < eps/2·|c_0|."""
    eps = float(np.finfo(np.dtype(dtype_name)).eps)
    gen = _SERIES[name]
    c0 = abs(float(gen(0)))
    out = []
    for k in range(64):
        out.append(float(gen(k)))
        if abs(float(gen(k + 1))) * bound ** (k + 1) < 0.5 * eps * c0:
            break
    return tuple(out)


def series(name: str, x, bound: float = SWITCH):
    """Horner evaluation of the truncated series ``name`` at x (θ², r², or z² for "atan");
    ``bound`` is the largest x it will be evaluated at (it sets the number of terms)."""
    dtype = jnp.result_type(x)
    coeffs = _coefficients(name, np.dtype(dtype).name, bound)
    acc = jnp.full_like(x, coeffs[-1])
    for c in coeffs[-2::-1]:
        acc = acc * x + c
    return acc


class Angle:
    """θ² and the mask/safe argument of the double-where pattern, computed once.

    ``small``: θ² < SWITCH; ``t2s``: θ² on the Taylor branch (0 elsewhere); ``theta2``: θ² on
    the closed-form branch (1 elsewhere), so no closed form is ever evaluated near θ = 0.
    """

    def __init__(self, t2, switch: float = SWITCH):
        self.small = t2 < switch
        self.t2s = jnp.where(self.small, t2, 0.0)
        self.theta2 = jnp.where(self.small, 1.0, t2)

    def pick(self, name: str, closed):
        """Taylor series ``name`` on the small branch, ``closed`` (already safe) elsewhere."""
        return jnp.where(self.small, series(name, self.t2s), closed)


# π/2 split for Cody–Waite reduction: k·c₀ is exact for |k| < 2¹⁵ (float32) / 2²⁰ (float64).
_PIO2 = {
    64: (1.57079632673412561417e00, 6.07710050650619224932e-11, 0.0),
    32: (1.5703125, 4.837512969970703125e-4, 7.54978995489188216e-8),
}
#: r² bound of the reduced argument |r| ≤ π/4 (+ rounding slack) for the sin/cos series
SINCOS_BOUND = (math.pi / 4 + 1e-3) ** 2


def _reduce_pio2(x):
    """x = k·π/2 + r, |r| ≤ π/4; accurate for |x| ≲ 1e4 (float32) / 1e6 (float64)."""
    c = _PIO2[64 if jnp.finfo(x.dtype).bits == 64 else 32]
    k = jnp.round(x * (2.0 / math.pi))
    return k, ((x - k * c[0]) - k * c[1]) - k * c[2]


def cos_sinc_half(t2):
    """(cos(θ/2), sin(θ/2)/θ) from θ², vectorised and branch-free of Taylor switches.

    XLA's CPU sin/cos are scalar library calls (~30 ns each); this evaluates the series of
    cos r and sin r / r on the reduced argument |r| ≤ π/4 (truncated for the dtype) instead.
    For θ ≤ π/2 the argument is r² = θ²/4 itself (no square root, no division), so the values
    and gradients are exact down to θ = 0; above, θ = √θ² is safe and k·π/2 is reduced.
    """
    q0 = t2 <= (0.5 * math.pi) ** 2
    theta = jnp.sqrt(jnp.where(q0, 1.0, t2))
    k, r = _reduce_pio2(0.5 * theta)
    r2 = jnp.where(q0, 0.25 * t2, r * r)
    S = series("sinc", r2, SINCOS_BOUND)
    C = series("cos", r2, SINCOS_BOUND)
    s = r * S
    n = k - 4.0 * jnp.floor(0.25 * k)  # quadrant 0..3
    sin_h = jnp.where(n == 0, s, jnp.where(n == 1, C, jnp.where(n == 2, -s, -C)))
    cos_h = jnp.where(n == 0, C, jnp.where(n == 1, -s, jnp.where(n == 2, -C, s)))
    return jnp.where(q0, C, cos_h), jnp.where(q0, 0.5 * S, sin_h / theta)


_TAN8 = math.tan(math.pi / 8)
ATAN_BOUND = _TAN8**2 * (1 + 1e-6)


def atan_over(z2):
    """atan(z)/z for z² ≤ tan²(π/8) (series in z²)."""
    return series("atan", z2, ATAN_BOUND)


def half_angle(t2):
    """(Angle, w, k) with w = cos(θ/2), k = sin(θ/2)/θ (exact and smooth everywhere)."""
    w, k = cos_sinc_half(t2)
    return Angle(t2), w, k


def closed_forms(ang: Angle, w, k):
    """The Rodrigues-type coefficients from w = cos(θ/2), k = sin(θ/2)/θ and θ², using
    sin θ/θ = 2kw, (1 − cos θ)/θ² = 2k², so that no closed form needs θ itself."""
    t2 = ang.theta2
    sinc = 2.0 * k * w
    A = 2.0 * k * k
    return {
        "sinc": lambda: sinc,
        "A": lambda: A,
        "B": lambda: ang.pick("B", (1.0 - sinc) / t2),
        "C2": lambda: ang.pick("C2", (0.5 - A) / t2),
        "C3": lambda: ang.pick("C3", (3.0 - 3.0 * sinc - A * t2) / (2.0 * t2 * t2)),
        "D": lambda: ang.pick("D", (1.0 - 0.5 * w / k) / t2),
    }


def rodrigues_coefficients(t2, names=("A", "B")):
    """Taylor-safe sin θ/θ ("sinc"), (1−cos θ)/θ² ("A"), (θ−sin θ)/θ³ ("B"),
    (θ²/2 + cos θ − 1)/θ⁴ ("C2"), (2θ − 3 sin θ + θ cos θ)/(2θ⁵) ("C3") and
    (1 − (θ/2)cot(θ/2))/θ² ("D", singular at θ = 2π) of θ²."""
    ang, w, k = half_angle(t2)
    forms = closed_forms(ang, w, k)
    return tuple(forms[n]() for n in names)
