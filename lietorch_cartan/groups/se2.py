"""SE(2): planar rigid motions, rotation as a unit complex number (cos θ, sin θ).

Tangent ξ = (ω, vx, vy), angular first: hat(ξ) = [[0, −ω, vx], [ω, 0, vy], [0, 0, 0]],
``SE2.exp(ξ).as_matrix() == expm(hat(ξ))``; ad(ξ) = [[0, 0, 0], [vy, 0, −ω], [−vx, ω, 0]];
Ad(R, t) = [[1, 0], [(ty, −tx)ᵀ, R]]. ``log`` returns ω = atan2(sin, cos) ∈ (−π, π].
With B = ωJ (J the 90° rotation): J_l = [[1, 0], [W (vy, −vx)ᵀ, V]], V = Σ Bᵏ/(k+1)!
= sinc θ I + θ A J and W = Σ Bᵏ/(k+2)! = A I + θ B' J (A = (1−cos θ)/θ², B' = (θ−sin θ)/θ³).

Construction: ``SE2(z, t)`` stores the arrays as given (shapes and dtypes checked only);
``SE2.from_unit_complex`` and ``SE2.from_matrix`` check values (see ``checks``).
"""

from __future__ import annotations

from typing import ClassVar

import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from . import checks
from lietorch_cartan._internal.series import rodrigues_coefficients
from .base import (
    LieGroup,
    as_real,
    default_dtype,
    jit_classmethod,
    jit_method,
    jit_staticmethod,
)
from .se3 import homogeneous_matrix


def _mat2(a, b, c, d):
    """[[a, b], [c, d]] from (...) scalars."""
    return jnp.stack([jnp.stack([a, b], -1), jnp.stack([c, d], -1)], -2)


def _rot2(c, s, p):
    """Apply [[c, −s], [s, c]] to (..., 2) points."""
    return jnp.stack([c * p[..., 0] - s * p[..., 1], s * p[..., 0] + c * p[..., 1]], axis=-1)


def _v_matrix(theta, sinc, A):
    """V = sinc θ I + θA J (..., 2, 2)."""
    b = theta * A
    return _mat2(sinc, -b, b, sinc)


def _v_inverse(theta, D):
    """V⁻¹ = (θ/2)cot(θ/2) I − (θ/2) J, (θ/2)cot(θ/2) = 1 − θ² D."""
    a = 1.0 - theta * theta * D
    h = 0.5 * theta
    return _mat2(a, h, -h, a)


def _assemble(top_left, col, block):
    """[[top_left, 0, 0], [col, block]] from (...), (..., 2), (..., 2, 2)."""
    z = jnp.zeros_like(col)
    first = jnp.concatenate([top_left[..., None], z], axis=-1)[..., None, :]
    rest = jnp.concatenate([col[..., None], block], axis=-1)
    return jnp.concatenate([first, rest], axis=-2)


class SE2(LieGroup):
    """Planar motions; ``unit_complex`` (..., 2) = (cos θ, sin θ), ``translation`` (..., 2)."""

    unit_complex: Float[Array, "*batch 2"]
    translation: Float[Array, "*batch 2"]
    tangent_dim: ClassVar[int] = 3
    point_shape: ClassVar[tuple[int, ...]] = (2,)

    def __init__(self, unit_complex, translation):
        self.unit_complex = as_real(unit_complex, (2,), "SE2.unit_complex")
        self.translation = as_real(translation, (2,), "SE2.translation")

    @classmethod
    def from_rotation_translation(cls, theta, translation):
        """From an angle θ (...) and a translation (..., 2)."""
        theta = jnp.asarray(theta)
        return cls(jnp.stack([jnp.cos(theta), jnp.sin(theta)], axis=-1), translation)

    @classmethod
    def from_unit_complex(cls, unit_complex, translation, *, normalize: bool = False, atol=None):
        """From (cos θ, sin θ) (..., 2) and a translation (..., 2), checked: finite, and
        |z| = 1 within ``atol`` (``checks.default_atol``) — or, with ``normalize=True``, any
        non-zero z, scaled to the unit circle."""
        name = "SE2.from_unit_complex"
        z = as_real(unit_complex, (2,), f"{name}: unit_complex")
        t = as_real(translation, (2,), f"{name}: translation")
        tol = checks.default_atol(z.dtype) if atol is None else float(atol)
        norm = lambda xp, z: xp.sqrt(xp.sum(z * z, axis=-1))  # noqa: E731
        if normalize:
            problem = (lambda xp, z: norm(xp, z) <= tol, f"norm ≤ {tol:g}, cannot be normalised")
        else:
            problem = (lambda xp, z: xp.abs(norm(xp, z) - 1) > tol,
                       f"not of unit norm (beyond {tol:g}; normalize=True scales it)")
        (z,) = checks.check_values((z,), [checks.FINITE, problem], f"{name}: unit_complex")
        (t,) = checks.check_values((t,), [checks.FINITE], f"{name}: translation")
        return cls(z / norm(jnp, z)[..., None] if normalize else z, t)

    @classmethod
    def identity(cls, batch_shape=(), dtype=jnp.float64):
        dtype = default_dtype(dtype)
        z = np.zeros(tuple(batch_shape) + (2,))  # numpy: an eager scatter costs ~0.7 ms
        c = z.copy()
        c[..., 0] = 1.0
        return cls(jnp.asarray(c, dtype), jnp.asarray(z, dtype))

    @jit_classmethod
    def exp(cls, xi):
        """exp(ξ): rotation by ω, translation V(ω) (vx, vy)."""
        xi = cls._tangent(xi, "exp")
        theta, v = xi[..., 0], xi[..., 1:]
        sinc, A = rodrigues_coefficients(theta * theta, ("sinc", "A"))
        c, s = jnp.cos(theta), jnp.sin(theta)
        b = theta * A
        t = jnp.stack([sinc * v[..., 0] - b * v[..., 1], b * v[..., 0] + sinc * v[..., 1]], -1)
        return cls(jnp.stack([c, s], axis=-1), t)

    @classmethod
    def from_matrix(cls, matrix, *, atol=None):
        """From a (..., 3, 3) homogeneous matrix, checked: finite, bottom row (0, 0, 1),
        rotation block orthogonal with det > 0 within ``atol`` (then projected to the circle)."""
        return cls._from_homogeneous(homogeneous_matrix(matrix, 2, "SE2.from_matrix: matrix",
                                                        atol))

    @jit_classmethod
    def _from_homogeneous(cls, M):
        c = 0.5 * (M[..., 0, 0] + M[..., 1, 1])
        s = 0.5 * (M[..., 1, 0] - M[..., 0, 1])
        z = jnp.stack([c, s], axis=-1)
        return cls(z / jnp.linalg.norm(z, axis=-1, keepdims=True), M[..., :2, 2])

    @classmethod
    def sample_uniform(cls, key, batch_shape=(), dtype=jnp.float64):
        """θ uniform on (−π, π], translation uniform in [−1, 1]²."""
        k1, k2 = jax.random.split(key)
        dtype = default_dtype(dtype)
        theta = jax.random.uniform(k1, tuple(batch_shape), dtype, -jnp.pi, jnp.pi)
        t = jax.random.uniform(k2, tuple(batch_shape) + (2,), dtype, -1.0, 1.0)
        return cls.from_rotation_translation(theta, t)

    @jit_method
    def log(self):
        """(ω, vx, vy) (..., 3), ω ∈ (−π, π], v = V(ω)⁻¹ t."""
        theta = jnp.arctan2(self.unit_complex[..., 1], self.unit_complex[..., 0])
        (D,) = rodrigues_coefficients(theta * theta, ("D",))
        v = (_v_inverse(theta, D) @ self.translation[..., None])[..., 0]
        return jnp.concatenate([theta[..., None], v], axis=-1)

    @jit_method
    def as_matrix(self):
        """Homogeneous matrix (..., 3, 3)."""
        c, s = self.unit_complex[..., 0], self.unit_complex[..., 1]
        t = jnp.broadcast_to(self.translation, c.shape + (2,))
        z, o = jnp.zeros_like(c), jnp.ones_like(c)
        rows = [jnp.stack([c, -s, t[..., 0]], -1), jnp.stack([s, c, t[..., 1]], -1),
                jnp.stack([z, z, o], -1)]
        return jnp.stack(rows, axis=-2)

    @jit_method
    def inverse(self):
        c, s = self.unit_complex[..., 0], self.unit_complex[..., 1]
        return type(self)(jnp.stack([c, -s], axis=-1), -_rot2(c, -s, self.translation))

    @jit_method
    def adjoint(self):
        """Ad (..., 3, 3) = [[1, 0, 0], [ty, c, −s], [−tx, s, c]]."""
        c, s = self.unit_complex[..., 0], self.unit_complex[..., 1]
        t = jnp.broadcast_to(self.translation, c.shape + (2,))
        col = jnp.stack([t[..., 1], -t[..., 0]], axis=-1)
        return _assemble(jnp.ones_like(c), col, _mat2(c, -s, s, c))

    @jit_method
    def normalize(self):
        z = self.unit_complex
        return type(self)(z / jnp.linalg.norm(z, axis=-1, keepdims=True), self.translation)

    @jit_method
    def _compose(self, other):
        c1, s1 = self.unit_complex[..., 0], self.unit_complex[..., 1]
        c2, s2 = other.unit_complex[..., 0], other.unit_complex[..., 1]
        z = jnp.stack([c1 * c2 - s1 * s2, c1 * s2 + s1 * c2], axis=-1)
        return type(self)(z, self.translation + _rot2(c1, s1, other.translation))

    @jit_method
    def _act(self, points):
        c, s = self.unit_complex[..., 0], self.unit_complex[..., 1]
        return _rot2(c, s, points) + self.translation

    @jit_staticmethod
    def hat(xi):
        """(ω, vx, vy) → [[0, −ω, vx], [ω, 0, vy], [0, 0, 0]] (..., 3, 3)."""
        xi = as_real(xi, (3,), "SE2.hat: xi")
        w, x, y = xi[..., 0], xi[..., 1], xi[..., 2]
        z = jnp.zeros_like(w)
        return jnp.stack([jnp.stack([z, -w, x], -1), jnp.stack([w, z, y], -1),
                          jnp.stack([z, z, z], -1)], axis=-2)

    @jit_staticmethod
    def vee(X):
        """(..., 3, 3) → (ω, vx, vy)."""
        X = as_real(X, (3, 3), "SE2.vee: X")
        return jnp.stack([0.5 * (X[..., 1, 0] - X[..., 0, 1]), X[..., 0, 2], X[..., 1, 2]], -1)

    @jit_staticmethod
    def ad(xi):
        """ad(ξ) = [[0, 0, 0], [vy, 0, −ω], [−vx, ω, 0]] (..., 3, 3)."""
        xi = as_real(xi, (3,), "SE2.ad: xi")
        w, x, y = xi[..., 0], xi[..., 1], xi[..., 2]
        z = jnp.zeros_like(w)
        return _assemble(z, jnp.stack([y, -x], -1), _mat2(z, -w, w, z))

    @jit_classmethod
    def jacobian_left(cls, xi):
        """J_l(ξ) = Σ ad(ξ)ᵏ/(k+1)! = [[1, 0], [W (vy, −vx)ᵀ, V]] (module docstring)."""
        xi = cls._tangent(xi, "jacobian_left")
        theta, x, y = xi[..., 0], xi[..., 1], xi[..., 2]
        sinc, A, B = rodrigues_coefficients(theta * theta, ("sinc", "A", "B"))
        p = _mat2(A, -theta * B, theta * B, A) @ jnp.stack([y, -x], -1)[..., None]
        return _assemble(jnp.ones_like(theta), p[..., 0], _v_matrix(theta, sinc, A))

    @jit_classmethod
    def jacobian_left_inverse(cls, xi):
        """J_l(ξ)⁻¹ = [[1, 0], [−V⁻¹ p, V⁻¹]]."""
        xi = cls._tangent(xi, "jacobian_left_inverse")
        theta, x, y = xi[..., 0], xi[..., 1], xi[..., 2]
        A, B, D = rodrigues_coefficients(theta * theta, ("A", "B", "D"))
        p = _mat2(A, -theta * B, theta * B, A) @ jnp.stack([y, -x], -1)[..., None]
        Vi = _v_inverse(theta, D)
        return _assemble(jnp.ones_like(theta), -(Vi @ p)[..., 0], Vi)
