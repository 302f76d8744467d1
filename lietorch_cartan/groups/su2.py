"""SU(2), the double cover of SO(3), in the normalised Pauli basis of Colón's paper.

Basis of su(2): σ̄₁ = (i/2)σ₁, σ̄₂ = −(i/2)σ₂, σ̄₃ = (i/2)σ₃, so [σ̄₁, σ̄₂] = σ̄₃ (cyclic) and
ξ ↦ ξ·σ̄ is a Lie-algebra isomorphism ℝ³(×) → su(2). Each σ̄ᵢ squares to −I/4, so
``expm(ξ·σ̄) = cos(θ/2) I + 2 sin(θ/2) (ξ/θ)·σ̄``: the element is stored as the quaternion
(w, x, y, z) = (cos(θ/2), sin(θ/2) ξ/θ), with matrix ``w I + 2(x σ̄₁ + y σ̄₂ + z σ̄₃)``
= [[w + iz, −y + ix], [y + ix, w − iz]].

Consistency (checked in tests/test_groups.py): the 2σ̄ᵢ satisfy Hamilton's rules
(2σ̄₁)(2σ̄₂) = 2σ̄₃, so the quaternion → matrix map above *is* a homomorphism for the Hamilton
product with the issue's sign of σ̄₂, and the adjoint action S (ξ·σ̄) S⁻¹ = (R(q) ξ)·σ̄ is the
usual quaternion rotation: ``SU2.exp(ξ).to_so3() == SO3.exp(ξ)`` with the same wxyz.

No sign folding: ``log`` returns ξ with θ = |ξ| ∈ [0, 2π] (θ > π exactly when w < 0), so
``exp(log(g)) == g`` on all of SU(2); at g = −I the axis is undefined and (2π, 0, 0) is
returned. ``from_so3`` returns the lift with w ≥ 0.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from . import _quaternion as Q
from .base import (
    as_complex,
    as_real,
    complex_dtype,
    jit_classmethod,
    jit_staticmethod,
    unpack,
)
from .so3 import SO3, QuaternionGroup


def pauli_basis(dtype=None):
    """The normalised Pauli matrices σ̄₁, σ̄₂, σ̄₃ stacked as (3, 2, 2) (default complex128,
    complex64 when x64 is off)."""
    dtype = jax.dtypes.canonicalize_dtype(jnp.complex128 if dtype is None else dtype)
    s1 = jnp.array([[0, 1], [1, 0]], dtype)
    s2 = jnp.array([[0, -1j], [1j, 0]], dtype)
    s3 = jnp.array([[1, 0], [0, -1]], dtype)
    return jnp.stack([0.5j * s1, -0.5j * s2, 0.5j * s3])


class SU2(QuaternionGroup):
    """Unit quaternions ``wxyz`` (..., 4) as elements of SU(2) (sign kept)."""

    @jit_classmethod
    def from_matrix(cls, matrix):
        """From a (..., 2, 2) complex SU(2) matrix [[w + iz, −y + ix], [y + ix, w − iz]]."""
        U = as_complex(matrix, (2, 2), "SU2.from_matrix")
        w = 0.5 * jnp.real(U[..., 0, 0] + U[..., 1, 1])
        z = 0.5 * jnp.imag(U[..., 0, 0] - U[..., 1, 1])
        x = 0.5 * jnp.imag(U[..., 0, 1] + U[..., 1, 0])
        y = 0.5 * jnp.real(U[..., 1, 0] - U[..., 0, 1])
        return cls(jnp.stack([w, x, y, z], axis=-1))

    @jit_classmethod
    def from_so3(cls, rotation: SO3):
        """The lift of an SO3 element with w ≥ 0 (at θ = π, w = 0: the stored sign)."""
        q = rotation.wxyz
        return cls(jnp.where(q[..., :1] < 0, -q, q))

    def to_so3(self) -> SO3:
        """The adjoint action on su(2) ≅ ℝ³: X ↦ S X S⁻¹, as an SO3 (same quaternion)."""
        return SO3(self.wxyz)

    @jax.jit
    def log(self):
        """ξ (..., 3) with expm(ξ·σ̄) = self, θ = |ξ| ∈ [0, 2π] (no folding)."""
        return Q.qlog(self.wxyz, fold=False)

    @jax.jit
    def as_matrix(self):
        """Complex 2×2 matrix w I + 2(x σ̄₁ + y σ̄₂ + z σ̄₃) (..., 2, 2)."""
        w, x, y, z = unpack(self.wxyz)
        a = jax.lax.complex(w, z)
        b = jax.lax.complex(-y, x)
        return jnp.stack([jnp.stack([a, b], -1), jnp.stack([-jnp.conj(b), jnp.conj(a)], -1)], -2)

    @jit_staticmethod
    def hat(xi):
        """ξ (..., 3) → ξ·σ̄ (..., 2, 2) complex (an element of su(2))."""
        xi = as_real(xi, (3,), "SU2.hat: xi")
        basis = pauli_basis(complex_dtype(xi.dtype))
        return jnp.einsum("...i,ijk->...jk", xi.astype(basis.dtype), basis)

    @jit_staticmethod
    def vee(X):
        """ξ·σ̄ (..., 2, 2) complex → ξ (..., 3) (the anti-Hermitian traceless part)."""
        X = as_complex(X, (2, 2), "SU2.vee: X")
        x = jnp.imag(X[..., 0, 1] + X[..., 1, 0])
        y = jnp.real(X[..., 1, 0] - X[..., 0, 1])
        z = jnp.imag(X[..., 0, 0] - X[..., 1, 1])
        return jnp.stack([x, y, z], axis=-1)
