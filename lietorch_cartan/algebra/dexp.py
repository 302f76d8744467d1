"""dexp, dexp⁻¹ and BCH: Hausdorff/Bernoulli series of any order and closed forms.

For G = exp(ξ(t)): Ġ G⁻¹ = dexp(ξ) ξ̇ with dexp(ξ) = Σ_{i≥0} ad(ξ)ⁱ/(i+1)! (Selig eqs. 15–16,
with the erratum that eq. 14's e^{θ(t)S} reads e^{S(t)}), and
dexp(ξ)⁻¹ = Σ_{k≥0} B_k ad(ξ)ᵏ/k! (Bernoulli numbers, B₁ = −1/2). The closed forms are the
groups' left Jacobians (``G.jacobian_left``, ``G.jacobian_left_inverse``). ``algebra``: a name
("so3", "su2", "se3", "se2") or a group class, as in ``brackets``.
"""

from __future__ import annotations

import math

import jax.numpy as jnp

from lietorch_cartan._internal.series import bernoulli
from .brackets import bracket, group_of


def _power_series(ad, coeffs):
    ad = jnp.asarray(ad)
    if ad.ndim < 2 or ad.shape[-1] != ad.shape[-2]:
        raise ValueError(f"ad: expected (..., n, n), got shape {ad.shape}")
    eye = jnp.broadcast_to(jnp.eye(ad.shape[-1], dtype=ad.dtype), ad.shape)
    acc = coeffs[-1] * eye
    for c in coeffs[-2::-1]:  # Horner in the matrix ad
        acc = c * eye + ad @ acc
    return acc


def _check_order(order):
    if not isinstance(order, int) or order < 0:
        raise ValueError(f"order must be a non-negative int, got {order!r}")


def dexp_series(ad, order: int):
    """Σ_{i=0}^{order} adⁱ/(i+1)! for any algebra given its ad matrix (..., n, n)."""
    _check_order(order)
    return _power_series(ad, [1.0 / math.factorial(i + 1) for i in range(order + 1)])


def dexp_inv_series(ad, order: int):
    """Σ_{k=0}^{order} B_k adᵏ/k! (B₁ = −1/2) (..., n, n); converges for |θ| < 2π."""
    _check_order(order)
    return _power_series(ad, [float(bernoulli(k)) / math.factorial(k) for k in range(order + 1)])


def dexp(xi, algebra, order: int | None = None):
    """dexp(ξ) (..., n, n): the closed form (order=None) or the series to ``order``."""
    G = group_of(algebra)
    if order is None:
        return G.jacobian_left(xi)
    return dexp_series(G.ad(xi), order)


def dexp_inv(xi, algebra, order: int | None = None):
    """dexp(ξ)⁻¹ (..., n, n): the closed form (order=None) or the Bernoulli series."""
    G = group_of(algebra)
    if order is None:
        return G.jacobian_left_inverse(xi)
    return dexp_inv_series(G.ad(xi), order)


def bch(x, y, algebra, order: int = 4):
    """log(exp(x) exp(y)) by the Baker–Campbell–Hausdorff series up to degree ``order`` ≤ 4.

    x + y + ½[x,y] + (1/12)([x,[x,y]] + [y,[y,x]]) − (1/24)[y,[x,[x,y]]].
    """
    if order not in (1, 2, 3, 4):
        raise ValueError(f"bch: order must be 1, 2, 3 or 4, got {order!r}")
    group_of(algebra)
    b = lambda u, v: bracket(u, v, algebra)  # noqa: E731
    z = x + y
    if order >= 2:
        xy = b(x, y)
        z = z + 0.5 * xy
    if order >= 3:
        z = z + (b(x, xy) - b(y, xy)) / 12.0
    if order >= 4:
        z = z - b(y, b(x, xy)) / 24.0
    return z
