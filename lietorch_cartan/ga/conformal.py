"""Conformal geometric algebra of 3D space, G(4,1), for the incidence geometry of the IK.

Generators e₁, e₂, e₃, e₊ (e₊² = 1), e₋ (e₋² = −1); null vectors n₀ = ½(e₋ − e₊) (origin)
and n∞ = e₋ + e₊ (infinity), n₀·n∞ = −1. A multivector is a ``Conformal`` pytree holding the
coefficients of only the blades it can have (its static ``idx``), so products stay sparse.

Products with scalar-only results return plain arrays. Objects in inner-product (IPNS)
form, X·A = 0 ⟺ the point X lies on A:

- point X = x + ½x² n∞ + n₀ (X·Y = −½|x − y|²);
- sphere S = C − ½ρ² n∞ (C the centre point); plane π = n + d n∞ (unit normal n, x·n = d);
- circles S₁∧S₂ or S∧π, lines π₁∧π₂, point pairs S₁∧S₂∧π: meets are outer products of
  IPNS forms (``meet``).

A point pair is split into its two points with P = T I⁻¹ (the 2-blade A∧B): for null A, B,
(P ± √(P²)) (n∞⌋P) ∝ A or B (``point_pair_points``); P² < 0 means no real intersection.
"""

from __future__ import annotations

import itertools

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float

from lietorch_cartan.groups.base import as_real

from ._cayley import CliffordTables, bilinear, build_tables, embed, register

#: All 32 blades, by grade then ascending generators (0, 1, 2: e₁ e₂ e₃; 3: e₊; 4: e₋).
BLADES = tuple(c for r in range(6) for c in itertools.combinations(range(5), r))
TABLES: CliffordTables = register("cga", build_tables((1, 1, 1, 1, -1), BLADES))
_INDEX = {b: i for i, b in enumerate(BLADES)}
_VECTOR_IDX = tuple(_INDEX[(g,)] for g in range(5))


class Conformal(eqx.Module):
    """A multivector of G(4,1): ``coeffs`` (..., len(idx)) on the blades ``BLADES[idx]``."""

    coeffs: Float[Array, "*batch k"]
    idx: tuple[int, ...] = eqx.field(static=True)

    def __init__(self, coeffs, idx):
        idx = tuple(int(i) for i in idx)
        self.coeffs = as_real(coeffs, (len(idx),), "Conformal.coeffs")
        self.idx = idx

    @property
    def batch_shape(self):
        return self.coeffs.shape[:-1]

    def _binary(self, other, product):
        support, c = bilinear("cga", product, self.coeffs, other.coeffs, self.idx, other.idx)
        if all(k == 0 for k in support):  # scalar-valued: a plain array
            return c[..., 0] if support else jnp.zeros(c.shape[:-1], c.dtype)
        return Conformal(c, support)

    def __mul__(self, other):
        if isinstance(other, Conformal):
            return self._binary(other, "gp")
        return Conformal(self.coeffs * jnp.asarray(other)[..., None], self.idx)

    __rmul__ = __mul__

    def __xor__(self, other):
        return self._binary(other, "outer")

    def __or__(self, other):
        return self._binary(other, "inner")

    def left(self, other):
        """Left contraction self ⌋ other."""
        return self._binary(other, "left")

    def __add__(self, other):
        idx = tuple(sorted(set(self.idx) | set(other.idx)))
        return Conformal(embed(self.coeffs, self.idx, idx) + embed(other.coeffs, other.idx, idx), idx)

    def __neg__(self):
        return Conformal(-self.coeffs, self.idx)

    def __sub__(self, other):
        return self + (-other)

    def component(self, blade: tuple[int, ...]):
        """Coefficient of one basis blade (zero if not in the support)."""
        k = _INDEX[tuple(blade)]
        if k in self.idx:
            return self.coeffs[..., self.idx.index(k)]
        return jnp.zeros(self.batch_shape, self.coeffs.dtype)

    def scalar(self):
        return self.component(())

    def dual(self) -> "Conformal":
        """A I⁻¹ with I = e₁e₂e₃e₊e₋ (I² = −1, I⁻¹ = −I): swaps IPNS and OPNS forms."""
        return self * Conformal(-jnp.ones(1, self.coeffs.dtype), (_INDEX[(0, 1, 2, 3, 4)],))


def vector(coeffs) -> Conformal:
    """Grade-1 element from (..., 5) coefficients on e₁, e₂, e₃, e₊, e₋."""
    return Conformal(coeffs, _VECTOR_IDX)


def _null(x, inf_coeff, origin_coeff):
    """x + a n∞ + b n₀ as a grade-1 element (n∞ = e₋ + e₊, n₀ = ½(e₋ − e₊))."""
    plus = inf_coeff - 0.5 * origin_coeff
    minus = inf_coeff + 0.5 * origin_coeff
    return vector(jnp.concatenate([x, plus[..., None], minus[..., None]], axis=-1))


def n_inf(dtype=jnp.float64) -> Conformal:
    return vector(jnp.asarray([0.0, 0.0, 0.0, 1.0, 1.0], dtype))


def n_origin(dtype=jnp.float64) -> Conformal:
    return vector(jnp.asarray([0.0, 0.0, 0.0, -0.5, 0.5], dtype))


def point(x) -> Conformal:
    """X = x + ½x² n∞ + n₀ for x (..., 3)."""
    x = as_real(x, (3,), "point: x")
    return _null(x, 0.5 * jnp.sum(x * x, axis=-1), jnp.ones(x.shape[:-1], x.dtype))


def sphere(center, radius) -> Conformal:
    """IPNS sphere C − ½ρ² n∞."""
    c = as_real(center, (3,), "sphere: center")
    r = jnp.asarray(radius, c.dtype)
    return _null(c, 0.5 * (jnp.sum(c * c, axis=-1) - r * r), jnp.ones(c.shape[:-1], c.dtype))


def plane(normal, distance) -> Conformal:
    """IPNS plane n + d n∞ (x·n = d; n need not be unit, d is then scaled with it)."""
    n = as_real(normal, (3,), "plane: normal")
    d = jnp.broadcast_to(jnp.asarray(distance, n.dtype), n.shape[:-1])
    return _null(n, d, jnp.zeros_like(d))


def meet(*objects: Conformal) -> Conformal:
    """Intersection of IPNS objects: their outer product (e.g. circle, line, point pair)."""
    out = objects[0]
    for obj in objects[1:]:
        out = out ^ obj
    return out


def to_euclidean(X: Conformal):
    """x (..., 3) of a (possibly unnormalised) point: X / (−n∞·X), e-components."""
    scale = -(n_inf(X.coeffs.dtype) | X)
    e = jnp.stack([X.component((g,)) for g in range(3)], axis=-1)
    return e / scale[..., None]


def point_pair_points(T: Conformal):
    """The two points of an IPNS point pair T (e.g. S₁∧S₂∧π): (x₊, x₋, valid).

    x± (..., 3); ``valid`` is P² ≥ 0 (a real pair; P² = 0 is a tangency, x₊ = x₋). Where
    invalid the points are the (finite) tangency estimate and must be masked by the caller.
    """
    P = T.dual()
    p2 = (P * P).scalar()  # P² of a 2-blade is a scalar (its other grades vanish)
    valid = p2 >= 0
    root = jnp.sqrt(jnp.where(valid, p2, 0.0))
    tail = n_inf(P.coeffs.dtype).left(P)  # n∞ ⌋ P, a vector
    shape = P.batch_shape
    one = Conformal(jnp.ones(shape + (1,), P.coeffs.dtype), (0,))
    plus = (P + one * root) * tail
    minus = (P - one * root) * tail
    return to_euclidean(_grade1(plus)), to_euclidean(_grade1(minus)), valid


def _grade1(A: Conformal) -> Conformal:
    keep = [i for i, k in enumerate(A.idx) if TABLES.grades[k] == 1]
    return Conformal(A.coeffs[..., keep], tuple(A.idx[i] for i in keep))
