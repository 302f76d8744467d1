"""SE(3): rigid motions (R, t) with R an SO3 (unit quaternion) and t ∈ ℝ³.

Tangent vectors ξ = (ω, v), angular first (Selig's screws): hat(ξ) = [[ω×, v], [0, 0]],
``SE3.exp(ξ).as_matrix() == expm(hat(ξ))``, ad(ξ) = [[Ω, 0], [V, Ω]] (Selig eq. 4),
Ad(R, t) = [[R, 0], [t× R, R]]. ``log`` folds the rotation (θ ∈ [0, π]).

Construction: ``SE3(rotation, t)`` takes an ``SO3`` (build it with the checked
``SO3.from_quaternion`` / ``SO3.from_matrix`` when the data come from outside);
``SE3.from_matrix`` checks the whole homogeneous matrix (see ``checks``).
"""

from __future__ import annotations

from typing import ClassVar

import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from . import _quaternion as Q
from . import checks
from lietorch_cartan._internal.small import matmul
from lietorch_cartan._internal.series import Angle, closed_forms, half_angle, rodrigues_coefficients
from .base import (
    LieGroup,
    as_real,
    default_dtype,
    hat3,
    jit_classmethod,
    jit_method,
    jit_staticmethod,
    pack,
    unpack,
    vee3,
)
from .so3 import SO3, rotation_problems, so3_jacobian_left_inverse


def _blocks(a, b, c, d):
    """[[a, b], [c, d]] from (..., 3, 3) blocks."""
    return jnp.concatenate(
        [jnp.concatenate([a, b], axis=-1), jnp.concatenate([c, d], axis=-1)], axis=-2
    )


def _translation_part(omega, v, w, k, ang):
    """J_l(ω) v = v + A ω×v + B ω×(ω×v) on component tuples, from w = cos(θ/2), k = sin(θ/2)/θ."""
    forms = closed_forms(ang, w, k)
    A, B = forms["A"](), forms["B"]()
    wxv = Q.cross_c(omega, v)
    wwxv = Q.cross_c(omega, wxv)
    return tuple(vi + A * a + B * b for vi, a, b in zip(v, wxv, wwxv))


def se3_q_matrix(omega, v):
    """Barfoot's Q(ω, v): the lower-left block of J_l(ξ) for ξ = (ω, v). (..., 3, 3)."""
    t2 = jnp.sum(omega * omega, axis=-1)
    B, C2, C3 = rodrigues_coefficients(t2, ("B", "C2", "C3"))
    W, V = hat3(omega), hat3(v)
    WV, VW = matmul(W, V), matmul(V, W)
    WVW = matmul(WV, W)
    e = lambda x: x[..., None, None]  # noqa: E731
    return (
        0.5 * V
        + e(B) * (WV + VW + WVW)
        + e(C2) * (matmul(W, WV) + matmul(VW, W) - 3.0 * WVW)
        + e(C3) * (matmul(WVW, W) + matmul(W, WVW))
    )


def se3_log(wxyz, t, fold: bool):
    """(ω, v) with ω = log q (folded to θ ≤ π or not) and v = J_l(ω)⁻¹ t (..., 6)."""
    omega, scale, w, n2 = Q.qlog_c(unpack(wxyz), fold=fold)
    t = unpack(t)
    # D = (1 − (θ/2)cot(θ/2))/θ² with (θ/2)cot(θ/2) = scale·w/2 (scale = θ/|v|)
    ang = Angle(scale * scale * n2)
    D = ang.pick("D", (1.0 - 0.5 * scale * w) / ang.theta2)
    wxt = Q.cross_c(omega, t)
    wwxt = Q.cross_c(omega, wxt)
    v = tuple(ti - 0.5 * a + D * b for ti, a, b in zip(t, wxt, wwxt))
    return pack(*omega, *v)


def homogeneous_matrix(matrix, d: int, name: str, atol):
    """A checked (..., d+1, d+1) homogeneous matrix: finite, bottom row (0, …, 0, 1) and a
    rotation block (``so3.rotation_problems``, any d) within ``atol``."""
    M = as_real(matrix, (d + 1, d + 1), name)
    tol = checks.default_atol(M.dtype) if atol is None else float(atol)
    last = np.eye(d + 1)[-1]

    def bottom(xp, M):
        return xp.max(xp.abs(M[..., d, :] - last.astype(M.dtype)), axis=-1) > tol

    rotation = [(lambda xp, M, bad=bad: bad(xp, M[..., :d, :d]), what)
                for bad, what in rotation_problems(tol, d)[1:]]
    finite = (lambda xp, M: ~xp.all(xp.isfinite(M), axis=(-2, -1)), checks.FINITE[1])
    row = f"bottom row is not {tuple(int(v) for v in last)} (beyond {tol:g})"
    (M,) = checks.check_values((M,), [finite, (bottom, row), *rotation], name)
    return M


class SE3(LieGroup):
    """Rigid motions x ↦ R x + t; ``rotation``: SO3, ``translation``: (..., 3)."""

    rotation: SO3
    translation: Float[Array, "*batch 3"]
    tangent_dim: ClassVar[int] = 6
    point_shape: ClassVar[tuple[int, ...]] = (3,)

    def __init__(self, rotation: SO3, translation):
        if not isinstance(rotation, SO3):
            raise TypeError(f"SE3.rotation: expected an SO3, got {type(rotation).__name__}")
        self.rotation = rotation
        self.translation = as_real(translation, (3,), "SE3.translation")

    @classmethod
    def from_rotation_translation(cls, rotation: SO3, translation):
        return cls(rotation, translation)

    @classmethod
    def identity(cls, batch_shape=(), dtype=jnp.float64):
        dtype = default_dtype(dtype)
        return cls(SO3.identity(batch_shape, dtype), jnp.zeros(tuple(batch_shape) + (3,), dtype))

    @jit_classmethod
    def exp(cls, xi):
        """exp(ξ), ξ = (ω, v): R = exp(ω), t = J_l(ω) v (Selig §3 / Rodrigues)."""
        xi = unpack(cls._tangent(xi, "exp"))
        omega, v = xi[:3], xi[3:]
        ang, w, k = half_angle(omega[0] ** 2 + omega[1] ** 2 + omega[2] ** 2)
        q = (w, k * omega[0], k * omega[1], k * omega[2])
        return cls(SO3(pack(*q)), pack(*_translation_part(omega, v, w, k, ang)))

    @classmethod
    def from_matrix(cls, matrix, *, atol=None):
        """From a (..., 4, 4) homogeneous matrix, checked: finite, bottom row (0, 0, 0, 1),
        rotation block orthogonal with det > 0, within ``atol`` (``checks.default_atol``)."""
        return cls._from_homogeneous(homogeneous_matrix(matrix, 3, "SE3.from_matrix: matrix",
                                                        atol))

    @jit_classmethod
    def _from_homogeneous(cls, M):
        return cls(SO3(Q.matrix_to_quat(M[..., :3, :3])), M[..., :3, 3])

    @classmethod
    def sample_uniform(cls, key, batch_shape=(), dtype=jnp.float64):
        """Haar-uniform rotation, translation uniform in [−1, 1]³."""
        k1, k2 = jax.random.split(key)
        dtype = default_dtype(dtype)
        t = jax.random.uniform(k2, tuple(batch_shape) + (3,), dtype, -1.0, 1.0)
        return cls(SO3.sample_uniform(k1, batch_shape, dtype), t)

    @jit_method
    def log(self):
        """ξ = (ω, v) (..., 6): ω = log R (θ ∈ [0, π]), v = J_l(ω)⁻¹ t."""
        return se3_log(self.rotation.wxyz, self.translation, fold=True)

    @jit_method
    def as_matrix(self):
        """Homogeneous matrix (..., 4, 4)."""
        R = self.rotation.as_matrix()
        t = jnp.broadcast_to(self.translation, R.shape[:-2] + (3,))
        top = jnp.concatenate([R, t[..., None]], axis=-1)
        last = jnp.asarray([0.0, 0.0, 0.0, 1.0], R.dtype)
        bottom = jnp.broadcast_to(last, top.shape[:-2] + (1, 4))
        return jnp.concatenate([top, bottom], axis=-2)

    @jit_method
    def inverse(self):
        w, x, y, z = unpack(self.rotation.wxyz)
        qc = (w, -x, -y, -z)
        t = Q.qrotate_c(qc, unpack(self.translation))
        return type(self)(SO3(pack(*qc)), pack(*(-ti for ti in t)))

    @jit_method
    def adjoint(self):
        """Ad (..., 6, 6) = [[R, 0], [t× R, R]] in (ω, v) order."""
        R = self.rotation.as_matrix()
        TR = jnp.matmul(hat3(self.translation), R, precision=jax.lax.Precision.HIGHEST)
        return _blocks(R, jnp.zeros_like(TR), TR, jnp.broadcast_to(R, TR.shape))

    @jit_method
    def adjoint_action(self, xi):
        """Ad(g) ξ = (Rω, t × Rω + Rv) (..., 6), without forming the 6×6 matrix."""
        xi = unpack(self._tangent(xi, "adjoint_action"))
        q = unpack(self.rotation.wxyz)
        w = Q.qrotate_c(q, xi[:3])
        v = Q.qrotate_c(q, xi[3:])
        tw = Q.cross_c(unpack(self.translation), w)
        return pack(*w, *(a + b for a, b in zip(tw, v)))

    @jit_method
    def normalize(self):
        return type(self)(self.rotation.normalize(), self.translation)

    @jit_method
    def _compose(self, other):
        q1 = unpack(self.rotation.wxyz)
        t = Q.qrotate_c(q1, unpack(other.translation))
        t = tuple(a + b for a, b in zip(unpack(self.translation), t))
        return type(self)(SO3(pack(*Q.qmul_c(q1, unpack(other.rotation.wxyz)))), pack(*t))

    @jit_method
    def _act(self, points):
        p = Q.qrotate_c(unpack(self.rotation.wxyz), unpack(points))
        return pack(*(a + b for a, b in zip(p, unpack(self.translation))))

    @jit_staticmethod
    def hat(xi):
        """(ω, v) (..., 6) → [[ω×, v], [0, 0]] (..., 4, 4)."""
        xi = as_real(xi, (6,), "SE3.hat: xi")
        top = jnp.concatenate([hat3(xi[..., :3]), xi[..., 3:, None]], axis=-1)
        return jnp.concatenate([top, jnp.zeros_like(top[..., :1, :])], axis=-2)

    @jit_staticmethod
    def vee(X):
        """(..., 4, 4) → (ω, v) (..., 6)."""
        X = as_real(X, (4, 4), "SE3.vee: X")
        return jnp.concatenate([vee3(X[..., :3, :3]), X[..., :3, 3]], axis=-1)

    @jit_staticmethod
    def ad(xi):
        """ad(ξ) = [[Ω, 0], [V, Ω]] (..., 6, 6) (Selig eq. 4)."""
        xi = as_real(xi, (6,), "SE3.ad: xi")
        W, V = hat3(xi[..., :3]), hat3(xi[..., 3:])
        return _blocks(W, jnp.zeros_like(W), V, W)

    @jit_classmethod
    def jacobian_left(cls, xi):
        """J_l(ξ) = Σ ad(ξ)ᵏ/(k+1)! = [[J, 0], [Q, J]] (Barfoot's Q, (ω, v) order)."""
        xi = cls._tangent(xi, "jacobian_left")
        omega, v = xi[..., :3], xi[..., 3:]
        J = SO3.jacobian_left(omega)
        return _blocks(J, jnp.zeros_like(J), se3_q_matrix(omega, v), J)

    @jit_classmethod
    def jacobian_left_inverse(cls, xi):
        """J_l(ξ)⁻¹ = [[J⁻¹, 0], [−J⁻¹ Q J⁻¹, J⁻¹]]."""
        xi = cls._tangent(xi, "jacobian_left_inverse")
        omega, v = xi[..., :3], xi[..., 3:]
        Ji = so3_jacobian_left_inverse(omega)
        return _blocks(Ji, jnp.zeros_like(Ji), -matmul(matmul(Ji, se3_q_matrix(omega, v)), Ji), Ji)
