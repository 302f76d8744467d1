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

Construction as SO3: ``SU2(wxyz)`` unchecked, ``from_quaternion`` and ``from_matrix`` checked.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from . import _quaternion as Q
from . import checks
from .base import (
    as_complex,
    as_real,
    complex_dtype,
    jit_classmethod,
    jit_method,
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


def _quaternion_of(xp, U):
    """(w, x, y, z) (..., 4) read off [[w + iz, −y + ix], [y + ix, w − iz]] (averaged)."""
    w = 0.5 * xp.real(U[..., 0, 0] + U[..., 1, 1])
    z = 0.5 * xp.imag(U[..., 0, 0] - U[..., 1, 1])
    x = 0.5 * xp.imag(U[..., 0, 1] + U[..., 1, 0])
    y = 0.5 * xp.real(U[..., 1, 0] - U[..., 0, 1])
    return xp.stack([w, x, y, z], axis=-1)


def _matrix_of(xp, w, x, y, z):
    """[[w + iz, −y + ix], [y + ix, w − iz]] (..., 2, 2) complex."""
    a = w + 1j * z
    b = -y + 1j * x
    return xp.stack([xp.stack([a, b], -1), xp.stack([-xp.conj(b), xp.conj(a)], -1)], -2)


class SU2(QuaternionGroup):
    """Unit quaternions ``wxyz`` (..., 4) as elements of SU(2) (sign kept)."""

    @classmethod
    def from_matrix(cls, matrix, *, atol=None):
        """From a (..., 2, 2) complex SU(2) matrix [[w + iz, −y + ix], [y + ix, w − iz]],
        checked: finite, of that form and unitary (w² + x² + y² + z² = 1) within ``atol``."""
        name = "SU2.from_matrix: matrix"
        U = as_complex(matrix, (2, 2), name)
        tol = checks.default_atol(jnp.real(U).dtype) if atol is None else float(atol)

        def not_su2(xp, U):
            q = _quaternion_of(xp, U)
            rebuilt = _matrix_of(xp, *(q[..., i] for i in range(4)))
            off = xp.max(xp.abs(U - rebuilt), axis=(-2, -1))
            return (off > tol) | (xp.abs(xp.sum(q * q, axis=-1) - 1) > tol)

        (U,) = checks.check_values((U,), [
            (lambda xp, U: ~xp.all(xp.isfinite(U), axis=(-2, -1)), checks.FINITE[1]),
            (not_su2, f"not a special unitary matrix (beyond {tol:g})"),
        ], name)
        return cls._from_su2_matrix(U)

    @jit_classmethod
    def _from_su2_matrix(cls, U):
        return cls(_quaternion_of(jnp, U))

    @jit_classmethod
    def from_so3(cls, rotation: SO3):
        """The lift of an SO3 element with w ≥ 0 (at θ = π, w = 0: the stored sign)."""
        q = rotation.wxyz
        return cls(jnp.where(q[..., :1] < 0, -q, q))

    def to_so3(self) -> SO3:
        """The adjoint action on su(2) ≅ ℝ³: X ↦ S X S⁻¹, as an SO3 (same quaternion)."""
        return SO3(self.wxyz)

    @jit_method
    def log(self):
        """ξ (..., 3) with expm(ξ·σ̄) = self, θ = |ξ| ∈ [0, 2π] (no folding)."""
        return Q.qlog(self.wxyz, fold=False)

    @jit_method
    def as_matrix(self):
        """Complex 2×2 matrix w I + 2(x σ̄₁ + y σ̄₂ + z σ̄₃) (..., 2, 2)."""
        return _matrix_of(jnp, *unpack(self.wxyz))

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
