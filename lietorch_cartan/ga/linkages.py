"""Rotor forward kinematics of the two linkages of Lasenby et al. §1.3–1.4.

All functions broadcast over leading axes; angles are arrays (...), points (..., 3).
Rotations use rotors about *non-rotated* axes (eq. 4: R₂R₁ = R₁R₂′), so each joint rotor is
a fixed-axis exponential and the chain is a product of rotors.
"""

from __future__ import annotations

import jax.numpy as jnp

from lietorch_cartan.groups.base import as_real

from .g3 import Rotor, Vector


def axis_rotor(axis: int, angle, dtype=None) -> Rotor:
    """exp(−I e_axis θ/2) (eq. 1) for axis 0, 1, 2 (e₁, e₂, e₃)."""
    angle = jnp.asarray(angle, dtype)
    if axis not in (0, 1, 2):
        raise ValueError(f"axis must be 0, 1 or 2, got {axis}")
    half = 0.5 * angle
    z = jnp.zeros_like(half)
    parts = [jnp.cos(half), z, z, z]
    parts[1 + axis] = -jnp.sin(half)
    return Rotor(jnp.stack(parts, axis=-1))


def _e(k: int, like) -> Vector:
    dtype = jnp.result_type(like)
    return Vector(jnp.broadcast_to(jnp.eye(3, dtype=dtype)[k], jnp.shape(like) + (3,)))


def two_rod_leg(x_a, R1: Rotor, theta2, d1, d2):
    """Two linked rods (eqs. 5–7): hip A with any rotation R₁, knee B rotating about the
    rotated e₂ axis by θ₂; rods initially d₁e₁ and d₂e₁.

    x_b = x_a + d₁ R₁e₁R̃₁ (eq. 5); x_c = x_a + R₁{d₁e₁ + d₂ R₂′e₁R̃₂′}R̃₁ with
    R₂′ = exp(−Iθ₂e₂/2) (eq. 7). Returns (x_b, x_c), each (..., 3).
    """
    x_a = as_real(x_a, (3,), "two_rod_leg: x_a")
    theta2 = jnp.asarray(theta2, x_a.dtype)
    e1 = _e(0, theta2)
    knee = axis_rotor(1, theta2).apply(e1).coeffs
    local_b = jnp.asarray(d1, x_a.dtype)[..., None] * e1.coeffs
    local_c = local_b + jnp.asarray(d2, x_a.dtype)[..., None] * knee
    return x_a + R1.apply(Vector(local_b)).coeffs, x_a + R1.apply(Vector(local_c)).coeffs


def insect_leg_rotors(phi, theta, psi, alpha, beta):
    """(R_A, R_B′, R_C′) of eqs. 9–10, 13: R_A = e^{−Iφe₃/2}e^{−Iθe₁/2}e^{−Iψe₃/2} (coxa,
    Euler angles), R_B′ = e^{−Iαe₁/2} (femur), R_C′ = e^{−Iβe₁/2} (tibia)."""
    R_A = axis_rotor(2, phi) * axis_rotor(0, theta) * axis_rotor(2, psi)
    return R_A, axis_rotor(0, alpha), axis_rotor(0, beta)


def insect_leg_points(phi, theta, psi, alpha, beta, lengths, x_a=None):
    """Joint and foot positions of the 3-link insect leg (eq. 14 and its partial sums).

    x_B = x_A + R_A(l₁e₂)R̃_A, x_C = x_B + R_A R_B′(l₂e₂)R̃_B′R̃_A,
    x_P = x_C + R_A R_B′ R_C′(l₃e₂)R̃_C′R̃_B′R̃_A. lengths: (..., 3) = (l₁, l₂, l₃).
    Returns (x_B, x_C, x_P), each (..., 3).
    """
    lengths = as_real(lengths, (3,), "insect_leg_points: lengths")
    R_A, R_B, R_C = insect_leg_rotors(phi, theta, psi, alpha, beta)
    x_a = (jnp.zeros(3, lengths.dtype) if x_a is None
           else as_real(x_a, (3,), "insect_leg_points: x_a"))
    e2 = _e(1, lengths[..., 0])
    RAB = R_A * R_B
    x_b = x_a + lengths[..., 0, None] * R_A.apply(e2).coeffs
    x_c = x_b + lengths[..., 1, None] * RAB.apply(e2).coeffs
    x_p = x_c + lengths[..., 2, None] * (RAB * R_C).apply(e2).coeffs
    return x_b, x_c, x_p


def insect_leg_dh(phi, theta, psi_dh, alpha, beta, lengths):
    """Foot position p (..., 3) relative to x_A in Denavit–Hartenberg angles (eq. 15).

    ψ̃ = ψ + π/2 (the DH basal angle is measured from e₂, the rotor one from e₁); with
    r = l₁ + l₂cos α + l₃cos(α+β), h = l₂ sin α + l₃ sin(α+β):
    p_x = (cφcψ̃ − cθsφsψ̃) r + sφsθ h, p_y = (sφcψ̃ + cφcθsψ̃) r − cφsθ h,
    p_z = sθsψ̃ r + cθ h.
    """
    lengths = as_real(lengths, (3,), "insect_leg_dh: lengths")
    l1, l2, l3 = lengths[..., 0], lengths[..., 1], lengths[..., 2]
    cf, sf = jnp.cos(phi), jnp.sin(phi)
    ct, st = jnp.cos(theta), jnp.sin(theta)
    cp, sp = jnp.cos(psi_dh), jnp.sin(psi_dh)
    r = l1 + l2 * jnp.cos(alpha) + l3 * jnp.cos(alpha + beta)
    h = l2 * jnp.sin(alpha) + l3 * jnp.sin(alpha + beta)
    px = (cf * cp - ct * sf * sp) * r + sf * st * h
    py = (sf * cp + cf * ct * sp) * r - cf * st * h
    pz = st * sp * r + ct * h
    return jnp.stack(jnp.broadcast_arrays(px, py, pz), axis=-1)
