"""Centroidal quantities: centre of mass, its Jacobian, the centroidal momentum and matrix.

World-aligned coordinates at the centre of mass c (Pinocchio's ``ccrba`` convention), linear
first: h_g = (Σ mᵢ ċᵢ, Σ (cᵢ − c) × mᵢ ċᵢ + Rᵢ 𝕀ᵢ Rᵢᵀ ωᵢ) (6,), with cᵢ, ċᵢ the bodies' centres
of mass and their velocities and ωᵢ their angular velocities in world axes. Rates come from
the forward kinematics differentiated along the motion, t ↦ q ⊕ t·v (`configuration.integrate`):
ċᵢ and Ṙᵢ = [ωᵢ]× Rᵢ exactly, so every quantity holds for free and spherical joints, and

    A_g(q) = ∂h_g/∂v (6, nv) (h_g is linear in v),   Ȧ_g(q, v) = d/dt A_g(q ⊕ t v)|₀,
    J_c(q) = ∂c/∂v (3, nv) (tangent coordinates).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from lietorch_cartan.kinematics.forward import body_poses
from lietorch_cartan._internal.small import cross, matmul, matvec, transpose
from lietorch_cartan.models import configuration
from lietorch_cartan.models.model import Model, check_vector, state_dtype


def _body_centres(model: Model, q):
    """World rotations (nb, 3, 3) and centres of mass (nb, 3) at q (nq,)."""
    rot, pos = body_poses(model, q, "so3")
    return rot, pos + matvec(rot, model.com.astype(pos.dtype))


def _along(model: Model, q, v, f):
    """(f(q), d/dt f(q ⊕ t v) at t = 0)."""
    zero = jnp.zeros((model.nv,), v.dtype)
    return jax.jvp(lambda t: f(configuration.integrate(model, q, t)), (zero,), (v,))


def _state(model: Model, q, v):
    q = check_vector(model, q, "q", model.nq)
    v = check_vector(model, v, "v")
    dtype = state_dtype(model, q, v)
    return q.astype(dtype), v.astype(dtype)


@jax.jit
def center_of_mass(model: Model, q):
    """c (3,): the centre of mass of the whole tree in world coordinates at q (nq,)."""
    q = check_vector(model, q, "q", model.nq)
    _, c = _body_centres(model, q)
    m = model.mass.astype(c.dtype)
    return m @ c / jnp.sum(m)


@jax.jit
def center_of_mass_jacobian(model: Model, q):
    """J_c (3, nv) with ċ = J_c v (tangent coordinates)."""
    q = check_vector(model, q, "q", model.nq)
    zero = jnp.zeros((model.nv,), q.dtype if jnp.issubdtype(q.dtype, jnp.floating)
                     else model.dtype)
    return jax.jacfwd(lambda d: center_of_mass(model, configuration.integrate(model, q, d)))(zero)


@jax.jit
def centroidal_momentum(model: Model, q, v):
    """h_g (6,) (linear, angular about the centre of mass; world axes) at (q (nq,), v (nv,))."""
    q, v = _state(model, q, v)
    (rot, c), (rot_dot, c_dot) = _along(model, q, v, lambda x: _body_centres(model, x))
    m = model.mass.astype(v.dtype)
    spin = matmul(rot_dot, transpose(rot))  # [ω]×
    omega = jnp.stack([spin[:, 2, 1], spin[:, 0, 2], spin[:, 1, 0]], -1)
    inertia = matmul(rot, matmul(model.inertia.astype(v.dtype), transpose(rot)))
    com = m @ c / jnp.sum(m)
    linear = m[:, None] * c_dot
    angular = cross(c - com, linear) + matvec(inertia, omega)
    return jnp.concatenate([jnp.sum(linear, 0), jnp.sum(angular, 0)])


@jax.jit
def centroidal_momentum_matrix(model: Model, q):
    """A_g (6, nv) with h_g = A_g v (Pinocchio's ``ccrba``)."""
    q = check_vector(model, q, "q", model.nq)
    dtype = state_dtype(model, q)
    return jax.jacfwd(lambda v: centroidal_momentum(model, q, v))(jnp.zeros((model.nv,), dtype))


@jax.jit
def centroidal_momentum_matrix_rate(model: Model, q, v):
    """Ȧ_g (6, nv) at (q, v) (Pinocchio's ``computeCentroidalMomentumTimeVariation`` dAg)."""
    q, v = _state(model, q, v)
    return _along(model, q, v, lambda x: centroidal_momentum_matrix(model, x))[1]
