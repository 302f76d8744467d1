"""Unit dual quaternions q = r + ε d representing SE(3), d = ½ t r (t a pure quaternion).

The conversion to and from ``SE3`` is exact (same rotation quaternion r, t = 2 vec(d r*)) and a
group homomorphism: ``(a @ b).to_se3() == a.to_se3() @ b.to_se3()`` with
(r₁ + εd₁)(r₂ + εd₂) = r₁r₂ + ε(r₁d₂ + d₁r₂). The tangent space is se(3) in (ω, v) order; the
Lie-algebra map (ω, v) ↦ ½(ω + εv) makes ``DualQuaternion.exp(ξ)`` the dual-quaternion
exponential of ½(ω + εv) and equal to ``from_se3(SE3.exp(ξ))``. Like SU2 (it is the double
cover of SE(3)) ``log`` does not fold the sign: θ ∈ [0, 2π], singular at r = −1.
``interpolate`` is ScLERP along the shorter screw (the relative motion is folded to w ≥ 0).

Construction: ``DualQuaternion(real, dual)`` stores the arrays as given (shapes and dtypes
checked only); ``from_quaternions`` and ``from_matrix`` check values (see ``checks``).
"""

from __future__ import annotations

from typing import ClassVar

import jax.numpy as jnp
from jaxtyping import Array, Float

from . import _quaternion as Q
from . import checks
from .base import (
    LieGroup,
    as_real,
    default_dtype,
    jit_classmethod,
    jit_method,
    jit_staticmethod,
)
from .se3 import SE3, homogeneous_matrix, se3_log
from .so3 import SO3


def _pure(t):
    return jnp.concatenate([jnp.zeros_like(t[..., :1]), t], axis=-1)


class DualQuaternion(LieGroup):
    """Unit dual quaternion: ``real`` (..., 4) and ``dual`` (..., 4), both (w, x, y, z)."""

    real: Float[Array, "*batch 4"]
    dual: Float[Array, "*batch 4"]
    tangent_dim: ClassVar[int] = 6
    point_shape: ClassVar[tuple[int, ...]] = (3,)

    def __init__(self, real, dual):
        self.real = as_real(real, (4,), "DualQuaternion.real")
        self.dual = as_real(dual, (4,), "DualQuaternion.dual")

    @jit_classmethod
    def from_se3(cls, g: SE3):
        """(r, ½ t r) from an SE3 (exact)."""
        r = g.rotation.wxyz
        return cls(r, 0.5 * Q.qmul(_pure(g.translation), r))

    @classmethod
    def from_quaternions(cls, real, dual, *, normalize: bool = False, atol=None):
        """From (..., 4) real and dual parts, checked: finite, |r| = 1 and r·d = 0 within
        ``atol`` (``checks.default_atol``) — or, with ``normalize=True``, any r ≠ 0, projected
        by ``normalize``."""
        name = "DualQuaternion.from_quaternions"
        r = as_real(real, (4,), f"{name}: real")
        d = as_real(dual, (4,), f"{name}: dual")
        tol = checks.default_atol(r.dtype) if atol is None else float(atol)
        norm = lambda xp, q: xp.sqrt(xp.sum(q * q, axis=-1))  # noqa: E731
        if normalize:
            problems = [(lambda xp, r, d: norm(xp, r) <= tol,
                         f"real part of norm ≤ {tol:g}, cannot be normalised")]
        else:
            problems = [
                (lambda xp, r, d: xp.abs(norm(xp, r) - 1) > tol,
                 f"real part not a unit quaternion (beyond {tol:g}; normalize=True projects)"),
                (lambda xp, r, d: xp.abs(xp.sum(r * d, axis=-1)) > tol,
                 f"dual part not orthogonal to the real part (|r·d| > {tol:g})"),
            ]
        r, d = checks.check_values((r, d), [checks.FINITE, *problems], name)
        g = cls(r, d)
        return g.normalize() if normalize else g

    @jit_method
    def translation(self):
        """t = 2 vec(d r*) (..., 3)."""
        return 2.0 * Q.qmul(self.dual, Q.qconj(self.real))[..., 1:]

    @jit_method
    def to_se3(self) -> SE3:
        return SE3(SO3(self.real), self.translation())

    @classmethod
    def identity(cls, batch_shape=(), dtype=jnp.float64):
        return cls.from_se3(SE3.identity(batch_shape, default_dtype(dtype)))

    @jit_classmethod
    def exp(cls, xi):
        """exp(½(ω + εv)) = from_se3(SE3.exp(ξ)), ξ = (ω, v) (..., 6)."""
        return cls.from_se3(SE3.exp(cls._tangent(xi, "exp")))

    @classmethod
    def from_matrix(cls, matrix, *, atol=None):
        """From a (..., 4, 4) homogeneous matrix (checked as ``SE3.from_matrix``)."""
        M = homogeneous_matrix(matrix, 3, "DualQuaternion.from_matrix: matrix", atol)
        return cls.from_se3(SE3._from_homogeneous(M))

    @classmethod
    def sample_uniform(cls, key, batch_shape=(), dtype=jnp.float64):
        """As SE3.sample_uniform."""
        return cls.from_se3(SE3.sample_uniform(key, batch_shape, dtype))

    @jit_method
    def log(self):
        """ξ = (ω, v) (..., 6) with exp(ξ) == self (sign kept, θ ∈ [0, 2π])."""
        return se3_log(self.real, self.translation(), fold=False)

    @jit_method
    def as_matrix(self):
        return self.to_se3().as_matrix()

    @jit_method
    def inverse(self):
        """Quaternion conjugate of both parts (inverse of a unit dual quaternion)."""
        return type(self)(Q.qconj(self.real), Q.qconj(self.dual))

    @jit_method
    def adjoint(self):
        """Ad (..., 6, 6), as SE3.adjoint."""
        return self.to_se3().adjoint()

    @jit_method
    def normalize(self):
        """Project to a unit dual quaternion: |r| = 1 and r·d = 0."""
        n = jnp.linalg.norm(self.real, axis=-1, keepdims=True)
        r, d = self.real / n, self.dual / n
        return type(self)(r, d - jnp.sum(r * d, axis=-1, keepdims=True) * r)

    @jit_method
    def _compose(self, other):
        r1, d1, r2, d2 = self.real, self.dual, other.real, other.dual
        return type(self)(Q.qmul(r1, r2), Q.qmul(r1, d2) + Q.qmul(d1, r2))

    @jit_method
    def _act(self, points):
        return Q.qrotate(self.real, points) + self.translation()

    @jit_method
    def interpolate(self, other, t):
        """ScLERP self·(self⁻¹·other)ᵗ along the shorter screw (t = 0 → self, 1 → ±other)."""
        delta = self.inverse() @ other
        flip = jnp.where(delta.real[..., :1] < 0, -1.0, 1.0).astype(delta.real.dtype)
        delta = type(self)(flip * delta.real, flip * delta.dual)
        t = jnp.asarray(t, dtype=self.dtype)
        return self @ type(self).exp(t[..., None] * delta.log())

    @jit_staticmethod
    def hat(xi):
        """As SE3.hat: (ω, v) → 4×4 se(3) matrix."""
        return SE3.hat(as_real(xi, (6,), "DualQuaternion.hat: xi"))

    @jit_staticmethod
    def vee(X):
        return SE3.vee(as_real(X, (4, 4), "DualQuaternion.vee: X"))

    @jit_staticmethod
    def ad(xi):
        return SE3.ad(as_real(xi, (6,), "DualQuaternion.ad: xi"))

    @jit_classmethod
    def jacobian_left(cls, xi):
        return SE3.jacobian_left(cls._tangent(xi, "jacobian_left"))

    @jit_classmethod
    def jacobian_left_inverse(cls, xi):
        return SE3.jacobian_left_inverse(cls._tangent(xi, "jacobian_left_inverse"))
