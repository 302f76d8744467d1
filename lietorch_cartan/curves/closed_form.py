"""Closed-form curves of stationary acceleration (Selig §6–10) and counter-examples.

Every family is a function ``family(t, <parameters>) -> (G, V)``: the group element G(t) and
its spatial velocity V(t) = Ġ G⁻¹ (computed from the paper's formulas, not by differentiation).
``t`` may be a scalar or an array (the results then carry its shape as batch axes).

Stationarity means V̈ = G X G⁻¹ with X constant (eq. 59). Which parameter choices are
stationary: eq. 62, 63, 65, 66 always; the planar families (eqs. 82–85) always; eq. 86 only for
perpendicular (or parallel) axes; eq. 91 only for axes that are perpendicular and meet; the
Frenet–Serret motions when κ and τ are linear in arc length; Bishop's moves when k₁, k₂ are
linear. :func:`examples` lists named instances, including the counter-examples.

The Frenet–Serret and Bishop motions have no closed form (§9): G(t) is obtained by integrating
the frame equations Ġ = G ξ_b(t) (body twist ξ_b known in closed form) with a fixed-step
5th-order RKMK; ``n_steps`` sets the accuracy.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from typing import NamedTuple

import jax
import jax.numpy as jnp

from lietorch_cartan.groups import SE2, SE3, SO3, SU2, LieGroup

from .solvers import RKMK45, LieODETerm, fixed_step_solve, group_bracket

__all__ = [
    "Example",
    "bevel_gears",
    "bishop_motion",
    "coaxial_screw",
    "cubic_screw",
    "embed_se2",
    "example_jet",
    "examples",
    "frame_motion",
    "frame_velocity_jet",
    "frenet_serret_motion",
    "planar_cycloid",
    "planar_motion",
    "planar_spiral",
    "planar_trochoid",
    "product_of_exponentials",
    "screw",
    "translation_rotation",
    "translations",
    "two_screws",
]


def _mv(M, x):
    return jnp.einsum("...ij,...j->...i", M, x)


def _poly(coeffs: Sequence[float], t):
    """p(t) = Σ c_k t^k and p'(t)."""
    c = [jnp.asarray(ci, dtype=jnp.result_type(t, float)) for ci in coeffs]
    p = sum(ck * t**k for k, ck in enumerate(c))
    dp = sum(k * ck * t ** (k - 1) for k, ck in enumerate(c) if k > 0)
    return p, dp + jnp.zeros_like(p)


def _time(t):
    t = jnp.asarray(t)
    return t if jnp.issubdtype(t.dtype, jnp.floating) else t.astype(float)


def screw(direction, point=(0.0, 0.0, 0.0), pitch=0.0):
    """The twist (ω, q × ω + h ω) of a screw motion about the line through ``point`` along
    ``direction`` = ω (its length is the rate), pitch h. (..., 6)."""
    w = jnp.asarray(direction)
    q = jnp.broadcast_to(jnp.asarray(point, w.dtype), w.shape)
    return jnp.concatenate([w, jnp.cross(q, w) + jnp.asarray(pitch, w.dtype)[..., None] * w], -1)


def cubic_screw(t, X, c=(0.0, 0.0, 0.0), group: type[LieGroup] = SE3):
    """Eq. 62: G = exp(θ(t) X), θ = t³/6 + c₂t² + c₁t + c₀; V = θ̇ X, V̈ = X = G⁻¹V̈G.

    ``X`` (n,) in the tangent of ``group`` (any of SE3, SO3, SU2, SE2); ``c`` = (c₀, c₁, c₂).
    """
    t = _time(t)[..., None]
    theta, dtheta = _poly((c[0], c[1], c[2], 1.0 / 6.0), t)
    X = jnp.asarray(X, t.dtype)
    return group.exp(theta * X), dtheta * X


def translations(t, d, d1, d2, theta=(0.0, 0.0, 0.0, 1.0 / 6.0), phi1=(0.0, 0.0, 0.0),
                 phi2=(0.0, 0.0, 0.0)):
    """Eq. 63: the pure translation exp(θ t + φ₁ t₁ + φ₂ t₂) in SE3, θ cubic, φᵢ quadratic
    (coefficients lowest first); d, d1, d2 the translation directions t, t₁, t₂ (3,)."""
    t = _time(t)[..., None]
    p = jnp.zeros_like(t * jnp.zeros(3))
    dp = p
    for coeffs, direction in ((theta, d), (phi1, d1), (phi2, d2)):
        f, df = _poly(coeffs, t)
        direction = jnp.asarray(direction, t.dtype)
        p, dp = p + f * direction, dp + df * direction
    ident = SO3.identity(p.shape[:-1], p.dtype)
    return SE3(ident, p), jnp.concatenate([jnp.zeros_like(dp), dp], -1)


def coaxial_screw(t, direction, point=(0.0, 0.0, 0.0), theta1=(0.0, 0.0, 0.0, 1.0 / 6.0),
                  theta2=(0.0, 0.0, 0.0, 1.0 / 6.0)):
    """Eq. 65: G = exp(θ₁ ŝ_ω) exp(θ₂ ŝ_t), a rotation and a translation about/along the same
    line (through ``point``, along the unit ``direction``), θ₁, θ₂ cubics (lowest first)."""
    t = _time(t)[..., None]
    u = jnp.asarray(direction, t.dtype)
    u = u / jnp.linalg.norm(u)
    s_rot = screw(u, jnp.asarray(point, t.dtype))
    s_tr = jnp.concatenate([jnp.zeros_like(u), u])
    a, da = _poly(theta1, t)
    b, db = _poly(theta2, t)
    return SE3.exp(a * s_rot) @ SE3.exp(b * s_tr), da * s_rot + db * s_tr


def product_of_exponentials(t, s1, s2, group: type[LieGroup] = SE3, jet: bool = False):
    """G = exp(t s₁) exp(t s₂), V = s₁ + Ad(exp(t s₁)) s₂ (eqs. 66–67, 86–87, 91); with ``jet``
    also V̇ = Ad(exp(t s₁)) [s₁, s₂] and V̈ = Ad(exp(t s₁)) [s₁, [s₁, s₂]] (eqs. 68–69, 88–89).

    Stationary (eq. 59) iff [s₁, [s₁, s₂]] commutes with s₂ (Selig §8)."""
    t = _time(t)[..., None]
    s1 = jnp.asarray(s1, t.dtype)
    s2 = jnp.asarray(s2, t.dtype)
    E1 = group.exp(t * s1)
    Ad = E1.adjoint()
    G, V = E1 @ group.exp(t * s2), s1 + _mv(Ad, s2)
    if not jet:
        return G, V
    b = group_bracket(group, s1, s2)
    return G, V, _mv(Ad, b), _mv(Ad, group_bracket(group, s1, b))


def translation_rotation(t, v, omega, point=(0.0, 0.0, 0.0), jet: bool = False):
    """Eq. 66: G = exp(t ad(v)) exp(t ad(ω)), a translation with velocity v and a rotation with
    angular velocity ω about the line through ``point``; always stationary with X = 0.
    Cycloid (Fig. 1) when v ⟂ ω."""
    v = jnp.asarray(v, float)
    s1 = jnp.concatenate([jnp.zeros_like(v), v])
    return product_of_exponentials(t, s1, screw(jnp.asarray(omega, v.dtype), point), SE3, jet)


def bevel_gears(t, omega1, omega2, alpha1=1.0, alpha2=1.0, group: type[LieGroup] = SO3,
                jet: bool = False):
    """Eq. 86: G = exp(α₁t ω₁) exp(α₂t ω₂), two rotations about axes through the origin.
    Stationary iff ω₁ ⟂ ω₂ (bevel gears; α₁/α₂ the teeth ratio) or ω₁ ∥ ω₂; oblique axes are
    the counter-example. ``group``: SO3, SU2 (same coordinates) or SE3 (rotations about lines
    through the origin)."""
    w1 = alpha1 * jnp.asarray(omega1, float)
    w2 = alpha2 * jnp.asarray(omega2, float)
    if group is SE3:
        w1, w2 = screw(w1), screw(w2)
    return product_of_exponentials(t, w1, w2, group, jet)


def two_screws(t, direction1, point1, pitch1, direction2, point2, pitch2, jet: bool = False):
    """Eq. 91: G = exp(t s₁) exp(t s₂) for the screws s = (ω, q × ω + h ω). Stationary iff
    s₁ᵀ Q_p s₂ = 0 for all p, i.e. the axes are perpendicular and meet (pitches arbitrary,
    Fig. 2); perpendicular axes with an offset are the counter-example."""
    s1 = screw(jnp.asarray(direction1, float), point1, pitch1)
    s2 = screw(jnp.asarray(direction2, float), point2, pitch2)
    return product_of_exponentials(t, s1, s2, SE3, jet)


def planar_motion(t, alpha, beta=0.0, A=0.0, gamma=0.0, B=0.0, C=0.0, D=0.0, E=0.0, r=0.0,
                  delta=0.0, embed: bool = False):
    """Planar motions in canonical coordinates of the 2nd kind (eq. 70),
    G = exp(θ₁ s₁) exp(θ₂ s₂) exp(θ₃ s₃), with θ₃ = αt + β and (eqs. 82–85)

        θ₁ = A cos(αt + γ) + Bt + C − (r t/α²) cos(αt + β + δ),
        θ₂ = A sin(αt + γ) + Dt + E − (r t/α²) sin(αt + β + δ),

    V = (θ̇₃, θ̇₁ + θ̇₃θ₂, θ̇₂ − θ̇₃θ₁) (eq. 75), X = r cos δ s₁ + r sin δ s₂ (eq. 78; the
    phase of the particular integral eqs. 84–85 is γ = δ). SE2, or SE3 with ``embed``.
    """
    t = _time(t)
    at = alpha * t
    phi = at + beta + delta
    k = -r / alpha**2
    th3, dth3 = at + beta, alpha + jnp.zeros_like(t)
    th1 = A * jnp.cos(at + gamma) + B * t + C + k * t * jnp.cos(phi)
    th2 = A * jnp.sin(at + gamma) + D * t + E + k * t * jnp.sin(phi)
    dth1 = -A * alpha * jnp.sin(at + gamma) + B + k * (jnp.cos(phi) - alpha * t * jnp.sin(phi))
    dth2 = A * alpha * jnp.cos(at + gamma) + D + k * (jnp.sin(phi) + alpha * t * jnp.cos(phi))
    G = SE2.from_rotation_translation(th3, jnp.stack([th1, th2], -1))
    V = jnp.stack([dth3, dth1 + dth3 * th2, dth2 - dth3 * th1], -1)
    return embed_se2(G, V) if embed else (G, V)


def planar_cycloid(t, alpha, B, D, beta=0.0, C=0.0, E=0.0, embed: bool = False):
    """Eqs. 82–83 with A = 0: all θᵢ linear, a circle rolling on a line (cycloids, Fig. 1)."""
    return planar_motion(t, alpha, beta, B=B, C=C, D=D, E=E, embed=embed)


def planar_trochoid(t, alpha, A, gamma=0.0, beta=0.0, C=0.0, E=0.0, embed: bool = False):
    """Eqs. 82–83 with B = D = 0: a circle rolling on a circle (trochoids)."""
    return planar_motion(t, alpha, beta, A=A, gamma=gamma, C=C, E=E, embed=embed)


def planar_spiral(t, alpha, r, delta=0.0, beta=0.0, embed: bool = False):
    """Eqs. 84–85: the particular integral for X = r(cos δ s₁ + sin δ s₂) ≠ 0, a circle
    rolling on a uniform spiral."""
    return planar_motion(t, alpha, beta, r=r, delta=delta, embed=embed)


def embed_se2(G: SE2, V):
    """SE(2) → SE(3): rotation about z, translation in the xy-plane; (ω, vx, vy) →
    (0, 0, ω, vx, vy, 0)."""
    theta = jnp.arctan2(G.unit_complex[..., 1], G.unit_complex[..., 0])
    z = jnp.zeros_like(theta)
    R = SO3.exp(jnp.stack([z, z, theta], -1))
    p = jnp.concatenate([G.translation, z[..., None]], -1)
    V3 = jnp.stack([z, z, V[..., 0], V[..., 1], V[..., 2], z], -1)
    return SE3(R, p), V3


def frame_motion(t, body_twist: Callable, G0: SE3 | None = None, n_steps: int = 256, args=None):
    """The motion with body twist ξ_b(t) = G⁻¹Ġ: Ġ = G ξ_b(t), G(0) = G0 (default identity),
    i.e. the spatial form Ġ = (Ad(G) ξ_b) G integrated by ``n_steps`` fixed RKMK45 steps from 0
    to t. ``body_twist(s, args) -> (6,)``. Returns (G(t), V(t) = Ad(G(t)) ξ_b(t))."""
    t = _time(t)
    if t.ndim > 0:
        flat = jax.vmap(lambda s: frame_motion(s, body_twist, G0, n_steps, args))(t.reshape(-1))
        return jax.tree_util.tree_map(lambda x: x.reshape(t.shape + x.shape[1:]), flat)
    G0 = SE3.identity(dtype=t.dtype) if G0 is None else G0
    term = LieODETerm(lambda s, G, a: _mv(G.adjoint(), body_twist(s, a)))
    G = fixed_step_solve(RKMK45(), term, G0, jnp.zeros_like(t), t, n_steps, args)
    return G, _mv(G.adjoint(), body_twist(t, args))


def frame_velocity_jet(G: SE3, xi, dxi, ddxi):
    """(V, V̇, V̈) of a motion with body twist ξ_b from ξ_b, ξ̇_b, ξ̈_b at G:
    V = Ad(G) ξ_b, V̇ = Ad(G) ξ̇_b, V̈ = Ad(G)(ξ̈_b + [ξ_b, ξ̇_b]); hence
    G⁻¹V̈G = ξ̈_b + [ξ_b, ξ̇_b] (the general form of eqs. 102 and 112)."""
    Ad = G.adjoint()
    return _mv(Ad, xi), _mv(Ad, dxi), _mv(Ad, ddxi + group_bracket(SE3, xi, dxi))


def _affine_twist(s, ab):
    a, b = ab
    return a + s * b


@functools.partial(jax.jit, static_argnames=("n_steps", "jet"))
def _affine_frame_motion(t, a, b, G0, n_steps: int, jet: bool):
    a = jnp.asarray(a, _time(t).dtype)
    b = jnp.asarray(b, a.dtype)
    G, V = frame_motion(t, _affine_twist, G0, n_steps, (a, b))
    if not jet:
        return G, V
    s = _time(t)[..., None]
    return (G,) + frame_velocity_jet(G, a + s * b, jnp.broadcast_to(b, V.shape), jnp.zeros_like(V))


def frenet_serret_motion(t, kappa=(1.0, 0.5), tau=(0.0, 1.0), G0: SE3 | None = None,
                         n_steps: int = 256, jet: bool = False):
    """Frenet–Serret motion (§9, eqs. 92–98): the frame (t | n | b) carried along the unit-speed
    curve with curvature κ = kappa[0] + kappa[1] s and torsion τ = tau[0] + tau[1] s; body twist
    ((τ, 0, κ), (1, 0, 0)) (the Darboux vector in the body). Stationary (eq. 102) exactly when κ,
    τ are linear, as here. Fig. 3: κ = t/2 + 1, τ = t (the defaults). Returns (G, V), or
    (G, V, V̇, V̈) with ``jet`` (:func:`frame_velocity_jet`)."""
    a = (tau[0], 0.0, kappa[0], 1.0, 0.0, 0.0)
    b = (tau[1], 0.0, kappa[1], 0.0, 0.0, 0.0)
    return _affine_frame_motion(t, a, b, G0, n_steps, jet)


def bishop_motion(t, k1=(1.0, 0.5), k2=(0.5, -0.25), G0: SE3 | None = None, n_steps: int = 256,
                  jet: bool = False):
    """Bishop's move (§10, eqs. 103–109): the frame (t | n₁ | n₂) with k₁ = k1[0] + k1[1] s,
    k₂ = k2[0] + k2[1] s; body twist ((0, −k₂, k₁), (1, 0, 0)). Stationary for linear k₁, k₂
    (eq. 112); the curve lies on a sphere when α₀β₁ − α₁β₀ ≠ 0. ``jet`` as for Frenet–Serret."""
    a = (0.0, -k2[0], k1[0], 1.0, 0.0, 0.0)
    b = (0.0, -k2[1], k1[1], 0.0, 0.0, 0.0)
    return _affine_frame_motion(t, a, b, G0, n_steps, jet)


class Example(NamedTuple):
    """A named closed-form curve: ``curve(t) -> (G, V)`` in ``group``; ``stationary``: whether
    Selig's analysis says it is a curve of stationary acceleration."""

    name: str
    equation: str
    group: type[LieGroup]
    curve: Callable
    stationary: bool
    #: t ↦ (G, V, V̇, V̈) where the derivatives are known in closed form (else None)
    jet: Callable | None = None


def example_jet(example: Example, ts):
    """(G, V, V̇, V̈) of an example at the times ``ts`` (T,): its closed-form jet where it has
    one, else V̇, V̈ by forward-mode autodiff of the closed-form V(t)."""
    if example.jet is not None:
        return example.jet(ts)
    V = lambda t: example.curve(t)[1]  # noqa: E731
    dV = jax.jacfwd(V)

    def jet(t):
        G, v = example.curve(t)
        return G, v, dV(t), jax.jacfwd(dV)(t)

    return jax.jit(jax.vmap(jet))(ts)


def _pexp(name, equation, group, family, params, stationary) -> Example:
    """An Example of a product-of-exponentials family, with its closed-form jet."""
    return Example(name, equation, group, lambda t: family(t, *params), stationary,
                   lambda t: family(t, *params, jet=True))


def examples() -> list[Example]:
    """Named instances of every family (generic parameters), the counter-examples last."""
    e3 = jnp.array([0.0, 0.0, 1.0])
    oblique = jnp.array([0.6, 0.0, 0.8])
    X6 = jnp.array([0.3, -0.4, 0.5, 0.2, 0.7, -0.1])
    X3 = jnp.array([0.4, -0.7, 0.5])
    return [
        Example("cubic screw", "62", SE3, lambda t: cubic_screw(t, X6, (0.1, 0.5, -0.2)), True),
        Example("cubic rotation", "62", SO3, lambda t: cubic_screw(t, X3, (0.0, 0.3, 0.1), SO3),
                True),
        Example("cubic rotation", "62", SU2, lambda t: cubic_screw(t, X3, (0.0, 0.3, 0.1), SU2),
                True),
        Example("cubic planar screw", "62", SE2,
                lambda t: cubic_screw(t, jnp.array([0.8, 0.3, -0.5]), (0.2, 0.4, 0.1), SE2), True),
        Example("translations", "63", SE3,
                lambda t: translations(t, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.3, 1.0],
                                       (0.1, 0.2, -0.3, 0.4), (0.0, 0.5, 0.2), (0.3, -0.1, 0.6)),
                True),
        Example("coaxial screw", "65", SE3,
                lambda t: coaxial_screw(t, [1.0, 2.0, 2.0], [0.5, -0.2, 0.3],
                                        (0.0, 0.4, 0.1, 0.2), (0.1, -0.3, 0.2, 0.15)), True),
        _pexp("cycloid: translation x rotation", "66", SE3, translation_rotation,
              ([1.0, 0.0, 0.0], [0.0, 0.0, 1.5], [0.0, 0.5, 0.0]), True),
        _pexp("translation x rotation, oblique", "66", SE3, translation_rotation,
              ([0.6, 0.2, 0.8], [0.3, -1.0, 0.7], [0.2, 0.0, 0.0]), True),
        Example("planar cycloid", "70, 82-83 (A=0)", SE2,
                lambda t: planar_cycloid(t, 1.3, 0.8, 0.4, beta=0.2, C=0.1, E=-0.3), True),
        Example("planar trochoid", "70, 82-83 (B=D=0)", SE2,
                lambda t: planar_trochoid(t, 1.1, 0.7, gamma=0.4, beta=-0.3, C=0.2, E=0.1), True),
        Example("planar spiral", "70, 84-85", SE2,
                lambda t: planar_spiral(t, 1.2, 0.6, delta=0.5, beta=0.3), True),
        Example("planar trochoid + spiral, in SE(3)", "70, 82-85", SE3,
                lambda t: planar_motion(t, 0.9, 0.1, A=0.5, gamma=0.2, B=0.3, C=0.1, D=-0.2,
                                        E=0.4, r=0.4, delta=-0.6, embed=True), True),
        _pexp("bevel gears, perpendicular axes", "86", SO3, bevel_gears,
              (e3, [1.0, 0.0, 0.0], 1.2, 0.7), True),
        _pexp("bevel gears, perpendicular axes", "86", SU2, bevel_gears,
              (e3, [0.0, 1.0, 0.0], 0.9, 1.4, SU2), True),
        _pexp("bevel gears, perpendicular axes", "86", SE3, bevel_gears,
              (e3, [0.6, 0.8, 0.0], 1.0, 1.3, SE3), True),
        _pexp("perpendicular screws meeting", "91", SE3, two_screws,
              ([1.0, 0.0, 0.0], [0.2, 0.3, -0.1], 0.0, [0.0, 0.0, 1.2], [0.2, 0.3, -0.1], 0.5),
              True),
        Example("Frenet-Serret, kappa = t/2 + 1, tau = t", "92-102", SE3,
                lambda t: frenet_serret_motion(t), True,
                lambda t: frenet_serret_motion(t, jet=True)),
        Example("Bishop's move, k1, k2 linear", "103-112", SE3, lambda t: bishop_motion(t), True,
                lambda t: bishop_motion(t, jet=True)),
        _pexp("bevel gears, oblique axes", "86 (counter-example)", SO3, bevel_gears,
              (e3, oblique, 1.2, 0.7), False),
        _pexp("perpendicular screws, offset axes", "91 (counter-example)", SE3, two_screws,
              ([1.0, 0.0, 0.0], [0.0, 0.0, 0.0], 0.0, [0.0, 0.0, 1.2], [0.0, 0.6, 0.0], 0.5),
              False),
    ]
