"""Inverse dynamics by Colón's recursions: Cartan connections outward, Newton–Euler inward.

Outward (``kinematics.cartan``): Ξ(i), ∂ₜΞ(i) and the origin acceleration A_O(i) with the
base accelerating at −g (gravity as an inertial acceleration of the base). Per body, in its
own frame, with centre of mass X_CM, mass m and inertia 𝕀 about the centre of mass:

    F(i) = m [∂ₜΞ, X_CM] + m [Ξ, [Ξ, X_CM]] + m A_O                (Theorem 3, eq. 26)
    N(i) = 𝕀 ∂ₜΞ + [Ξ, 𝕀 Ξ]                                        (Theorem 2, eq. 16)

Inward (Craig §6.5 with brackets and adjoint actions, Colón §6), over the children c of i:

    f(i) = F(i) + Σ_c R(c) f(c) R(c)⁻¹ − f_ext(i)
    n(i) = N(i) + [X_CM, F(i)] + Σ_c (R(c) n(c) R(c)⁻¹ + [P(c), R(c) f(c) R(c)⁻¹]) − n_ext(i)
    τᵢ  = ⟨n(i), axis⟩ (revolute/continuous),  ⟨f(i), axis⟩ (prismatic)

``external_forces`` (nb, 6): the wrench (torque n, force f), angular first, that the
environment applies to each body, in the body frame and about the body origin, ordered as
``model.body_names`` (Pinocchio's ``fext`` in the joint frames, with (linear, angular) swapped).
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp

from lietorch_cartan.kinematics._representation import get_representation
from lietorch_cartan.kinematics.cartan import outward
from lietorch_cartan._internal.small import matvec
from lietorch_cartan._internal.sweep import inward, pad
from lietorch_cartan.models.model import Model, check_vector, state_dtype

DEFAULT_GRAVITY = (0.0, 0.0, -9.81)


def gravity_vector(gravity, dtype):
    g = jnp.asarray(gravity, dtype)
    if g.shape != (3,):
        raise ValueError(f"gravity must be a 3-vector, got shape {g.shape}")
    return g


def body_wrenches(model: Model, conn, rep):
    """Per body, in its own frame, the resultant force F(i) and the torque N(i) about its
    centre of mass that its motion requires (Colón Theorems 3 and 2; eqs. 29 and 28 of the
    worked example): F = m [∂ₜΞ, X_CM] + m [Ξ, [Ξ, X_CM]] + m A_O and N = 𝕀 ∂ₜΞ + [Ξ, 𝕀 Ξ]
    ((nb, 3) each). ``conn``: the outward recursion's ``CartanConnections`` (its A_O includes
    the base acceleration, −g in ``rnea``); ``rep`` the representation object."""
    dtype = conn.xi.dtype
    br = rep.bracket
    m = model.mass.astype(dtype)[:, None]
    c = model.com.astype(dtype)
    inertia = model.inertia.astype(dtype)
    xi, xid = conn.xi, conn.xi_dot
    F = m * (br(xid, c) + br(xi, br(xi, c)) + conn.a_origin)
    N = matvec(inertia, xid) + br(xi, matvec(inertia, xi))
    return F, N


@functools.partial(jax.jit, static_argnames=("representation",))
def rnea(model: Model, q, qd, qdd, gravity=DEFAULT_GRAVITY, external_forces=None,
         representation: str = "so3"):
    """Joint forces τ (nv,) = M(q) q̈ + C(q, q̇) q̇ + g(q) − Σ Jᵀ f_ext at the state q (nq,),
    qd, qdd (nv,); ``gravity`` (3,) in world coordinates; ``external_forces`` (nb, 6) or
    None (module docstring); ``representation`` ``"so3"`` or ``"su2"`` (the algebra the
    recursions run in; same numbers)."""
    rep = get_representation(representation)
    q = check_vector(model, q, "q", model.nq)
    qd, qdd = (check_vector(model, x, n) for x, n in ((qd, "qd"), (qdd, "qdd")))
    dtype = state_dtype(model, q, qd, qdd)
    top = model.topology
    conn = outward(model, q, qd, qdd, -gravity_vector(gravity, dtype), rep)
    br = rep.bracket
    c = model.com.astype(dtype)
    F, N = body_wrenches(model, conn, rep)
    f, n = F, N + br(c, F)
    if external_forces is not None:
        fext = jnp.asarray(external_forces)
        if fext.shape != (top.nb, 6):
            raise ValueError(f"external_forces must have shape ({top.nb}, 6) (torque, force "
                             f"per body of {top.body_names}), got {fext.shape}")
        fext = fext.astype(jnp.result_type(fext.dtype, dtype))
        f, n = f - fext[:, 3:], n - fext[:, :3]

    def step(x, received):
        R, P, f_own, n_own = x
        f_children, n_children = received
        f, n = f_own + f_children, n_own + n_children
        Rf = rep.act(R, f)
        return (f, n), (Rf, rep.act(R, n) + br(P, Rf))

    inputs = (pad(conn.rotation, rep.identity(dtype)), pad(conn.translation, 0.0), pad(f, 0.0),
              pad(n, 0.0))
    zero = jnp.zeros(3, f.dtype)
    f, n = inward(top, step, inputs, (zero, zero))
    axes = jnp.asarray(top.axis_array, f.dtype)
    return jnp.where(jnp.asarray(top.is_rotational), jnp.sum(n * axes, -1),
                     jnp.sum(f * axes, -1))


@functools.partial(jax.jit, static_argnames=("representation",))
def bias_forces(model: Model, q, qd, gravity=DEFAULT_GRAVITY, representation: str = "so3"):
    """h(q, q̇) = C(q, q̇) q̇ + g(q) = rnea(q, q̇, 0) (nv,)."""
    qd = check_vector(model, qd, "qd")
    return rnea(model, q, qd, jnp.zeros_like(qd), gravity, representation=representation)
