"""Joint states of a kinematic-tree model from the link motions of the marker pipeline.

The marker fit of Lasenby et al. §3 (eq. 48, ``fit_link_motion``) gives per body k the rotor
R_k and the joint location t_k; with the marker offsets e_p in the body's joint-frame axes
(as ``synthetic.leg_marker_chain`` has them) R_k is the world orientation of the joint frame
and t_k its origin. For a `lietorch_cartan.models.Model` whose joint units
(`Topology.joint_units`) move these bodies one each, in order, the joint coordinates follow
from the relative motion of each body and its parent (the placement (P, p) of the joint in
the parent frame, the joint axis n):

* revolute: P̃ R̃_parent R_child = exp(−I n θ/2), θ = 2 atan2(n · vec, w) of its quaternion
  (the twist about n: exact for a rotation about n, else the rotation about n nearest to it,
  maximising ⟨q, exp⟩ over θ);
* prismatic: θ = n · P^T (R_parent^T (t_child − t_parent) − p);
* spherical: q = P̃ R̃_parent R_child as a quaternion (w, x, y, z), MuJoCo's ball qpos
  (`lietorch_cartan.models.configuration`).

Derivatives by ``differentiate`` (eq. 55 or Savitzky–Golay, the pipeline's step 3) of the
angles and displacements and of the quaternion's components (sign-continuous in time); the
child-frame angular velocity and its rate from the quaternion q and its derivatives (exact for
any non-vanishing scaled path q = s u, |u| = 1: u̇ = ½ u ⊗ (0, ω), and vec(ū̇ ⊗ u̇) = 0):

    ω = 2 vec(q̄ ⊗ q̇) / |q|²,    ω̇ = 2 [vec(q̄ ⊗ q̈) − (q · q̇) ω] / |q|².

``dynamics.rnea(model, q, v, a)`` of the result gives the joint forces (the spherical
joint's: the moment of the parent on the child about the joint centre in the child frame).
"""

from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp

from lietorch_cartan.ga.g3 import Rotor
from lietorch_cartan.groups import _quaternion as Q
from lietorch_cartan.models.model import Model

from .inverse_dynamics import differentiate, unwrap_rotors


class JointStates(NamedTuple):
    """Joint coordinates, velocities and accelerations over time (the model's conventions)."""

    q: jnp.ndarray  # (T, nq)
    v: jnp.ndarray  # (T, nv)
    a: jnp.ndarray  # (T, nv)


def _parent_units(model: Model):
    """Per joint unit: the unit whose real body is the parent of its first body (-1: the
    world)."""
    top = model.topology
    unit_of = {vs.stop - 1: k for k, (_, _, vs, _) in enumerate(top.joint_units)}
    return [unit_of.get(top.parents[vs.start], -1) for _, _, vs, _ in top.joint_units]


def _angular_rates(quat, quat_dot, quat_ddot):
    """(ω, ω̇) (T, 3) in the moving frame from q, q̇, q̈ (T, 4) (module docstring)."""
    conj = Q.qconj(quat)
    n2 = jnp.sum(quat * quat, -1, keepdims=True)
    omega = 2.0 * Q.qmul(conj, quat_dot)[:, 1:] / n2
    s_dot = jnp.sum(quat * quat_dot, -1, keepdims=True)
    omega_dot = 2.0 * (Q.qmul(conj, quat_ddot)[:, 1:] - s_dot * omega) / n2
    return omega, omega_dot


def joint_states(model: Model, rotors: Rotor, positions, dt, method: str = "savgol",
                 window_length: int = 9, polyorder: int = 3) -> JointStates:
    """(q, v, a) of ``model`` from its bodies' motions (module docstring).

    rotors: batch (nb, T), the world orientations R_k of the bodies moved by the model's
    joint units, in unit order (``fit_link_motion`` of each body's markers, not smoothed);
    positions: (nb, T, 3) their joint locations t_k; dt the sampling interval. Revolute,
    continuous, prismatic and spherical joints (free joints: ValueError). For ``"savgol"`` q
    is the smoothed signal (quaternions renormalised), for ``"central"`` the raw one.
    """
    top = model.topology
    units = top.joint_units
    positions = jnp.asarray(positions)
    if len(rotors.batch_shape) != 2 or positions.shape != rotors.batch_shape + (3,) \
            or rotors.batch_shape[0] != len(units):
        raise ValueError(f"joint_states: rotors (batch {rotors.batch_shape}) and positions "
                         f"{positions.shape} must be (nb, T) and (nb, T, 3) with nb the "
                         f"{len(units)} joints {[u[0] for u in units]}")
    dtype = jnp.result_type(positions.dtype, rotors.dtype)
    T = positions.shape[1]
    parents = _parent_units(model)
    world = Rotor.identity((T,), dtype)
    coords, quats = [], []  # (unit, series (T,)) and (unit, quaternions (T, 4))
    for k, ((name, kind, vs, _), p) in enumerate(zip(units, parents)):
        if kind == "free":
            raise ValueError(f"joint_states: free joint {name!r} is not supported")
        b = vs.start
        R_p, t_p = (world, jnp.zeros((T, 3), dtype)) if p < 0 else (rotors[p], positions[p])
        place = Rotor.from_quaternion(model.joint_rotation[b].astype(dtype))
        axis = jnp.asarray(top.axes[b], dtype)
        if kind == "prismatic":
            rel = jnp.einsum("tji,tj->ti", R_p.as_matrix(), positions[k] - t_p)
            local = (rel - model.joint_translation[b].astype(dtype)) @ place.as_matrix()
            coords.append((k, local @ axis))
            continue
        J = unwrap_rotors(place.reverse() * R_p.reverse() * rotors[k]).to_quaternion()
        if kind == "spherical":
            quats.append((k, jnp.where(J[0, 0] < 0, -J, J)))  # w ≥ 0 at the start
        else:
            coords.append((k, jnp.unwrap(2.0 * jnp.arctan2(J[:, 1:] @ axis, J[:, 0]), axis=0)))
    columns = [c[:, None] for _, c in coords] + [x for _, x in quats]
    x, xd, xdd = differentiate(jnp.concatenate(columns, -1), dt, method, window_length,
                               polyorder)  # one filter pass over every signal
    q = jnp.zeros((T, top.nq), dtype)
    v = jnp.zeros((T, top.nb), dtype)
    a = jnp.zeros((T, top.nb), dtype)
    for i, (k, _) in enumerate(coords):
        _, _, vs, qs = units[k]
        q, v, a = (q.at[:, qs.start].set(x[:, i]), v.at[:, vs.start].set(xd[:, i]),
                   a.at[:, vs.start].set(xdd[:, i]))
    for i, (k, _) in enumerate(quats):
        _, _, vs, qs = units[k]
        c = slice(len(coords) + 4 * i, len(coords) + 4 * i + 4)
        omega, omega_dot = _angular_rates(x[:, c], xd[:, c], xdd[:, c])
        q = q.at[:, qs].set(x[:, c] / jnp.linalg.norm(x[:, c], axis=-1, keepdims=True))
        v, a = v.at[:, vs].set(omega), a.at[:, vs].set(omega_dot)
    return JointStates(q, v, a)
