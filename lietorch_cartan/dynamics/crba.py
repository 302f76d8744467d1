"""Joint-space mass matrix by the composite rigid body algorithm, gravity torques, Coriolis.

Everything is expressed in world coordinates (as Pinocchio's CRBA does), where the
transforms between bodies are the identity and the composite rigid body of a subtree is the
plain sum of its bodies' inertial parameters (mass m, first moment h = m c, rotational inertia
about the world origin I_O): with the static support mask, one product. Spatial inertias are
6×6 in (ω, v) order about the world origin, [[I_O, ĥ], [−ĥ, m 1]], and S_j (nb, 6) are the
spatial motion subspaces of the joints (``kinematics.spatial_motion_subspaces``):

    M_ij = S_iᵀ I^c_j S_j   for i an ancestor of j (or i = j), M_ji = M_ij, else 0
    g_j  = −S_jᵀ (h^c_j × g, m^c_j g)   (the gravity wrench on the subtree of j, about O)
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from lietorch_cartan.dynamics.rnea import DEFAULT_GRAVITY, gravity_vector
from lietorch_cartan.groups.base import hat3
from lietorch_cartan.kinematics.forward import body_poses, spatial_motion_subspaces
from lietorch_cartan._internal.small import (HIGHEST, cross, full_matmul, matmul, matvec,
                                           transpose)
from lietorch_cartan.models.model import Model, check_vector, state_dtype


def world_inertial_parameters(model: Model, q):
    """Per body, in world coordinates: mass (nb,), first moment m c (nb, 3) and rotational
    inertia about the world origin (nb, 3, 3)."""
    rot_w, pos_w = body_poses(model, q, "so3")
    dtype = pos_w.dtype
    m = model.mass.astype(dtype)
    c = pos_w + matvec(rot_w, model.com.astype(dtype))
    i_c = matmul(rot_w, matmul(model.inertia.astype(dtype), transpose(rot_w)))
    i_o = i_c - m[:, None, None] * matmul(hat3(c), hat3(c))
    return m, m[:, None] * c, i_o


@jax.jit
def composite_inertial_parameters(model: Model, q):
    """Subtree sums of ``world_inertial_parameters``: the composite rigid bodies."""
    support = jnp.asarray(model.topology.support)
    m, h, i_o = world_inertial_parameters(model, q)
    s = support.astype(m.dtype)
    return (full_matmul(s, m), full_matmul(s, h),  # full precision: TF32 on GPUs otherwise
            jnp.einsum("jk,kab->jab", s, i_o, precision=HIGHEST))


def spatial_inertia(m, h, i_o):
    """(..., 6, 6) spatial inertia [[I_O, ĥ], [−ĥ, m 1]] ((ω, v) order) from mass (...,),
    first moment h = m c (..., 3) and rotational inertia about the origin I_O (..., 3, 3)."""
    H = hat3(h)
    eye = jnp.eye(3, dtype=H.dtype) * m[..., None, None]
    return jnp.concatenate([jnp.concatenate([i_o, H], -1), jnp.concatenate([-H, eye], -1)], -2)


@jax.jit
def mass_matrix(model: Model, q):
    """M(q) (nv, nv), symmetric positive definite, by the composite rigid body algorithm."""
    q = check_vector(model, q, "q", model.nq)
    S = spatial_motion_subspaces(model, q)
    F = matvec(spatial_inertia(*composite_inertial_parameters(model, q)), S)
    upper = jnp.where(jnp.asarray(model.topology.support),
                      full_matmul(S, F.T), 0.0)
    return upper + upper.T - jnp.diag(jnp.diag(upper))


@jax.jit
def gravity_torques(model: Model, q, gravity=DEFAULT_GRAVITY):
    """g(q) (nv,): the joint forces holding the robot still against ``gravity`` (3,), from
    the composite masses and centres of mass (independent of the RNEA)."""
    q = check_vector(model, q, "q", model.nq)
    S = spatial_motion_subspaces(model, q)
    g = gravity_vector(gravity, S.dtype)
    m, h, _ = composite_inertial_parameters(model, q)
    wrench = jnp.concatenate([cross(h, g), m[:, None] * g], axis=-1)
    return -jnp.sum(S * wrench, axis=-1)


@jax.jit
def coriolis_matrix(model: Model, q, qd):
    """C(q, q̇) (nv, nv) from the Christoffel symbols of M (forward-mode derivatives of the
    CRBA): C_ij = ½ Σ_k (∂_k M_ij + ∂_j M_ik − ∂_i M_jk) q̇_k; then Ṁ − 2C is skew and
    C q̇ = h(q, q̇) − g(q)."""
    if model.topology.multi_dof:
        raise ValueError("coriolis_matrix: models with free or spherical joints are not "
                         "supported (∂M/∂q is not a tangent derivative there); use "
                         "dynamics.bias_forces for C(q, q̇) q̇ + g(q)")
    q = check_vector(model, q, "q", model.nq)
    qd = check_vector(model, qd, "qd").astype(state_dtype(model, q, qd))
    dM = jax.jacfwd(lambda x: mass_matrix(model, x))(q.astype(qd.dtype))  # [i, j, k] = ∂_k M_ij
    mdot = dM @ qd
    return 0.5 * (mdot + jnp.einsum("ikj,k->ij", dM, qd) - jnp.einsum("jki,k->ij", dM, qd))
