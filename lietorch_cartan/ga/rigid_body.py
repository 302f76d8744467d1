"""Rigid-body kinematics and dynamics with rotors and bivectors (Lasenby et al. §2.3–2.4).

Conventions (signs restored and checked in tests/test_ga.py against autodiff, finite
differences and the vector Newton–Euler equations):

- fₖ = R eₖ R̃, ḟₖ = fₖ × Ω_S with the commutator product A×B = (AB − BA)/2 (eqs. 31–32);
- Ω_S = −2ṘR̃ (eq. 35), Ṙ = −½Ω_S R (eq. 36), Ω_S = R Ω_B R̃ (eq. 37), Ω = Iω, so a
  ``Bivector``'s coefficients are the angular-velocity vector ω;
- 𝓘(B) = ∫ρ x∧(x·B) (eq. 40) is, for B = Iω, I(Jω) with J the inertia tensor;
- τ = L̇ = R[𝓘(Ω_B)×Ω_B + 𝓘(Ω̇_B)]R̃ (eq. 41): the commutator term enters with a plus sign
  in this order (= −Ω_B×𝓘(Ω_B)); its dual is Euler's J ω̇ + ω × Jω.

From the rotational bivector (§2.4), R = exp(B), B = −(θ/2)B̂, B̂² = −1 (eq. 42):

    Ω_S = θ̇B̂ + 2 sin(θ/2) (dB̂/dt) R̃                                           (43)
    θ² = −4B·B,  θ̇ = −4 Ḃ∘B/θ,  θ̇B̂ + θ dB̂/dt = −2Ḃ                             (44–45)
    Ω̇_S = θ̈B̂ + θ̇ dB̂ + θ̇ cos(θ/2) dB̂ R̃ + 2 sin(θ/2) d²B̂ R̃ + sin(θ/2) dB̂ R̃ Ω_S    (46)
    θ̈ = −(4B̈∘B + 4Ḃ² + θ̇²)/θ,  d²B̂ = −(2B̈ + θ̈B̂ + 2θ̇ dB̂)/θ,  Ω̇_B = R̃ Ω̇_S R    (47)

with A∘B = (AB + BA)/2. These are the notes' formulas with the lost signs restored; the
notes' remark that their reference [17] takes B as B̂ instead of (θ/2)B̂ is consistent with
them. They divide by θ: below θ = ``SWITCH`` the equivalent closed form
Ω_S = −2 Σₖ (ad_B)ᵏ Ḃ/(k+1)! (ad_B X = BX − XB), i.e. ω = J_l(ξ) ξ̇ with ξ = −2b and the
Taylor-safe left Jacobian of SO(3), and its time derivative (forward-mode) are used instead
(double-where, so values and gradients are finite at B = 0).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from lietorch_cartan.groups import SO3

from .g3 import Bivector, Rotor, Vector, anticommutator, commutator, exp


def _bivector(x) -> Bivector:
    """The grade-2 part of an even multivector (or a bivector)."""
    return x if isinstance(x, Bivector) else Bivector(x.full().coeffs[..., 4:7])


def _scalar(x):
    return x if isinstance(x, jax.Array) else x.full().coeffs[..., 0]


def spatial_angular_velocity(R: Rotor, R_dot: Rotor) -> Bivector:
    """Ω_S = −2ṘR̃ (eq. 35)."""
    return _bivector(-2.0 * (R_dot * R.reverse()))


def body_angular_velocity(R: Rotor, R_dot: Rotor) -> Bivector:
    """Ω_B = −2R̃Ṙ, so that Ω_S = R Ω_B R̃ (eq. 37)."""
    return _bivector(-2.0 * (R.reverse() * R_dot))


def apply_inertia(J, B: Bivector) -> Bivector:
    """𝓘(B) = ∫ρ x∧(x·B) (eq. 40) for the inertia tensor J (..., 3, 3): I(J b) for B = I b."""
    return Bivector(jnp.einsum("...ij,...j->...i", J, B.coeffs))


def inertial_torque(R: Rotor, J, omega_b: Bivector, omega_b_dot: Bivector) -> Bivector:
    """τ = R[𝓘(Ω_B)×Ω_B + 𝓘(Ω̇_B)]R̃ (eq. 41), J the body-frame inertia about the CoM."""
    inner = commutator(apply_inertia(J, omega_b), omega_b) + apply_inertia(J, omega_b_dot)
    return R.apply(_bivector(inner))


def point_velocity(y, d, omega_s: Bivector, d_dot):
    """ẏ = (y − d)·Ω_S + ḋ (eq. 39) for body points y (..., 3), CoM d, CoM velocity ḋ."""
    return (Vector(y - d) | omega_s).coeffs + d_dot


def point_acceleration(y, d, omega_s: Bivector, omega_s_dot: Bivector, d_ddot):
    """ÿ = (y − d)·Ω̇_S + [(y − d)·Ω_S]·Ω_S + d̈ (after eq. 39)."""
    r = Vector(y - d)
    return ((r | omega_s_dot) + ((r | omega_s) | omega_s)).coeffs + d_ddot


# ---- §2.4: derivatives from the rotational bivector ------------------------------------------

#: θ below which J_l is used (eq. 46 cancels like ε/θ²: ≈ 1e-15 at θ = ½ in float64).
SWITCH = 0.5


def _omega_small(B: Bivector, B_dot: Bivector) -> Bivector:
    """Ω_S = J_l(ξ) ξ̇ with ξ = −2b (e^{Ib} is SU2.exp(−2b)): the right-trivialised
    derivative of exp, Taylor-safe (SO3.jacobian_left)."""
    xi, xi_dot = -2.0 * B.coeffs, -2.0 * B_dot.coeffs
    return Bivector(jnp.einsum("...ij,...j->...i", SO3.jacobian_left(xi), xi_dot))


class _Angle:
    """θ, B̂, θ̇, dB̂/dt of eqs. 42–45 at a safe B (θ ≥ SWITCH) and the mask of that branch."""

    def __init__(self, B: Bivector, B_dot: Bivector):
        dtype = B.dtype
        theta2 = -4.0 * _scalar(anticommutator(B, B))  # θ² = −4 B·B
        self.large = theta2 >= SWITCH**2
        safe = jnp.asarray([1.0, 0.0, 0.0], dtype)
        self.B = Bivector(jnp.where(self.large[..., None], B.coeffs, safe))
        self.theta = jnp.sqrt(jnp.where(self.large, theta2, 4.0))
        self.B_hat = -2.0 * self.B / self.theta
        self.theta_dot = -4.0 * _scalar(anticommutator(B_dot, self.B)) / self.theta
        self.B_hat_dot = -(2.0 * B_dot + self.theta_dot * self.B_hat) / self.theta
        self.R_rev = exp(self.B).reverse()


def angular_velocity_from_bivector(B: Bivector, B_dot: Bivector) -> Bivector:
    """Ω_S of R = exp(B) from B and Ḃ (eqs. 42–45, 43)."""
    a = _Angle(B, B_dot)
    s = jnp.sin(0.5 * a.theta)
    closed = a.theta_dot * a.B_hat + _bivector((2.0 * s) * (a.B_hat_dot * a.R_rev))
    small = _omega_small(_where_small(a, B), B_dot)
    return Bivector(jnp.where(a.large[..., None], closed.coeffs, small.coeffs))


def angular_acceleration_from_bivector(B: Bivector, B_dot: Bivector, B_ddot: Bivector) -> Bivector:
    """Ω̇_S of R = exp(B) from B, Ḃ, B̈ (eqs. 46–47); Ω̇_B = R̃ Ω̇_S R."""
    a = _Angle(B, B_dot)
    th, thd = a.theta, a.theta_dot
    s, c = jnp.sin(0.5 * th), jnp.cos(0.5 * th)
    omega = a.theta_dot * a.B_hat + _bivector((2.0 * s) * (a.B_hat_dot * a.R_rev))
    B_dot2 = _scalar(anticommutator(B_dot, B_dot))
    theta_ddot = -(4.0 * _scalar(anticommutator(B_ddot, a.B)) + 4.0 * B_dot2 + thd**2) / th
    B_hat_ddot = -(2.0 * B_ddot + theta_ddot * a.B_hat + (2.0 * thd) * a.B_hat_dot) / th
    closed = (theta_ddot * a.B_hat + thd * a.B_hat_dot
              + _bivector((thd * c) * (a.B_hat_dot * a.R_rev))
              + _bivector((2.0 * s) * (B_hat_ddot * a.R_rev))
              + _bivector(s * ((a.B_hat_dot * a.R_rev) * omega)))
    B_small = _where_small(a, B)
    _, small = jax.jvp(lambda b, bd: _omega_small(Bivector(b), Bivector(bd)).coeffs,
                       (B_small.coeffs, B_dot.coeffs), (B_dot.coeffs, B_ddot.coeffs))
    return Bivector(jnp.where(a.large[..., None], closed.coeffs, small))


def _where_small(a: _Angle, B: Bivector) -> Bivector:
    """B on the small-angle branch, 0 elsewhere."""
    return Bivector(jnp.where(a.large[..., None], 0.0, B.coeffs))
