"""Square-root extended Kalman filter tracking an articulated model from 2D camera views.

Lasenby et al. eq. 8: y(k) = H_k(x(k)) + w(k), x(k+1) = F_k(x(k)) + v(k), with the state the
rotor (or bivector) parameters of the model and H_k the forward kinematics followed by the
projection into 3–4 pinhole cameras. The filter is written once for any state manifold
given by a ``TrackingModel`` (``retract``/``local`` charts, process and measurement maps):

- error state: the filter estimates δ in the tangent space at the nominal state, x =
  retract(x̂, δ); Jacobians F = ∂local(f(x̂), f(retract(x̂, δ)))/∂δ and
  H = ∂h(retract(x̂, δ))/∂δ at δ = 0 by forward-mode autodiff; after the update the
  nominal state absorbs δ̂ and the covariance is transported by the reset Jacobian
  G = ∂local(x̂⁺, retract(x̂⁻, δ))/∂δ at δ̂;
- square root: only lower-triangular Cholesky factors S (P = S Sᵀ) are propagated; the
  prediction is tria([F S, Q^½]) and the update the QR of the pre-array
  [[R^½, H S], [0, S]] (tria(A): the triangular L with L Lᵀ = A Aᵀ, from a QR of Aᵀ);
- occlusions: masked measurement rows get zero residual and zero Jacobian, so they carry no
  information (their gain column is exactly zero).

``TwoRodLegTracking`` is the two-rod leg of eqs. 5–7 (hip rotor R₁, knee angle θ₂, markers
on both rods) in three parametrisations of R₁: ``"rotor"`` (error state on the group,
R = exp(−Iδφ/2) R̂, constant spatial angular velocity), ``"bivector"`` (the notes' state,
R = exp(B) with B's coefficients additive) and ``"euler"`` (ZYX Euler angles, singular at
pitch ±π/2: gimbal lock).
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from lietorch_cartan.ga.g3 import Bivector, Rotor, Vector, exp, log
from lietorch_cartan.ga.linkages import axis_rotor, two_rod_leg

PARAMETRISATIONS = ("rotor", "bivector", "euler")


def tria(A):
    """Lower-triangular L with L Lᵀ = A Aᵀ (A: (n, m), m ≥ n), by QR of Aᵀ."""
    r = jnp.linalg.qr(A.T, mode="r")[: A.shape[0]]
    L = r.T
    return L * jnp.where(jnp.diagonal(L) < 0, -1.0, 1.0)[None, :]


class Cameras(eqx.Module):
    """Pinhole cameras: x_cam = R (x − c), pixel = f (x_cam,₁/x_cam,₃, x_cam,₂/x_cam,₃) + p."""

    rotation: jnp.ndarray  # (C, 3, 3) world → camera
    centre: jnp.ndarray  # (C, 3)
    focal: jnp.ndarray  # (C,) pixels
    principal: jnp.ndarray  # (C, 2) pixels

    @classmethod
    def ring(cls, n: int = 4, radius: float = 3.0, height: float = 0.5, target=(0.0, 0.0, -0.4),
             focal: float = 800.0) -> "Cameras":
        """``n`` cameras evenly on a horizontal circle, all looking at ``target``."""
        target = np.asarray(target, float)
        rots, centres = [], []
        for k in range(n):
            a = 2 * np.pi * k / n + 0.3
            c = np.array([radius * np.cos(a), radius * np.sin(a), height])
            z = target - c
            z /= np.linalg.norm(z)
            x = np.cross(z, [0.0, 0.0, 1.0])
            x /= np.linalg.norm(x)
            rots.append(np.stack([x, np.cross(z, x), z]))
            centres.append(c)
        return cls(jnp.asarray(np.stack(rots)), jnp.asarray(np.stack(centres)),
                   jnp.full((n,), focal), jnp.zeros((n, 2)))

    def project(self, points):
        """Pixels (C, M, 2) of world points (M, 3)."""
        xc = jnp.einsum("cij,cmj->cmi", self.rotation, points[None] - self.centre[:, None])
        return self.focal[:, None, None] * xc[..., :2] / xc[..., 2:] + self.principal[:, None]


class TwoRodLegTracking(eqx.Module):
    """The two-rod leg of eqs. 5–7 tracked from 2D views (see the module docstring).

    Nominal state: "rotor" (R₁ (4), θ₂, ω (3), θ̇₂); "bivector" (b (3), θ₂, ḃ (3), θ̇₂) with
    R₁ = exp(I b); "euler" (yaw, pitch, roll, θ₂, their rates, θ̇₂) with
    R₁ = R_z(yaw) R_y(pitch) R_x(roll). Error state dimension 8 in all cases.
    """

    cameras: Cameras
    dt: float
    d1: float = 0.45
    d2: float = 0.43
    offset: float = 0.06
    process_noise: float = 4.0  # rad²/s³ (white angular acceleration)
    pixel_noise: float = 1.0
    parametrisation: str = eqx.field(static=True, default="rotor")

    def __check_init__(self):
        if self.parametrisation not in PARAMETRISATIONS:
            raise ValueError(f"parametrisation must be one of {PARAMETRISATIONS}, "
                             f"got {self.parametrisation!r}")

    # ---- charts ---------------------------------------------------------------------------
    def rotor(self, x) -> Rotor:
        """Hip rotor R₁ of a nominal state."""
        if self.parametrisation == "rotor":
            return Rotor(x[:4])
        if self.parametrisation == "bivector":
            return exp(Bivector(x[:3]))
        return axis_rotor(2, x[0]) * axis_rotor(1, x[1]) * axis_rotor(0, x[2])

    def _split(self, x):
        """(rotation part, θ₂, angular rate part, θ̇₂)."""
        k = 4 if self.parametrisation == "rotor" else 3
        return x[:k], x[k], x[k + 1:k + 4], x[k + 4]

    def retract(self, x, delta):
        if self.parametrisation != "rotor":
            return x + delta
        R = exp(Bivector(-0.5 * delta[:3])) * Rotor(x[:4])
        return jnp.concatenate([R.coeffs, x[4:] + delta[3:]])

    def local(self, x, y):
        if self.parametrisation != "rotor":
            return y - x
        rel = Rotor(y[:4]) * Rotor(x[:4]).reverse()
        rel = Rotor(rel.coeffs * jnp.where(rel.coeffs[0] < 0, -1.0, 1.0))
        return jnp.concatenate([-2.0 * log(rel).coeffs, y[4:] - x[4:]])

    def from_rotor(self, R: Rotor, theta2, rate, theta2_dot):
        """A nominal state from a rotor (rate: ω, ḃ or Euler rates per parametrisation)."""
        if self.parametrisation == "rotor":
            rot = R.coeffs
        elif self.parametrisation == "bivector":
            rot = log(R).coeffs
        else:
            rot = euler_zyx(R)
        return jnp.concatenate([rot, jnp.atleast_1d(theta2), rate, jnp.atleast_1d(theta2_dot)])

    # ---- process and measurement ----------------------------------------------------------
    def propagate(self, x):
        rot, th, rate, thd = self._split(x)
        if self.parametrisation == "rotor":
            rot = (exp(Bivector(-0.5 * self.dt * rate)) * Rotor(rot)).coeffs
        else:
            rot = rot + self.dt * rate
        return jnp.concatenate([rot, jnp.atleast_1d(th + self.dt * thd), rate, jnp.atleast_1d(thd)])

    def process_sqrt(self, dtype):
        """Q^½ (8, 8): white acceleration noise q per degree of freedom, whose (angle, rate)
        block q[[Δt³/3, Δt²/2], [Δt²/2, Δt]] has the Cholesky factor
        √(qΔt) [[Δt/√3, 0], [√3/2, ½]]."""
        dt = jnp.asarray(self.dt, dtype)
        scale = jnp.sqrt(jnp.asarray(self.process_noise, dtype) * dt)
        eye = jnp.eye(4, dtype=dtype)
        top = jnp.concatenate([dt / jnp.sqrt(3.0) * eye, jnp.zeros_like(eye)], axis=1)
        bottom = jnp.concatenate([jnp.sqrt(3.0) / 2 * eye, 0.5 * eye], axis=1)
        return scale * jnp.concatenate([top, bottom], axis=0)

    def markers_at(self, R: Rotor, theta2):
        """World marker positions (4, 3) for hip rotor R and knee angle θ₂: on rod 1
        (off-axis), knee, on rod 2 (off-axis), ankle (hip at the origin)."""
        x_a = jnp.zeros(3, R.dtype)
        x_b, x_c = two_rod_leg(x_a, R, theta2, self.d1, self.d2)
        side = R.apply(Vector(jnp.asarray([0.0, 0.0, self.offset], R.dtype))).coeffs
        return jnp.stack([0.5 * (x_a + x_b) + side, x_b, 0.5 * (x_b + x_c) + side, x_c])

    def observe(self, x):
        """Pixels (C·4·2,) of the markers of a nominal state."""
        return self.cameras.project(self.markers_at(self.rotor(x), self._split(x)[1])).reshape(-1)


def euler_zyx(R: Rotor):
    """(yaw, pitch, roll) with R = R_z(yaw) R_y(pitch) R_x(roll) (pitch ∈ [−π/2, π/2])."""
    M = R.as_matrix()
    pitch = jnp.arcsin(jnp.clip(-M[..., 2, 0], -1.0, 1.0))
    yaw = jnp.arctan2(M[..., 1, 0], M[..., 0, 0])
    roll = jnp.arctan2(M[..., 2, 1], M[..., 2, 2])
    return jnp.stack([yaw, pitch, roll], axis=-1)


class FilterState(NamedTuple):
    x: jnp.ndarray  # nominal state
    S: jnp.ndarray  # (8, 8) lower-triangular Cholesky factor of the error covariance


def ekf_step(model: TwoRodLegTracking, state: FilterState, y, mask) -> FilterState:
    """One predict + update. y: (M,) pixels, mask: (M,) True where observed."""
    x, S = state
    n = S.shape[0]
    zero = jnp.zeros(n, x.dtype)
    x_pred = model.propagate(x)
    F = jax.jacfwd(lambda d: model.local(x_pred, model.propagate(model.retract(x, d))))(zero)
    S_pred = tria(jnp.concatenate([F @ S, model.process_sqrt(x.dtype)], axis=1))

    mask = jnp.asarray(mask, x.dtype)
    H = jax.jacfwd(lambda d: model.observe(model.retract(x_pred, d)))(zero) * mask[:, None]
    z = (y - model.observe(x_pred)) * mask
    m = z.shape[0]
    R_sqrt = model.pixel_noise * jnp.eye(m, dtype=x.dtype)
    pre = jnp.block([[R_sqrt, H @ S_pred], [jnp.zeros((n, m), x.dtype), S_pred]])
    post = tria(pre)
    S_y, K_bar, S_upd = post[:m, :m], post[m:, :m], post[m:, m:]
    delta = K_bar @ jax.scipy.linalg.solve_triangular(S_y, z, lower=True)
    x_new = model.retract(x_pred, delta)
    G = jax.jacfwd(lambda d: model.local(x_new, model.retract(x_pred, d)))(delta)
    return FilterState(x_new, tria(G @ S_upd))


def run_ekf(model: TwoRodLegTracking, x0, S0, ys, masks):
    """Filter a sequence: ys (T, M), masks (T, M). Returns nominal states (T, dim)
    and covariance factors (T, 8, 8)."""
    def step(state, inputs):
        new = ekf_step(model, state, *inputs)
        return new, new

    _, out = jax.lax.scan(step, FilterState(jnp.asarray(x0), jnp.asarray(S0)), (ys, masks))
    return out.x, out.S


def rotation_error(R_est: Rotor, R_true: Rotor):
    """Angle (rad) of R_est R̃_true, in [0, π]: 2 atan2(|⟨·⟩₂|, |⟨·⟩₀|) (accurate near 0)."""
    rel = R_est * R_true.reverse()
    return 2.0 * jnp.arctan2(jnp.linalg.norm(rel.coeffs[..., 1:], axis=-1),
                             jnp.abs(rel.coeffs[..., 0]))


class TrackingSequence(NamedTuple):
    """Synthetic ground truth and observations for the two-rod leg."""

    t: jnp.ndarray  # (T,)
    rotor: Rotor  # batch (T,) hip rotors R₁(t)
    theta2: jnp.ndarray  # (T,)
    omega: jnp.ndarray  # (T, 3) spatial angular velocity
    theta2_dot: jnp.ndarray  # (T,)
    pixels: jnp.ndarray  # (T, M) noisy observations
    mask: jnp.ndarray  # (T, M) observed


def gimbal_lock_sequence(model: TwoRodLegTracking, steps: int = 200, seed: int = 0,
                         occlusion: float = 0.1, miss: float = 0.1,
                         speed: float = 1.0) -> TrackingSequence:
    """A hip motion that passes ``miss`` rad from the ZYX gimbal lock at mid-sequence t_m.

    R₁(t) = exp(B(t)) R_y(π/2 − miss), B(t) = −½ speed (ω₀(t − t_m) + ω₁ sin(2πf(t − t_m))),
    with ω₀ mostly about e₁, so the rod axis R₁e₁ sweeps past the vertical: the Euler
    yaw and roll must each turn by about π within a few milliseconds (exactly through the
    lock the lift would be smooth, with the pitch passing π/2). θ₂(t) = 0.8 + 0.4 sin(1.4πt).
    Pixel noise ``model.pixel_noise``; each marker view is occluded with probability
    ``occlusion``, and markers 3–4 are hidden from cameras 0–1 for 15 frames after t_m.
    """
    return _sequence(model, steps, seed, occlusion, miss, speed)


@functools.partial(jax.jit, static_argnames=("steps",))
def _sequence(model, steps, seed, occlusion, miss, speed):
    dt = model.dt
    t = jnp.arange(steps) * dt
    tm = 0.5 * steps * dt
    w0 = speed * jnp.asarray([2.0, 0.15, 0.4])
    w1 = speed * jnp.asarray([0.1, 0.3, -0.2])
    f = 0.6

    def rotor_at(s):
        b = -0.5 * (w0 * (s - tm) + w1 * jnp.sin(2 * jnp.pi * f * (s - tm)))
        return (exp(Bivector(b)) * axis_rotor(1, jnp.pi / 2 - miss, b.dtype)).coeffs

    R, R_dot = jax.vmap(lambda s: jax.jvp(rotor_at, (s,), (jnp.ones_like(s),)))(t)
    omega = jax.vmap(lambda r, rd: (-2.0 * (Rotor(rd) * Rotor(r).reverse())).coeffs[1:])(R, R_dot)
    theta2 = 0.8 + 0.4 * jnp.sin(1.4 * jnp.pi * t)
    theta2_dot = 0.4 * 1.4 * jnp.pi * jnp.cos(1.4 * jnp.pi * t)
    clean = jax.vmap(lambda r, th: model.cameras.project(model.markers_at(Rotor(r), th))
                     .reshape(-1))(R, theta2)
    key_noise, key_mask = jax.random.split(jax.random.PRNGKey(seed))
    pixels = clean + model.pixel_noise * jax.random.normal(key_noise, clean.shape)
    C = model.cameras.focal.shape[0]
    views = jax.random.uniform(key_mask, (steps, C, 4)) >= occlusion
    block = (t[:, None, None] >= tm) & (t[:, None, None] < tm + 15 * dt) \
        & (jnp.arange(C)[None, :, None] < 2) & (jnp.arange(4)[None, None, :] >= 2)
    views = views & ~block
    mask = jnp.repeat(views, 2, axis=-1).reshape(steps, -1)
    return TrackingSequence(t, Rotor(R), theta2, omega, theta2_dot, pixels, mask)


def track_sequence(model: TwoRodLegTracking, seq: TrackingSequence, S0=None):
    """Run the filter on a synthetic sequence from the true initial state (rates in the
    model's own coordinates: ω for "rotor", finite differences of the chart otherwise).
    Returns (nominal states (T, dim), hip rotation errors (T,) in rad)."""
    c0 = model.from_rotor(seq.rotor[0], seq.theta2[0], jnp.zeros(3), 0.0)
    c1 = model.from_rotor(seq.rotor[1], seq.theta2[1], jnp.zeros(3), 0.0)
    k = 4 if model.parametrisation == "rotor" else 3
    rate = seq.omega[0] if model.parametrisation == "rotor" else (c1 - c0)[:k] / model.dt
    x0 = model.from_rotor(seq.rotor[0], seq.theta2[0], rate, seq.theta2_dot[0])
    S0 = jnp.diag(jnp.asarray([0.05] * 4 + [0.5] * 4)) if S0 is None else S0
    xs, _ = _run_jit(model, x0, S0, seq.pixels, seq.mask)
    return xs, rotation_error(jax.vmap(model.rotor)(xs), seq.rotor)


_run_jit = jax.jit(run_ekf)
