"""SO(3) as unit quaternions (w, x, y, z); the quotient of SU(2) by ±1.

Construction: ``SO3(wxyz)`` stores the array as given (shape and dtype checked only: the fast
path, which ``normalize`` relies on); ``SO3.from_quaternion(wxyz, normalize=...)`` and
``SO3.from_matrix`` check values (unit norm, a proper rotation, finite) — see ``checks``.

``SO3.log`` folds the quaternion to w ≥ 0, so it returns the rotation vector with θ ∈ [0, π].
Tangent basis: so(3) ≅ ℝ³ with hat(ω) = [ω]×, [x, y] = x × y.
"""

from __future__ import annotations

from typing import ClassVar

import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from . import _quaternion as Q
from . import checks
from lietorch_cartan._internal.series import rodrigues_coefficients
from lietorch_cartan._internal.small import matmul
from .base import (
    LieGroup,
    as_real,
    default_dtype,
    hat3,
    jit_classmethod,
    jit_method,
    jit_staticmethod,
    vee3,
)


def _eye3(like):
    return jnp.broadcast_to(jnp.eye(3, dtype=like.dtype), like.shape[:-1] + (3, 3))


def rotation_problems(atol: float, d: int = 3):
    """``checks.check_values`` problems of a (..., d, d) rotation matrix: finite, orthogonal
    (max |RᵀR − I| ≤ atol), det R > 0 (not a reflection)."""
    def orthogonal(xp, R):
        RtR = xp.einsum("...ji,...jk->...ik", R, R)
        return xp.max(xp.abs(RtR - xp.eye(d, dtype=R.dtype)), axis=(-2, -1)) > atol

    return [
        (lambda xp, R: ~xp.all(xp.isfinite(R), axis=(-2, -1)), checks.FINITE[1]),
        (orthogonal, f"not orthogonal (max |RᵀR − I| > {atol:g})"),
        (lambda xp, R: xp.linalg.det(R) < 0, "a reflection (det = −1), not a rotation"),
    ]


def unit_quaternion(cls, wxyz, normalize: bool, atol, name: str):
    """The checked (..., 4) quaternion of ``from_quaternion`` (see there)."""
    q = as_real(wxyz, (4,), name)
    tol = checks.default_atol(q.dtype) if atol is None else float(atol)
    norm = lambda xp, q: xp.sqrt(xp.sum(q * q, axis=-1))  # noqa: E731
    if normalize:
        problem = (lambda xp, q: norm(xp, q) <= tol, f"norm ≤ {tol:g}, cannot be normalised")
    else:
        problem = (lambda xp, q: xp.abs(norm(xp, q) - 1) > tol,
                   f"not a unit quaternion (| |q| − 1 | > {tol:g}; normalize=True scales it)")
    (q,) = checks.check_values((q,), [checks.FINITE, problem], name)
    return q / norm(jnp, q)[..., None] if normalize else q


def so3_jacobian_left(omega):
    """J_l(ω) = I + A [ω]× + B [ω]×², A = (1−cos θ)/θ², B = (θ−sin θ)/θ³. (..., 3, 3)."""
    A, B = rodrigues_coefficients(jnp.sum(omega * omega, axis=-1))
    W = hat3(omega)
    return _eye3(omega) + A[..., None, None] * W + B[..., None, None] * (W @ W)


def so3_jacobian_left_inverse(omega):
    """J_l(ω)⁻¹ = I − ½[ω]× + D [ω]×², D = (1 − (θ/2)cot(θ/2))/θ² (singular at θ = 2π)."""
    (D,) = rodrigues_coefficients(jnp.sum(omega * omega, axis=-1), ("D",))
    W = hat3(omega)
    return _eye3(omega) - 0.5 * W + D[..., None, None] * matmul(W, W)


class QuaternionGroup(LieGroup):
    """What SO3 and SU2 share: unit quaternions ``wxyz`` (..., 4), Hamilton product, so(3)
    tangent coordinates (su(2) ≅ so(3): same brackets, same Jacobians)."""

    wxyz: Float[Array, "*batch 4"]
    tangent_dim: ClassVar[int] = 3
    point_shape: ClassVar[tuple[int, ...]] = (3,)

    def __init__(self, wxyz):
        self.wxyz = as_real(wxyz, (4,), f"{type(self).__name__}.wxyz")

    @classmethod
    def from_quaternion(cls, wxyz, *, normalize: bool = False, atol=None):
        """From a (..., 4) quaternion (w, x, y, z), checked: finite, and unit within ``atol``
        (default ``checks.default_atol``) — or, with ``normalize=True``, any non-zero
        quaternion, scaled to unit norm. Concrete input: ValueError; traced: debug mode."""
        return cls(unit_quaternion(cls, wxyz, normalize, atol, f"{cls.__name__}.from_quaternion: wxyz"))

    @classmethod
    def identity(cls, batch_shape=(), dtype=jnp.float64):
        q = np.zeros(tuple(batch_shape) + (4,))  # numpy: an eager scatter costs ~0.7 ms
        q[..., 0] = 1.0
        return cls(jnp.asarray(q, default_dtype(dtype)))

    @jit_classmethod
    def exp(cls, xi):
        """exp of the rotation vector ω (..., 3): quaternion (cos(θ/2), sin(θ/2) ω/θ)."""
        return cls(Q.qexp(cls._tangent(xi, "exp")))

    @classmethod
    def sample_uniform(cls, key, batch_shape=(), dtype=jnp.float64):
        """Haar-uniform rotations (normalised Gaussian quaternions)."""
        q = jax.random.normal(key, tuple(batch_shape) + (4,), default_dtype(dtype))
        return cls(q / jnp.linalg.norm(q, axis=-1, keepdims=True))

    @jit_method
    def inverse(self):
        return type(self)(Q.qconj(self.wxyz))

    @jit_method
    def adjoint(self):
        """Ad (..., 3, 3): the rotation matrix of the quaternion (for SU2: of to_so3())."""
        return Q.quat_to_matrix(self.wxyz)

    @jit_method
    def normalize(self):
        return type(self)(self.wxyz / jnp.linalg.norm(self.wxyz, axis=-1, keepdims=True))

    @jit_method
    def _compose(self, other):
        return type(self)(Q.qmul(self.wxyz, other.wxyz))

    @jit_method
    def _act(self, points):
        return Q.qrotate(self.wxyz, points)

    @jit_classmethod
    def ad(cls, xi):
        """ad(ω) = [ω]× (..., 3, 3)."""
        return hat3(cls._tangent(xi, "ad"))

    @jit_classmethod
    def jacobian_left(cls, xi):
        return so3_jacobian_left(cls._tangent(xi, "jacobian_left"))

    @jit_classmethod
    def jacobian_left_inverse(cls, xi):
        return so3_jacobian_left_inverse(cls._tangent(xi, "jacobian_left_inverse"))


class SO3(QuaternionGroup):
    """Rotations, stored as unit quaternions ``wxyz`` of shape (..., 4)."""

    @classmethod
    def from_matrix(cls, matrix, *, atol=None):
        """From a (..., 3, 3) rotation matrix (Shepperd's method), checked: finite,
        orthogonal within ``atol`` (default ``checks.default_atol``), det > 0."""
        name = "SO3.from_matrix: matrix"
        R = as_real(matrix, (3, 3), name)
        tol = checks.default_atol(R.dtype) if atol is None else float(atol)
        (R,) = checks.check_values((R,), rotation_problems(tol), name)
        return cls._from_rotation_matrix(R)

    @jit_classmethod
    def _from_rotation_matrix(cls, R):
        return cls(Q.matrix_to_quat(R))

    @jit_method
    def log(self):
        """Rotation vector (..., 3) with θ = |ω| ∈ [0, π] (the sign of q is folded)."""
        return Q.qlog(self.wxyz, fold=True)

    @jit_method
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
