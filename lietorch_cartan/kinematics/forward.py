"""Forward kinematics (poses of bodies and frames) and frame Jacobians.

Poses are world ← body rigid motions G = (R, p). Velocities are named as in the design
notes: ``"spatial"`` Ġ G⁻¹ = (ω, ṗ − ω × p), ``"body"`` G⁻¹ Ġ = (Rᵀω, Rᵀṗ), and
``"world_aligned"`` (ω, ṗ) (Pinocchio's LOCAL_WORLD_ALIGNED: the frame origin's velocity in
world axes); tangent vectors angular first, (ω, v).
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp

from lietorch_cartan.groups import SE3, SO3
from lietorch_cartan.kinematics._representation import get_representation
from lietorch_cartan.kinematics.cartan import joint_geometry, motion_subspace
from lietorch_cartan._internal.small import cross, matvec
from lietorch_cartan._internal.sweep import outward, pad
from lietorch_cartan.models.model import Model, check_vector, state_dtype

VELOCITIES = ("spatial", "body", "world_aligned")


@functools.partial(jax.jit, static_argnames=("representation",))
def body_poses(model: Model, q, representation: str = "so3"):
    """World rotations ((nb, 3, 3) matrices for so3, (nb, 4) quaternions for su2) and
    positions (nb, 3) of the body (joint) frames: G_i = G_parent · X_parent,i(q_i)."""
    rep = get_representation(representation)
    q = check_vector(model, q, "q", model.nq)
    top = model.topology
    dtype = state_dtype(model, q)
    rotation, translation = joint_geometry(model, q, rep)  # multi-DoF joints on their chart
    identity = rep.identity(dtype)

    def step(parent, x):
        rot_p, pos_p = parent
        R, P = x
        return rep.compose(rot_p, R), pos_p + rep.act(rot_p, P)

    return outward(top, step, (identity, jnp.zeros(3, dtype)),
                   (pad(rotation, identity), pad(translation, 0.0)))


@jax.jit
def forward_kinematics(model: Model, q) -> SE3:
    """World poses of all bodies at q (nq,): an SE3 with batch shape (nb,) (unit quaternion
    composition along the tree)."""
    quat, pos = body_poses(model, q, "su2")
    return SE3(SO3(quat), pos)


def _frame(model: Model, name: str):
    """(body index, placement quaternion, placement translation) of a named frame: a body,
    a joint (its body frame), the root, or one of ``topology.frame_names``."""
    top = model.topology
    if name in top.frame_names:
        k = top.frame_names.index(name)
        return top.frame_bodies[k], model.frame_rotation[k], model.frame_translation[k]
    body = top.body_index(name)
    dtype = model.dtype
    return body, jnp.asarray([1.0, 0.0, 0.0, 0.0], dtype), jnp.zeros(3, dtype)


@functools.partial(jax.jit, static_argnames=("frame",))
def frame_pose(model: Model, q, frame: str) -> SE3:
    """World pose (an SE3) of the named frame (body, joint, root or extra frame) at q."""
    body, rot, trans = _frame(model, frame)
    dtype = state_dtype(model, q)
    placement = SE3(SO3(rot.astype(dtype)), trans.astype(dtype))
    if body < 0:
        return placement
    return forward_kinematics(model, q)[body] @ placement


@jax.jit
def frame_poses(model: Model, q) -> SE3:
    """World poses of all extra frames (``topology.frame_names``) at q: an SE3 (nf,)."""
    top = model.topology
    dtype = state_dtype(model, q)
    quat, pos = body_poses(model, q, "su2")
    bodies = jnp.asarray(top.frame_bodies, dtype=jnp.int32)
    on_body = (bodies >= 0)[:, None]
    carrier = SE3(SO3(jnp.where(on_body, quat[bodies], jnp.asarray([1.0, 0.0, 0.0, 0.0], dtype))),
                  jnp.where(on_body, pos[bodies], 0.0))
    return carrier @ SE3(SO3(model.frame_rotation.astype(dtype)),
                         model.frame_translation.astype(dtype))


def _world_subspaces(model: Model, act, rotation, pos_w):
    """(u, p × u) / (0, u) (nb, 6) of the bodies' joint axes rotated by ``act(rotation, ·)``."""
    s_ang, s_lin = motion_subspace(model, pos_w.dtype)
    u_ang, u_lin = act(rotation, s_ang), act(rotation, s_lin)
    return jnp.concatenate([u_ang, cross(pos_w, u_ang) + u_lin], axis=-1)


def _subspaces_and_poses(model: Model, q):
    """(spatial motion subspaces (nb, 6), body quaternions (nb, 4), positions (nb, 3)) from
    one quaternion sweep (measured ~4× faster than the matrix one under vmap on CPU)."""
    quat, pos_w = body_poses(model, q, "su2")
    return _world_subspaces(model, get_representation("su2").act, quat, pos_w), quat, pos_w


@jax.jit
def spatial_motion_subspaces(model: Model, q):
    """Joint motion subspaces in world coordinates, spatial convention (nb, 6): (u, p × u)
    for a rotation about the world axis u through the body origin p, (0, u) for a slide
    (the rotation-matrix sweep the CRBA is built on; `frame_jacobian` takes the quaternion
    sweep, ~4× faster under vmap, which rounds differently)."""
    return _world_subspaces(model, matvec, *body_poses(model, q, "so3"))


@functools.partial(jax.jit, static_argnames=("frame", "velocity"))
def frame_jacobian(model: Model, q, frame: str, velocity: str = "spatial"):
    """(6, nv) Jacobian J with (ω, v) = J q̇ for the named frame; ``velocity`` one of
    ``"spatial"`` (Ġ G⁻¹), ``"body"`` (G⁻¹ Ġ) or ``"world_aligned"`` (ω, ṗ)."""
    if velocity not in VELOCITIES:
        raise ValueError(f"velocity must be one of {VELOCITIES}, got {velocity!r}")
    body, rot, trans = _frame(model, frame)
    S, quat, pos = _subspaces_and_poses(model, q)
    if body < 0:
        return jnp.zeros((6, model.nv), S.dtype)
    J = (S * jnp.asarray(model.topology.support[:, body], S.dtype)[:, None]).T
    if velocity == "spatial":
        return J
    pose = SE3(SO3(quat[body]), pos[body]) @ SE3(SO3(rot.astype(S.dtype)), trans.astype(S.dtype))
    w, v = J[:3], J[3:] + cross(J[:3].T, pose.translation).T  # ṗ = v + ω × p
    if velocity == "world_aligned":
        return jnp.concatenate([w, v])
    Rt = pose.rotation.as_matrix().T
    return jnp.concatenate([Rt @ w, Rt @ v])
