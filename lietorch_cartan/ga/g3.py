"""The geometric algebra of 3D Euclidean space, G3, as fixed-size pytrees.

Basis (8 blades): 1, e₁, e₂, e₃, e₂₃, e₃₁, e₁₂, I = e₁₂₃. Four types share one implementation
and broadcast over leading axes:

- ``Vector(v)``: v (..., 3) on e₁, e₂, e₃;
- ``Bivector(b)``: b (..., 3) on e₂₃, e₃₁, e₁₂, i.e. B = I b with b the dual vector
  (I e₁ = e₂₃, I e₂ = e₃₁, I e₃ = e₁₂), so the angular-velocity bivector Ω = Iω has the
  coefficients of ω;
- ``Rotor(c)``: even multivectors c (..., 4) = (scalar, e₂₃, e₃₁, e₁₂); unit ones are rotors;
- ``Multivector(c)``: everything, c (..., 8).

Products (``*`` geometric, ``^`` outer, ``|`` inner) are the geometric product restricted by
grades (Cayley tables in ``_cayley``); each returns the smallest of the four types that holds
its result, and a plain array when the result is a scalar. ``|`` is the inner product of
Doran & Lasenby, ⟨AᵣBₛ⟩_{|r−s|} (zero when either grade is 0).

Rotors (Lasenby et al. eq. 1): R = e^{−B/2} = exp(−Inθ/2) = cos(θ/2) − I n sin(θ/2) rotates by
θ about n (right-handed) through a ↦ R a R̃. The even subalgebra is the quaternions:
(w, x, y, z) ↔ w − x e₂₃ − y e₃₁ − z e₁₂ (i ↔ −e₂₃, j ↔ −e₃₁, k ↔ −e₁₂, so ij = k), a ring
isomorphism under which rotors are unit quaternions with the same rotation; ``to_su2`` and
``to_so3`` use it (exp and log reuse the SU2 kernels through it).
"""

from __future__ import annotations

from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from lietorch_cartan.groups import SO3, SU2
from lietorch_cartan.groups.base import as_real

from ._cayley import CliffordTables, bilinear, build_tables, embed, register

#: G3 basis blades as products of generators (e₃₁ = e₃e₁, so the bivectors are I e_k).
BLADES = ((), (0,), (1,), (2,), (1, 2), (2, 0), (0, 1), (0, 1, 2))
TABLES: CliffordTables = register("g3", build_tables((1, 1, 1), BLADES))


class G3(eqx.Module):
    """Shared base: ``coeffs`` (..., k) on the blades ``_idx`` of the 8-blade basis."""

    coeffs: Float[Array, "*batch k"]
    _idx: ClassVar[tuple[int, ...]] = ()

    def __init__(self, coeffs):
        self.coeffs = as_real(coeffs, (len(self._idx),), f"{type(self).__name__}.coeffs")

    # ---- helpers -------------------------------------------------------------------------
    @property
    def batch_shape(self) -> tuple[int, ...]:
        return self.coeffs.shape[:-1]

    @property
    def dtype(self):
        return self.coeffs.dtype

    def __getitem__(self, index):
        index = index if isinstance(index, tuple) else (index,)
        return type(self)(self.coeffs[index + (Ellipsis, slice(None))])

    def full(self) -> "Multivector":
        """As a general multivector (..., 8)."""
        return Multivector(embed(self.coeffs, self._idx, tuple(range(8))))

    def grade(self, r: int) -> "G3":
        """⟨A⟩_r as the smallest type holding grade r (scalar: a plain array)."""
        if r not in (0, 1, 2, 3):
            raise ValueError(f"grade must be 0, 1, 2 or 3, got {r}")
        keep = [i for i, k in enumerate(self._idx) if TABLES.grades[k] == r]
        return _wrap(tuple(self._idx[i] for i in keep), self.coeffs[..., keep])

    def reverse(self):
        """Ã: reverses the order of vectors in every blade, sign (−1)^{r(r−1)/2}."""
        return type(self)(self.coeffs * jnp.asarray(TABLES.reverse[list(self._idx)], self.dtype))

    def involute(self):
        """Grade involution (−1)^r."""
        return type(self)(self.coeffs * jnp.asarray(TABLES.involution[list(self._idx)], self.dtype))

    def dual(self):
        """A I⁻¹ (I⁻¹ = −I)."""
        return self * pseudoscalar(self.dtype, inverse=True)

    # ---- arithmetic ----------------------------------------------------------------------
    def _binary(self, other, table: str):
        if isinstance(other, G3):
            return _wrap(*bilinear("g3", table, self.coeffs, other.coeffs, self._idx, other._idx))
        if table != "gp":
            raise TypeError(f"{table} product of {type(self).__name__} with {type(other)}")
        s = jnp.asarray(other)
        return type(self)(self.coeffs * s[..., None])

    def __mul__(self, other):
        """Geometric product (or scaling by an array of scalars broadcasting over the batch)."""
        return self._binary(other, "gp")

    def __rmul__(self, other):
        if isinstance(other, G3):
            return other._binary(self, "gp")
        return self._binary(other, "gp")

    def __truediv__(self, other):
        if isinstance(other, G3):
            return self * inverse(other)
        return type(self)(self.coeffs / jnp.asarray(other)[..., None])

    def __xor__(self, other):
        return self._binary(other, "outer")

    def __or__(self, other):
        return self._binary(other, "inner")

    def __neg__(self):
        return type(self)(-self.coeffs)

    def __pos__(self):
        return self

    def __add__(self, other):
        if not isinstance(other, G3):
            other = Rotor(embed(jnp.asarray(other, self.dtype)[..., None], (0,), Rotor._idx))
        if type(other) is type(self):
            return type(self)(self.coeffs + other.coeffs)
        idx = tuple(sorted(set(self._idx) | set(other._idx)))
        return _wrap(idx, embed(self.coeffs, self._idx, idx) + embed(other.coeffs, other._idx, idx))

    __radd__ = __add__

    def __sub__(self, other):
        return self + (-other if isinstance(other, G3) else -jnp.asarray(other))

    def __rsub__(self, other):
        return (-self) + other


class Multivector(G3):
    """A general G3 multivector (..., 8): (1, e₁, e₂, e₃, e₂₃, e₃₁, e₁₂, e₁₂₃)."""

    _idx: ClassVar[tuple[int, ...]] = tuple(range(8))


class Vector(G3):
    """A vector v (..., 3) = v₁e₁ + v₂e₂ + v₃e₃."""

    _idx: ClassVar[tuple[int, ...]] = (1, 2, 3)


class Bivector(G3):
    """A bivector B = I b, b (..., 3) on (e₂₃, e₃₁, e₁₂)."""

    _idx: ClassVar[tuple[int, ...]] = (4, 5, 6)


class Rotor(G3):
    """An even multivector (..., 4) = (scalar, e₂₃, e₃₁, e₁₂); a rotor when R R̃ = 1."""

    _idx: ClassVar[tuple[int, ...]] = (0, 4, 5, 6)

    @classmethod
    def identity(cls, batch_shape=(), dtype=jnp.float64) -> "Rotor":
        one = jnp.ones(tuple(batch_shape) + (1,), dtype)
        return cls(embed(one, (0,), cls._idx))

    @classmethod
    def from_axis_angle(cls, axis, angle) -> "Rotor":
        """exp(−I n θ/2) (eq. 1): rotation by θ about the unit vector n, right-handed."""
        axis = as_real(axis, (3,), "Rotor.from_axis_angle: axis")
        return exp(Bivector(-0.5 * jnp.asarray(angle, axis.dtype)[..., None] * axis))

    @classmethod
    def from_quaternion(cls, wxyz) -> "Rotor":
        """(w, x, y, z) ↦ w − x e₂₃ − y e₃₁ − z e₁₂."""
        q = as_real(wxyz, (4,), "Rotor.from_quaternion")
        return cls(q * jnp.asarray([1.0, -1.0, -1.0, -1.0], q.dtype))

    @classmethod
    def from_su2(cls, g: SU2) -> "Rotor":
        return cls.from_quaternion(g.wxyz)

    @classmethod
    def from_so3(cls, g: SO3) -> "Rotor":
        """The rotor of an SO3 element (the stored quaternion's sign)."""
        return cls.from_quaternion(g.wxyz)

    @property
    def scalar(self):
        """⟨R⟩₀ (...,)."""
        return self.coeffs[..., 0]

    @property
    def bivector(self) -> Bivector:
        """⟨R⟩₂."""
        return Bivector(self.coeffs[..., 1:])

    def to_quaternion(self):
        """(w, x, y, z) (..., 4) of the isomorphism in the module docstring."""
        return self.coeffs * jnp.asarray([1.0, -1.0, -1.0, -1.0], self.dtype)

    def to_su2(self) -> SU2:
        return SU2(self.to_quaternion())

    def to_so3(self) -> SO3:
        return SO3(self.to_quaternion())

    def as_matrix(self):
        """The 3×3 matrix of a ↦ R a R̃ (..., 3, 3) (R unit)."""
        return self.to_so3().as_matrix()

    def norm2(self):
        """R R̃ = w² + |b|² (...,)."""
        return jnp.sum(self.coeffs * self.coeffs, axis=-1)

    def normalize(self) -> "Rotor":
        return Rotor(self.coeffs / jnp.sqrt(self.norm2())[..., None])

    def inverse(self) -> "Rotor":
        """R̃ / (R R̃)."""
        return Rotor(self.reverse().coeffs / self.norm2()[..., None])

    def apply(self, x):
        """R x R̃ for a Vector, Bivector, Rotor or Multivector (grade preserving, R unit)."""
        if isinstance(x, Vector):
            return Vector(self.to_so3() @ x.coeffs)
        if isinstance(x, Bivector):  # R (I b) R̃ = I (R b R̃)
            return Bivector(self.to_so3() @ x.coeffs)
        out = self * x * self.reverse()
        return type(x)(out.full().coeffs[..., list(x._idx)])


def pseudoscalar(dtype=jnp.float64, inverse: bool = False) -> Multivector:
    """I = e₁e₂e₃ (or I⁻¹ = −I) in the given dtype."""
    return Multivector(jnp.asarray(np.eye(8)[7] * (-1.0 if inverse else 1.0), dtype))


#: I and I⁻¹ = −I in float64 (use ``pseudoscalar(dtype)`` in dtype-generic code).
PSEUDOSCALAR = pseudoscalar()
PSEUDOSCALAR_INVERSE = pseudoscalar(inverse=True)

_TYPES = (Vector, Bivector, Rotor, Multivector)


def _wrap(support, coeffs):
    """The smallest type holding ``support``; a plain array for scalar (or empty) results."""
    support = tuple(support)
    if all(k == 0 for k in support):
        return coeffs[..., 0] if support else jnp.zeros(coeffs.shape[:-1], coeffs.dtype)
    for cls in _TYPES:
        if set(support) <= set(cls._idx):
            return cls(embed(coeffs, support, cls._idx))
    raise AssertionError("unreachable")


def geometric_product(a: G3, b: G3):
    return a * b


def outer(a: G3, b: G3):
    """a ∧ b = ⟨AᵣBₛ⟩_{r+s} summed over grades."""
    return a ^ b


def inner(a: G3, b: G3):
    """a · b = ⟨AᵣBₛ⟩_{|r−s|} (Doran & Lasenby; zero with a scalar)."""
    return a | b


def left_contraction(a: G3, b: G3):
    """a ⌋ b = ⟨AᵣBₛ⟩_{s−r}."""
    return a._binary(b, "left")


def commutator(a: G3, b: G3):
    """A × B = (AB − BA)/2 (Lasenby et al. eq. 32)."""
    return a._binary(b, "commutator")


def anticommutator(a: G3, b: G3):
    """A ∘ B = (AB + BA)/2 (eq. 44)."""
    return a._binary(b, "anticommutator")


def reverse(a: G3):
    return a.reverse()


def inverse(a: G3):
    """A⁻¹ for versors and other multivectors with A Ã scalar: Ã / (A Ã)."""
    if isinstance(a, Rotor):
        return a.inverse()
    ar = a.reverse()
    n = a * ar
    if not isinstance(n, jax.Array):
        n = n.full().coeffs[..., 0]
    return ar / n


def exp(B: Bivector) -> Rotor:
    """e^B = cos|b| + sin|b| B/|b| for B = I b (Taylor-safe at b = 0).

    Through the quaternion isomorphism: e^{Ib} is the SU2 element exp(−2b).
    """
    if not isinstance(B, Bivector):
        raise TypeError(f"exp expects a Bivector, got {type(B).__name__}")
    return Rotor.from_su2(SU2.exp(-2.0 * B.coeffs))


def log(R: Rotor) -> Bivector:
    """The bivector B with e^B = R, |b| ∈ [0, π] (no sign folding: R and −R differ).

    At R = −1 the plane is undefined and B = π e₂₃ is returned.
    """
    if not isinstance(R, Rotor):
        raise TypeError(f"log expects a Rotor, got {type(R).__name__}")
    return Bivector(-0.5 * R.to_su2().log())
