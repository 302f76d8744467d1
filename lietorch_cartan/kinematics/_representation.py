"""The two representations of the rotation group that the recursions run in (private).

Colón's recursions (Theorem 1, Lemmas 3, 5, 6, Theorems 2, 3) are written once, against
this small interface; a representation says how a relative rotation R(i−1) is built and how
it and the Lie bracket act on 3-vectors:

* ``"so3"``: R(i−1) ∈ SO(3) is a 3×3 rotation matrix, vectors x ∈ ℝ³ ≅ so(3), the
  adjoint action is R x and the bracket [X, Y] is the matrix [x]× acting on y.
* ``"su2"``: R(i−1) ∈ SU(2) is a unit quaternion S (the matrix w I + 2 q·σ̄), vectors are the
  coordinates of X = x·σ̄ ∈ su(2) in the normalised Pauli basis, the adjoint action
  X ↦ S X S⁻¹ is the quaternion sandwich, and [X, Y] the su(2) bracket, computed as the
  commutator of pure quaternions (x·σ̄ ↔ (0, x)/2, so [X, Y] ↔ ((0,x)(0,y) − (0,y)(0,x))/4
  = (0, x × y)/2 ↔ x × y).

``act(R, x)`` maps coordinates of S(i) to S(i−1) (R x, S X S⁻¹), ``act_inv`` back
(Rᵀ x, S⁻¹ X S: Colón's R(i−1)⁻¹ Ξ(i−1) R(i−1)).
"""

from __future__ import annotations

import jax.numpy as jnp

from lietorch_cartan.groups import SO3, SU2
from lietorch_cartan.groups import _quaternion as Q
from lietorch_cartan.groups.base import hat3
from lietorch_cartan._internal.small import matmul, matvec, rmatvec


class SO3Representation:
    name = "so3"

    @staticmethod
    def identity(dtype):
        return jnp.eye(3, dtype=dtype)

    @staticmethod
    def from_quaternion(wxyz):
        return SO3(wxyz).as_matrix()

    @staticmethod
    def axis_angle(axis, angle):
        """Rotation by ``angle`` (...,) about the unit ``axis`` (..., 3): Rodrigues'
        I + sin θ [a]× + (1 − cos θ) [a]×² (..., 3, 3)."""
        A = hat3(axis)
        s, c = jnp.sin(angle)[..., None, None], jnp.cos(angle)[..., None, None]
        return jnp.eye(3, dtype=A.dtype) + s * A + (1.0 - c) * matmul(A, A)

    @staticmethod
    def compose(a, b):
        return matmul(a, b)

    @staticmethod
    def act(R, x):
        return matvec(R, x)

    @staticmethod
    def act_inv(R, x):
        return rmatvec(R, x)

    @staticmethod
    def bracket(x, y):
        return matvec(hat3(x), y)

    @staticmethod
    def to_matrix(R):
        return R


class SU2Representation:
    name = "su2"

    @staticmethod
    def identity(dtype):
        return jnp.asarray([1.0, 0.0, 0.0, 0.0], dtype)

    @staticmethod
    def from_quaternion(wxyz):
        return wxyz

    @staticmethod
    def axis_angle(axis, angle):
        """exp(θ a·σ̄) for a unit ``axis`` (..., 3), ``angle`` (...,): (cos θ/2, sin θ/2 a)."""
        half = 0.5 * angle[..., None]
        return jnp.concatenate([jnp.cos(half), jnp.sin(half) * axis], axis=-1)

    @staticmethod
    def compose(a, b):
        return (SU2(a) @ SU2(b)).wxyz

    @staticmethod
    def act(S, x):
        """S X S⁻¹ by the sandwich S (0, x) S̄ (Hamilton products)."""
        return _vector(Q.qmul(Q.qmul(S, _pure(x)), Q.qconj(S)))

    @staticmethod
    def act_inv(S, x):
        """S⁻¹ X S = S̄ (0, x) S."""
        return _vector(Q.qmul(Q.qmul(Q.qconj(S), _pure(x)), S))

    @staticmethod
    def bracket(x, y):
        """[X, Y] in su(2) as the quaternion commutator (see the module docstring)."""
        X, Y = _pure(x), _pure(y)
        return 0.5 * _vector(Q.qmul(X, Y) - Q.qmul(Y, X))

    @staticmethod
    def to_matrix(S):
        return SU2(S).to_so3().as_matrix()


def _pure(x):
    return jnp.concatenate([jnp.zeros_like(x[..., :1]), x], axis=-1)


def _vector(q):
    return q[..., 1:]


REPRESENTATIONS = {"so3": SO3Representation, "su2": SU2Representation}


def get_representation(name: str):
    """The representation object for ``"so3"`` or ``"su2"`` (ValueError otherwise)."""
    try:
        return REPRESENTATIONS[name]
    except (KeyError, TypeError):
        raise ValueError(f"representation must be one of {tuple(REPRESENTATIONS)}, "
                         f"got {name!r}") from None
