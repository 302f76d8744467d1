"""Inverse kinematics of the 3-link insect leg (Lasenby et al. §1.4): geometric and arctan.

Given the foot x_P, the base x_A, the known coxa Euler angles (φ, θ) and the link lengths,
find (ψ, α, β) with ``insect_leg_points(φ, θ, ψ, α, β)`` reaching x_P.

**Geometric IK** (``insect_leg_ik``). The links lie in the plane Π through x_A spanned by
e₃′ = R_φR_θ e₃ R̃_θR̃_φ and x_P. The knee x_B is at distance l₁ from x_A along the
component u of x_P − x_A perpendicular to e₃′: x_B = x_A ± l₁u/|u| (eq. 28 prints only the
+ sign; over the full angle range the − sign, the coxa pointing away from the foot, is
needed as well: with ψ, α, β uniform on (−π, π] the true configuration uses it in about a
third of the cases, see tests/test_ik.py). x_C is a point of the point pair
sphere(x_B, l₂) ∧ sphere(x_P, l₃) ∧ Π in conformal GA (eqs. 29–30 in closed form; eq. 30's
denominator is 4|x_P − x_B|², the square lost in the notes). The rotors then follow from
``rotor_from_frames`` (eq. 20) applied to eqs. 23–27:

    R_ψ:  [l₁e₂, e₃, ·] ↦ [R̃_θR̃_φ(x_B − x_A)R_φR_θ, e₃, ·]                      (23–24)
    R_B′: [l₂e₂, e₁, ·] ↦ [R̃_A(x_C − x_B)R_A, e₁, ·]                            (25–26)
    R_C′: [l₃e₂, e₁, ·] ↦ [R̃_B′R̃_A(x_P − x_C)R_A R_B′, e₁, ·]                    (27)

(· is the dual of the outer product of the first two, f₃ = I⁻¹ f₁∧f₂ = f₁ × f₂). Four
candidates are returned, ordered (+, x_C⁺), (+, x_C⁻), (−, x_C⁺), (−, x_C⁻), with a
``valid`` mask (the sphere pair meets: |l₂ − l₃| ≤ |x_P − x_B| ≤ l₂ + l₃).

**Conventional IK** (``insect_leg_arctan``): eq. 16 with eqs. 17–19, read with the signs
that make it the inverse of eq. 15 (checked in the tests). ``use_atan2=False`` evaluates
the printed one-argument arctangents; ``True`` replaces each by atan2 of the same numerator
and denominator. Both return the two branches ±√(1 − c²) of β.
"""

from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp

from lietorch_cartan.ga.conformal import meet, plane, point_pair_points, sphere
from lietorch_cartan.ga.frames import rotor_from_frames
from lietorch_cartan.ga.g3 import Rotor, Vector
from lietorch_cartan.ga.linkages import axis_rotor
from lietorch_cartan.groups.base import as_real


class InsectLegSolutions(NamedTuple):
    """Candidates of the geometric IK, axis −1 (or −2 for points) of size 4."""

    psi: jnp.ndarray  # (..., 4) coxa angle ψ, in (−π, π]
    alpha: jnp.ndarray  # (..., 4) femur angle
    beta: jnp.ndarray  # (..., 4) tibia angle
    R_A: Rotor  # batch (..., 4)
    R_B: Rotor  # R_B′, batch (..., 4)
    R_C: Rotor  # R_C′, batch (..., 4)
    x_b: jnp.ndarray  # (..., 4, 3)
    x_c: jnp.ndarray  # (..., 4, 3)
    valid: jnp.ndarray  # (..., 4) bool


def _frame(v1, v2):
    """Rows v₁, v₂, v₁×v₂ (the last as the dual of v₁∧v₂), (..., 3, 3)."""
    v3 = (Vector(v1) ^ Vector(v2)).coeffs  # v₁∧v₂ = I(v₁×v₂): its coefficients are v₁×v₂
    return jnp.stack(jnp.broadcast_arrays(v1, v2, v3), axis=-2)


def _unit(k, like):
    return jnp.broadcast_to(jnp.eye(3, dtype=like.dtype)[k], like.shape[:-1] + (3,))


def _angle(R: Rotor, component: int):
    """θ of R = exp(−I e_k θ/2) from its scalar and e_k-dual component, in (−π, π]."""
    t = 2.0 * jnp.arctan2(-R.coeffs[..., component], R.coeffs[..., 0])
    return jnp.where(t > jnp.pi, t - 2 * jnp.pi, jnp.where(t <= -jnp.pi, t + 2 * jnp.pi, t))


def insect_leg_ik(x_p, phi, theta, lengths, x_a=None) -> InsectLegSolutions:
    """Geometric IK of §1.4 (see the module notes); x_p (..., 3), φ, θ (...), lengths (..., 3)."""
    x_p = as_real(x_p, (3,), "insect_leg_ik: x_p")
    lengths = as_real(lengths, (3,), "insect_leg_ik: lengths")
    dtype = jnp.result_type(x_p, lengths)
    x_a = jnp.zeros(3, dtype) if x_a is None else as_real(x_a, (3,), "insect_leg_ik: x_a")
    l1, l2, l3 = (lengths[..., k] for k in range(3))
    R_pt = axis_rotor(2, phi, dtype) * axis_rotor(0, theta, dtype)
    shape = jnp.broadcast_shapes(x_p.shape[:-1], x_a.shape[:-1], R_pt.batch_shape,
                                 lengths.shape[:-1])
    x_p, x_a = jnp.broadcast_to(x_p, shape + (3,)), jnp.broadcast_to(x_a, shape + (3,))
    e3p = R_pt.apply(Vector(_unit(2, x_p))).coeffs
    p = x_p - x_a
    u = p - jnp.sum(p * e3p, -1, keepdims=True) * e3p
    u_norm = jnp.linalg.norm(u, axis=-1, keepdims=True)
    u_hat = u / jnp.where(u_norm > 0, u_norm, 1.0)
    normal = (Vector(e3p) ^ Vector(u_hat)).coeffs  # normal of Π = e₃′ × û
    Pi = plane(normal, jnp.sum(normal * x_a, -1))
    sign = jnp.asarray([1.0, 1.0, -1.0, -1.0], dtype)
    x_b = x_a[..., None, :] + sign[:, None] * (l1[..., None, None] * u_hat[..., None, :])
    pair = meet(sphere(x_b, l2[..., None]), sphere(x_p[..., None, :], l3[..., None]),
                _expand(Pi))
    c_plus, c_minus, meets = point_pair_points(pair)
    pick_plus = jnp.asarray([True, False, True, False])
    x_c = jnp.where(pick_plus[:, None], c_plus, c_minus)
    valid = meets & (u_norm > 0)

    # Rotors by eq. 20 (eqs. 23–27), then angles.
    R_pt4 = Rotor(R_pt.coeffs[..., None, :])
    e1, e2, e3 = (_unit(k, x_b) for k in range(3))
    g1 = R_pt4.reverse().apply(Vector(x_b - x_a[..., None, :])).coeffs
    R_psi = rotor_from_frames(_frame(l1[..., None, None] * e2, e3), _frame(g1, e3))
    R_A = R_pt4 * R_psi
    g1 = R_A.reverse().apply(Vector(x_c - x_b)).coeffs
    R_B = rotor_from_frames(_frame(l2[..., None, None] * e2, e1), _frame(g1, e1))
    R_AB = R_A * R_B
    g1 = R_AB.reverse().apply(Vector(x_p[..., None, :] - x_c)).coeffs
    R_C = rotor_from_frames(_frame(l3[..., None, None] * e2, e1), _frame(g1, e1))
    return InsectLegSolutions(_angle(R_psi, 3), _angle(R_B, 1), _angle(R_C, 1),
                              R_A, R_B, R_C, x_b, x_c, valid)


def _expand(obj):
    """Insert the solution axis before the coefficient axis of a conformal object."""
    return type(obj)(obj.coeffs[..., None, :], obj.idx)


def knee_to_foot(p, phi, theta, psi_dh, l1):
    """Eqs. 17–19: (x, y, z), the foot relative to the knee in the coxa's frame before ψ
    (R_φR_θ eₖ R̃_θR̃_φ), from the foot p = x_P − x_A (..., 3), the known coxa angles and
    the DH basal angle ψ̃ = ψ + π/2 (each broadcast against p's batch shape):
    x = p_x cos φ + p_y sin φ − l₁ cos ψ̃, y = −p_x cos θ sin φ + p_y cos θ cos φ +
    p_z sin θ − l₁ sin ψ̃, z = p_x sin θ sin φ − p_y sin θ cos φ + p_z cos θ."""
    px, py, pz = p[..., 0], p[..., 1], p[..., 2]
    cf, sf, ct, st = jnp.cos(phi), jnp.sin(phi), jnp.cos(theta), jnp.sin(theta)
    x = px * cf + py * sf - l1 * jnp.cos(psi_dh)
    y = -px * ct * sf + py * ct * cf + pz * st - l1 * jnp.sin(psi_dh)
    z = px * st * sf - py * st * cf + pz * ct
    return x, y, z


def insect_leg_arctan(x_p, phi, theta, lengths, x_a=None, use_atan2: bool = False):
    """Conventional IK, eq. 16 with eqs. 17–19: (ψ, α, β), each (..., 2) (the ± of β).

    ψ is returned in the rotor convention, ψ = ψ̃ − π/2, so the result plugs into
    ``insect_leg_points`` like the geometric solutions. No branch checks are added: failures are
    the method's own.
    """
    x_p = as_real(x_p, (3,), "insect_leg_arctan: x_p")
    lengths = as_real(lengths, (3,), "insect_leg_arctan: lengths")
    p = x_p if x_a is None else x_p - as_real(x_a, (3,), "insect_leg_arctan: x_a")
    l1, l2, l3 = (lengths[..., k, None] for k in range(3))
    px, py, pz = p[..., 0], p[..., 1], p[..., 2]
    cf, sf, ct, st = jnp.cos(phi), jnp.sin(phi), jnp.cos(theta), jnp.sin(theta)

    def atan(num, den):
        return jnp.arctan2(num, den) if use_atan2 else jnp.arctan(num / den)

    psi_dh = atan(-px * ct * sf + py * ct * cf + pz * st, px * cf + py * sf)[..., None]
    x, y, z = knee_to_foot(p[..., None, :], jnp.asarray(phi)[..., None],
                           jnp.asarray(theta)[..., None], psi_dh, l1)
    c = (z**2 + x**2 + y**2 - l2**2 - l3**2) / (2 * l2 * l3)
    s = jnp.asarray([1.0, -1.0], c.dtype) * jnp.sqrt(jnp.clip(1 - c**2, 0.0))
    beta = atan(s, c)
    alpha = atan(z, jnp.sqrt(x**2 + y**2)) - atan(l3 * jnp.sin(beta), l2 + l3 * jnp.cos(beta))
    psi = jnp.broadcast_to(psi_dh - jnp.pi / 2, beta.shape)
    return psi, alpha, beta
