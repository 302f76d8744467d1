"""SO(3) as unit quaternions (w, x, y, z); the quotient of SU(2) by ±1.

``SO3.log`` folds the quaternion to w ≥ 0, so it returns the rotation vector with θ ∈ [0, π].
Tangent basis: so(3) ≅ ℝ³ with hat(ω) = [ω]×, [x, y] = x × y.
"""

from __future__ import annotations

from typing import ClassVar

import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from . import _quaternion as Q
from ._series import rodrigues_coefficients
from .base import LieGroup, as_real, default_dtype, hat3, jit_classmethod, jit_staticmethod, vee3


def _eye3(like):
    return jnp.broadcast_to(jnp.eye(3, dtype=like.dtype), like.shape[:-1] + (3, 3))


def so3_jacobian_left(omega):
    """J_l(ω) = I + A [ω]× + B [ω]×², A = (1−cos θ)/θ², B = (θ−sin θ)/θ³. (..., 3, 3)."""
    A, B = rodrigues_coefficients(jnp.sum(omega * omega, axis=-1))
    W = hat3(omega)
    return _eye3(omega) + A[..., None, None] * W + B[..., None, None] * (W @ W)


def so3_jacobian_left_inverse(omega):
    """J_l(ω)⁻¹ = I − ½[ω]× + D [ω]×², D = (1 − (θ/2)cot(θ/2))/θ² (singular at θ = 2π)."""
    (D,) = rodrigues_coefficients(jnp.sum(omega * omega, axis=-1), ("D",))
    W = hat3(omega)
    return _eye3(omega) - 0.5 * W + D[..., None, None] * (W @ W)


class QuaternionGroup(LieGroup):
    """What SO3 and SU2 share: unit quaternions ``wxyz`` (..., 4), Hamilton product, so(3)
    tangent coordinates (su(2) ≅ so(3): same brackets, same Jacobians)."""

    wxyz: Float[Array, "*batch 4"]
    tangent_dim: ClassVar[int] = 3
    point_shape: ClassVar[tuple[int, ...]] = (3,)

    def __init__(self, wxyz):
        self.wxyz = as_real(wxyz, (4,), f"{type(self).__name__}.wxyz")

    @classmethod
    def identity(cls, batch_shape=(), dtype=jnp.float64):
        q = jnp.zeros(tuple(batch_shape) + (4,), default_dtype(dtype))
        return cls(q.at[..., 0].set(1.0))

    @jit_classmethod
    def exp(cls, xi):
        """exp of the rotation vector ω (..., 3): quaternion (cos(θ/2), sin(θ/2) ω/θ)."""
        return cls(Q.qexp(cls._tangent(xi, "exp")))

    @classmethod
    def sample_uniform(cls, key, batch_shape=(), dtype=jnp.float64):
        """Haar-uniform rotations (normalised Gaussian quaternions)."""
        q = jax.random.normal(key, tuple(batch_shape) + (4,), default_dtype(dtype))
        return cls(q / jnp.linalg.norm(q, axis=-1, keepdims=True))

    @jax.jit
    def inverse(self):
        return type(self)(Q.qconj(self.wxyz))

    @jax.jit
    def adjoint(self):
        """Ad (..., 3, 3): the rotation matrix of the quaternion (for SU2: of to_so3())."""
        return Q.quat_to_matrix(self.wxyz)

    @jax.jit
    def normalize(self):
        return type(self)(self.wxyz / jnp.linalg.norm(self.wxyz, axis=-1, keepdims=True))

    @jax.jit
    def _compose(self, other):
        return type(self)(Q.qmul(self.wxyz, other.wxyz))

    @jax.jit
    def _act(self, points):
        return Q.qrotate(self.wxyz, points)

    @jit_staticmethod
    def ad(xi):
        """ad(ω) = [ω]× (..., 3, 3)."""
        return hat3(as_real(xi, (3,), "ad: xi"))

    @jit_classmethod
    def jacobian_left(cls, xi):
        return so3_jacobian_left(cls._tangent(xi, "jacobian_left"))

    @jit_classmethod
    def jacobian_left_inverse(cls, xi):
        return so3_jacobian_left_inverse(cls._tangent(xi, "jacobian_left_inverse"))


class SO3(QuaternionGroup):
    """Rotations, stored as unit quaternions ``wxyz`` of shape (..., 4)."""

    @jit_classmethod
    def from_matrix(cls, matrix):
        """From a (..., 3, 3) rotation matrix (Shepperd's method)."""
        return cls(Q.matrix_to_quat(as_real(matrix, (3, 3), "SO3.from_matrix")))

    @jax.jit
    def log(self):
        """Rotation vector (..., 3) with θ = |ω| ∈ [0, π] (the sign of q is folded)."""
        return Q.qlog(self.wxyz, fold=True)

    @jax.jit
    def as_matrix(self):
        """Rotation matrix (..., 3, 3)."""
        return Q.quat_to_matrix(self.wxyz)

    @jit_staticmethod
    def hat(xi):
        """ω (..., 3) → [ω]× (..., 3, 3)."""
        return hat3(as_real(xi, (3,), "SO3.hat: xi"))

    @jit_staticmethod
    def vee(X):
        """[ω]× (..., 3, 3) → ω (..., 3)."""
        return vee3(as_real(X, (3, 3), "SO3.vee: X"))
