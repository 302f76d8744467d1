"""Cartan connections of a kinematic tree: Colón's outward recursion (Theorem 1, Lemma 5).

Frame S(i) is attached to body i at its joint frame; R(i−1) maps S(i) coordinates to the
parent's S(i−1) (Colón's R(i−1), an SO(3) matrix or an SU(2) quaternion) and P(i) is the
origin of S(i) in S(i−1). Ω(i−1) = R(i−1)⁻¹ Ṙ(i−1) is the angular velocity of S(i) relative
to its parent in S(i) coordinates: axis·q̇ for a revolute joint, 0 for a prismatic one. With
Ξ(base) = 0 (the inertial frame, Cartan's theorem) and, per body, parent p:

    Ξ(i)    = R⁻¹ Ξ(p) R + Ω                                   (eq. 11, Theorem 1)
    ∂ₜΞ(i)  = R⁻¹ ∂ₜΞ(p) R − [Ω, R⁻¹ Ξ(p) R] + Ω̇               (eq. 21, Lemma 5)
    v_O(i)  = R⁻¹ ([Ξ(p), P] + v_O(p)) R + ḋ                   (Lemma 3 at the point P(i))
    A_O(i)  = R⁻¹ ([∂ₜΞ(p), P] + [Ξ(p), [Ξ(p), P]] + A_O(p)) R
              + 2[Ξ(i), ḋ] + d̈                                 (Lemma 6 at P(i), eq. 24)

(R⁻¹ X R is the adjoint action; ḋ = axis·q̇ is a prismatic joint's sliding velocity). The
brackets and adjoint actions are evaluated in so(3) or su(2) (``representation``); the su(2)
coordinates in the normalised Pauli basis equal the so(3) vector coordinates, so both paths
return the same numbers. Bodies of one tree depth are processed together (``models._sweep``).
"""

from __future__ import annotations

import functools

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from lietorch_cartan.kinematics._representation import get_representation
from lietorch_cartan._internal.sweep import outward as sweep_outward
from lietorch_cartan._internal.sweep import pad
from lietorch_cartan.models.configuration import chart, velocity_products
from lietorch_cartan.models.model import Model, check_vector, state_dtype


class CartanConnections(eqx.Module):
    """Per-body kinematics in body coordinates (all (nb, 3) unless noted).

    xi: Ξ(i), angular velocity of body i w.r.t. the inertial frame (eq. 11);
    xi_dot: ∂ₜΞ(i) (eq. 21); omega, omega_dot: Ω(i−1), Ω̇(i−1) (relative to the parent);
    v_origin, a_origin: velocity and acceleration of the body origin (Lemmas 3, 6);
    rotation: R(i−1) ((nb, 3, 3) matrices for so3, (nb, 4) quaternions for su2);
    translation: P(i), the body origin in parent coordinates. ``representation`` is static.
    """

    xi: Float[Array, "nb 3"]
    xi_dot: Float[Array, "nb 3"]
    omega: Float[Array, "nb 3"]
    omega_dot: Float[Array, "nb 3"]
    v_origin: Float[Array, "nb 3"]
    a_origin: Float[Array, "nb 3"]
    rotation: Array
    translation: Float[Array, "nb 3"]
    representation: str = eqx.field(static=True)

    def point_velocity(self, x):
        """v = [Ξ(i), X] + v_O(i) (Lemma 3) for points ``x`` (..., nb, 3) fixed in each body
        (body coordinates); result in body coordinates."""
        rep = get_representation(self.representation)
        return rep.bracket(self.xi, x) + self.v_origin

    def point_acceleration(self, x):
        """A = [∂ₜΞ(i), X] + [Ξ(i), [Ξ(i), X]] + A_O(i) (Lemma 6, eq. 24) for points ``x``
        (..., nb, 3) fixed in each body; result in body coordinates."""
        rep = get_representation(self.representation)
        return (rep.bracket(self.xi_dot, x) + rep.bracket(self.xi, rep.bracket(self.xi, x))
                + self.a_origin)


def joint_geometry(model: Model, q, rep):
    """R(i−1) (representation-specific) and P(i) (nb, 3) at configuration q (nq,): the fixed
    placement composed with the joint motion (rotation about / translation along the axis);
    multi-DoF joints on their chart at q (`models.configuration.chart`)."""
    model, q = chart(model, q)
    top = model.topology
    dtype = state_dtype(model, q)
    axes = jnp.asarray(top.axis_array, dtype)
    rotational = jnp.asarray(top.is_rotational)
    placement = rep.from_quaternion(model.joint_rotation.astype(dtype))
    angle = jnp.where(rotational, q, 0.0)
    rotation = rep.compose(placement, rep.axis_angle(axes, angle))
    slide = jnp.where(rotational, 0.0, q)[:, None] * axes
    translation = model.joint_translation.astype(dtype) + rep.act(placement, slide)
    return rotation, translation


def motion_subspace(model: Model, dtype):
    """(angular, linear) parts (nb, 3) each of the joint motion axes in body coordinates."""
    top = model.topology
    axes = jnp.asarray(top.axis_array, dtype)
    rotational = jnp.asarray(top.is_rotational)[:, None]
    return jnp.where(rotational, axes, 0.0), jnp.where(rotational, 0.0, axes)


def outward(model: Model, q, qd, qdd, base_acceleration, rep) -> CartanConnections:
    """The outward recursion of the module docstring; ``base_acceleration`` (3,) is A_O of
    the inertial frame (−gravity for inverse dynamics)."""
    top = model.topology
    dtype = state_dtype(model, q, qd, qdd)
    q, qd, qdd = (x.astype(dtype) for x in (q, qd, qdd))
    if top.multi_dof:  # the virtual chains' accelerations (`configuration.velocity_products`)
        qdd = qdd - velocity_products(model, qd)
    rotation, translation = joint_geometry(model, q, rep)
    s_ang, s_lin = motion_subspace(model, dtype)
    omega, omega_dot = s_ang * qd[:, None], s_ang * qdd[:, None]
    slide_v, slide_a = s_lin * qd[:, None], s_lin * qdd[:, None]
    br = rep.bracket

    def step(parent, x):
        xi_p, xid_p, v_p, a_p = parent
        R, P, om, om_dot, sv, sa = x
        rxi = rep.act_inv(R, xi_p)
        xi_i = rxi + om
        xid_i = rep.act_inv(R, xid_p) - br(om, rxi) + om_dot
        v_i = rep.act_inv(R, br(xi_p, P) + v_p) + sv
        a_i = rep.act_inv(R, br(xid_p, P) + br(xi_p, br(xi_p, P)) + a_p) + 2.0 * br(xi_i, sv) + sa
        return xi_i, xid_i, v_i, a_i

    zero = jnp.zeros(3, dtype)
    inputs = (pad(rotation, rep.identity(dtype)), pad(translation, 0.0), pad(omega, 0.0),
              pad(omega_dot, 0.0), pad(slide_v, 0.0), pad(slide_a, 0.0))
    base = (zero, zero, zero, jnp.asarray(base_acceleration, dtype))
    xi, xi_dot, v, a = sweep_outward(top, step, base, inputs)
    return CartanConnections(xi=xi, xi_dot=xi_dot, omega=omega, omega_dot=omega_dot,
                             v_origin=v, a_origin=a, rotation=rotation,
                             translation=translation, representation=rep.name)


@functools.partial(jax.jit, static_argnames=("representation",))
def cartan_connections(model: Model, q, qd, qdd, representation: str = "so3"
                       ) -> CartanConnections:
    """Ξ(i), ∂ₜΞ(i), Ω, Ω̇ and the origin velocity/acceleration of every body (Colón eqs.
    11, 21, Lemmas 3, 6) at the state (q, qd, qdd), each (nv,). ``representation``: ``"so3"``
    (rotation matrices; the default, as for ``dynamics.rnea``) or ``"su2"`` (unit
    quaternions, su(2) brackets): the same numbers."""
    rep = get_representation(representation)
    q = check_vector(model, q, "q", model.nq)
    qd, qdd = (check_vector(model, x, n) for x, n in ((qd, "qd"), (qdd, "qdd")))
    return outward(model, q, qd, qdd, jnp.zeros(3, state_dtype(model, q)), rep)
