"""Forward dynamics: the articulated body algorithm (Featherstone, RBDA Table 7.1).

Spatial vectors in body coordinates, (ω, v) order: v the velocity of the body-fixed point at
the body origin. X_i = Ad(G_parent,i⁻¹) maps parent motion coordinates to body i's, X_iᵀ
maps body i's force coordinates to the parent's; crm = SE3.ad, crf = −crmᵀ.

    pass 1 (out):  v_i = X_i v_p + S_i q̇_i,  c_i = v_i ×ₘ S_i q̇_i,  p_i = v_i ×f I_i v_i − f_ext,i
    pass 2 (in):   U_i = I^A_i S_i, D_i = S_iᵀU_i, u_i = τ_i − S_iᵀp^A_i,
                   I^a_i = I^A_i − U_iU_iᵀ/D_i,  I^A_p += X_iᵀ I^a_i X_i,
                   p^A_p += X_iᵀ (p^A_i + I^a_i c_i + U_i u_i/D_i)
    pass 3 (out):  a'_i = X_i a_p + c_i,  q̈_i = (u_i − U_iᵀa'_i)/D_i,  a_i = a'_i + S_i q̈_i
with a_base = (0, −g). One tree depth at a time (``models._sweep``).
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import jax.scipy.linalg as jsl

from lietorch_cartan.dynamics.crba import mass_matrix, spatial_inertia
from lietorch_cartan.dynamics.rnea import DEFAULT_GRAVITY, gravity_vector, rnea
from lietorch_cartan.groups.base import hat3
from lietorch_cartan.groups import SE3, SO3
from lietorch_cartan.kinematics._representation import SU2Representation
from lietorch_cartan.kinematics.cartan import joint_geometry, motion_subspace
from lietorch_cartan._internal.small import matmul, matvec, transpose
from lietorch_cartan._internal.sweep import inward, outward, pad
from lietorch_cartan.models.configuration import velocity_products
from lietorch_cartan.models.model import Model, check_vector, state_dtype

METHODS = ("aba", "crba")


def _crf(v):
    return -transpose(SE3.ad(v))


def _aba(model: Model, q, qd, tau, gravity, external_forces):
    top = model.topology
    dtype = state_dtype(model, q, qd, tau)
    q, qd, tau = (x.astype(dtype) for x in (q, qd, tau))
    quat, trans = joint_geometry(model, q, SU2Representation)
    X = SE3(SO3(quat), trans).inverse().adjoint()  # (nb, 6, 6) parent → child
    S = jnp.concatenate(motion_subspace(model, dtype), axis=-1)
    m = model.mass.astype(dtype)
    c = model.com.astype(dtype)
    i_o = model.inertia.astype(dtype) - m[:, None, None] * matmul(hat3(c), hat3(c))
    inertia = spatial_inertia(m, m[:, None] * c, i_o)

    nb = top.nb
    eye6 = jnp.eye(6, dtype=dtype)
    X_all, S_all = pad(X, eye6), pad(S, eye6[0])  # the dummy: identity transform, unit axis

    def velocity(v_parent, x):
        X_i, S_i, qd_i = x
        return matvec(X_i, v_parent) + S_i * qd_i[:, None]

    v = outward(top, velocity, jnp.zeros(6, dtype), (X_all, S_all, pad(qd, 0.0)))
    bias_acc = matvec(SE3.ad(v), S * qd[:, None])
    p_bias = matvec(_crf(v), matvec(inertia, v))
    if external_forces is not None:
        fext = jnp.asarray(external_forces)
        if fext.shape != (nb, 6):
            raise ValueError(f"external_forces must have shape ({nb}, 6), got {fext.shape}")
        p_bias = p_bias - fext.astype(dtype)

    def articulated(x, received):
        S_i, X_i, inertia_i, p_i, c_i, tau_i = x
        i_a, p_a = inertia_i + received[0], p_i + received[1]
        U = matvec(i_a, S_i)
        D = jnp.sum(S_i * U, -1)
        u = tau_i - jnp.sum(S_i * p_a, -1)
        ia = i_a - U[:, :, None] * U[:, None, :] / D[:, None, None]
        pa = p_a + matvec(ia, c_i) + U * (u / D)[:, None]
        Xt = transpose(X_i)
        return (U, D, u), (matmul(Xt, matmul(ia, X_i)), matvec(Xt, pa))

    inputs = (S_all, X_all, pad(inertia, eye6), pad(p_bias, 0.0), pad(bias_acc, 0.0),
              pad(tau, 0.0))  # unit inertia for the dummy: D = 1
    U, D, u = inward(top, articulated, inputs, (jnp.zeros((6, 6), dtype), jnp.zeros(6, dtype)))

    def acceleration(parent, x):
        X_i, c_i, U_i, D_i, u_i, S_i = x
        a_i = matvec(X_i, parent[0]) + c_i
        qdd_i = (u_i - jnp.sum(U_i * a_i, -1)) / D_i
        return a_i + S_i * qdd_i[:, None], qdd_i

    base = (jnp.zeros(6, dtype).at[3:].set(-gravity_vector(gravity, dtype)), jnp.zeros((), dtype))
    inputs = (X_all, pad(bias_acc, 0.0), pad(U, 0.0), pad(D, 1.0), pad(u, 0.0), S_all)
    _, qdd = outward(top, acceleration, base, inputs)
    if top.multi_dof:  # from the virtual chains' accelerations to v̇ (`configuration`)
        qdd = qdd + velocity_products(model, qd)
    return qdd


@functools.partial(jax.jit, static_argnames=("method",))
def forward_dynamics(model: Model, q, qd, tau, gravity=DEFAULT_GRAVITY, external_forces=None,
                     method: str = "aba"):
    """Joint accelerations q̈ (nv,) = M(q)⁻¹ (τ − h(q, q̇) + Σ Jᵀ f_ext) for q, qd, tau (nv,);
    ``external_forces`` (nb, 6) as in :func:`rnea`. ``method``: ``"aba"`` (articulated body
    algorithm, O(n)) or ``"crba"`` (Cholesky solve with the CRBA mass matrix and RNEA bias)."""
    q = check_vector(model, q, "q", model.nq)
    qd, tau = (check_vector(model, x, n) for x, n in ((qd, "qd"), (tau, "tau")))
    if method == "aba":
        return _aba(model, q, qd, tau, gravity, external_forces)
    if method == "crba":
        h = rnea(model, q, qd, jnp.zeros_like(qd), gravity, external_forces)
        factor = jsl.cho_factor(mass_matrix(model, q))
        return jsl.cho_solve(factor, tau - h)
    raise ValueError(f"method must be one of {METHODS}, got {method!r}")
