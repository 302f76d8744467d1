"""Kinetic and potential energy of a kinematic tree.

T = ½ Σᵢ (mᵢ |v_CM(i)|² + ⟨Ξ(i), 𝕀ᵢ Ξ(i)⟩) with v_CM(i) = [Ξ(i), X_CM(i)] + v_O(i) (Colón
Lemma 3, eq. 14) from the Cartan connections; U = −Σᵢ mᵢ ⟨g, c_world(i)⟩.
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp

from lietorch_cartan.dynamics.rnea import DEFAULT_GRAVITY, gravity_vector
from lietorch_cartan.kinematics.cartan import cartan_connections
from lietorch_cartan.kinematics.forward import body_poses
from lietorch_cartan._internal.small import matvec
from lietorch_cartan.models.model import Model, check_vector


@functools.partial(jax.jit, static_argnames=("representation",))
def kinetic_energy(model: Model, q, qd, representation: str = "so3"):
    """T(q, q̇) (scalar) = ½ q̇ᵀ M(q) q̇."""
    qd = check_vector(model, qd, "qd")
    conn = cartan_connections(model, q, qd, jnp.zeros_like(qd), representation)
    dtype = conn.xi.dtype
    v_cm = conn.point_velocity(model.com.astype(dtype))
    spin = jnp.sum(conn.xi * matvec(model.inertia.astype(dtype), conn.xi), -1)
    return 0.5 * jnp.sum(model.mass.astype(dtype) * jnp.sum(v_cm * v_cm, -1) + spin)


@jax.jit
def potential_energy(model: Model, q, gravity=DEFAULT_GRAVITY):
    """U(q) (scalar) = −Σ m ⟨g, c⟩: zero with every centre of mass at the world origin."""
    rot_w, pos_w = body_poses(model, q, "so3")
    dtype = pos_w.dtype
    c = pos_w + matvec(rot_w, model.com.astype(dtype))
    return -jnp.sum(model.mass.astype(dtype) * (c @ gravity_vector(gravity, dtype)))
