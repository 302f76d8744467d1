"""Inverse dynamics from marker positions with rotational bivectors (Lasenby et al. §3).

The algorithm of §3, step by step (time is axis 0 of every array; one sample = one frame):

1. joint locations t_k and link rotations R_k from the markers of each link, in least
   squares (eq. 48: v_p = R_k e_p R̃_k + t_k, ``fit_link_motion``; several markers per
   link, weights to drop occluded ones); joint centres from two links' motion by
   ``joint_center`` when the e_p are only known relative to the marker cloud;
2. total rotations R_T = R_k r (r: principal axes → reference frame, assumption 5) and
   rotational bivectors B_T = log R_T (eq. 49), sign-continuous in time
   (``rotational_bivectors``);
3. derivatives Ḃ_T, B̈_T, ẗ by central differences (eq. 55) or Savitzky–Golay filters
   (``differentiate``);
4. Ω_S, Ω̇_S from B, Ḃ, B̈ (eqs. 43–47), CoM accelerations c̈ = c·Ω̇_S + (c·Ω_S)·Ω_S,
   inertial forces F = m(c̈ + ẗ) and torques τ = R_T[𝓘(Ω_B)×Ω_B + 𝓘(Ω̇_B)]R̃_T
   (eqs. 55–56, ``link_dynamics``);
5. equilibrium along a chain from its free end (eqs. 50–51 and their torque analogue,
   Luh–Walker–Paul): the force F(l) and moment N(l) that link l's parent exerts on it at
   its joint (``chain_wrenches``); for the whole system the external wrench
   (eqs. 52–54, ``external_wrench``).

Sign conventions and an erratum: with F(l) the force of the parent on link l, eq. 50,
F(l) − F(l+1) + m(l)g = m(l)ÿ(l), makes F(L+1) the force the chain's end exerts *on the
environment*. Eq. 52 as printed (ΣF(1) = m_b ÿ_b) omits both the central body's weight and
the sign of the chains' reaction on it; Newton's law for the whole system gives
Σ(external forces on the system) = Σ_all bodies m(ÿ − g), which is what
``external_wrench`` returns (tests: against MuJoCo's interaction force of the world on the
platform).
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from lietorch_cartan.ga.frames import rotor_from_vectors
from lietorch_cartan.ga.g3 import Bivector, Rotor, Vector, exp, log
from lietorch_cartan.ga.rigid_body import (angular_acceleration_from_bivector,
                                           angular_velocity_from_bivector, inertial_torque,
                                           point_acceleration)
from lietorch_cartan.groups.base import as_real

from .derivatives import central_difference, savgol_filter


def fit_link_motion(markers, offsets, weights=None):
    """Least-squares (R_k, t_k) with markers v_p ≈ R_k e_p R̃_k + t_k (eq. 48).

    markers: (..., P, 3); offsets e_p: (P, 3) (or broadcastable), the marker vectors from
    the joint in the reference frame; weights: (..., P) (0 for a missing marker) or None.
    Returns (Rotor with batch (...), t (..., 3)). Weighted centroids remove t, the rotor is
    the weighted absolute orientation of the centred clouds (``rotor_from_vectors``).
    """
    markers = as_real(markers, (jnp.shape(markers)[-2], 3), "fit_link_motion: markers")
    offsets = as_real(offsets, markers.shape[-2:], "fit_link_motion: offsets")
    w = jnp.ones(markers.shape[:-1], markers.dtype) if weights is None else \
        jnp.broadcast_to(jnp.asarray(weights, markers.dtype), markers.shape[:-1])
    wn = w / jnp.sum(w, axis=-1, keepdims=True)
    e_bar = jnp.sum(wn[..., None] * offsets, axis=-2)
    v_bar = jnp.sum(wn[..., None] * markers, axis=-2)
    R = rotor_from_vectors(offsets - e_bar[..., None, :], markers - v_bar[..., None, :], w)
    return R, v_bar - R.apply(Vector(e_bar)).coeffs


def joint_center(R_parent: Rotor, t_parent, R_child: Rotor, t_child, weights=None):
    """Joint centre from two links' motions (the symmetrical centre of rotation, SCoRE).

    Finds u, w (fixed in the parent's and the child's reference frames) minimising
    Σ_k |R_p,k u R̃_p,k + t_p,k − R_c,k w R̃_c,k − t_c,k|² (a linear least-squares problem
    in 6 unknowns) and returns (u, w, centre (T, 3) = the mean of both sides). For a hinge
    the centre is determined only up to a shift along the axis (the minimum-norm solution).
    """
    Mp, Mc = R_parent.as_matrix(), R_child.as_matrix()
    A = jnp.concatenate([Mp, -Mc], axis=-1).reshape(-1, 6)
    b = (jnp.asarray(t_child) - jnp.asarray(t_parent)).reshape(-1)
    if weights is not None:
        sw = jnp.sqrt(jnp.repeat(jnp.asarray(weights, A.dtype), 3))
        A, b = A * sw[:, None], b * sw
    x = jnp.linalg.lstsq(A, b)[0]
    u, w = x[:3], x[3:]
    centre = 0.5 * (jnp.einsum("kij,j->ki", Mp, u) + t_parent
                    + jnp.einsum("kij,j->ki", Mc, w) + t_child)
    return u, w, centre


def unwrap_rotors(R: Rotor) -> Rotor:
    """Flip signs along axis 0 so that consecutive rotors are on the same sheet
    (⟨R_k R̃_{k−1}⟩₀ ≥ 0): R and −R are the same rotation, their logs are not."""
    c = R.coeffs
    dots = jnp.sum(c[1:] * c[:-1], axis=-1)
    flips = jnp.cumprod(jnp.where(dots < 0, -1.0, 1.0).astype(c.dtype), axis=0)
    signs = jnp.concatenate([jnp.ones_like(flips[:1]), flips], axis=0)
    return Rotor(c * signs[..., None])


def rotational_bivectors(R_k: Rotor, r_principal: Rotor) -> Bivector:
    """B_T = log(R_k r) (eq. 49), along a sign-continuous rotor sequence (axis 0)."""
    return log(unwrap_rotors(R_k * r_principal))


def differentiate(x, dt, method: str = "savgol", window_length: int = 9, polyorder: int = 3):
    """(x, ẋ, ẍ) along axis 0: ``"central"`` (eq. 55, x unchanged) or ``"savgol"``
    (Savitzky–Golay smoothing and derivatives, mode 'interp')."""
    if method == "central":
        return x, central_difference(x, dt, 1), central_difference(x, dt, 2)
    if method != "savgol":
        raise ValueError(f"differentiate: method must be 'savgol' or 'central', got {method!r}")
    return tuple(savgol_filter(x, window_length, polyorder, deriv=d, delta=dt, axis=0)
                 for d in range(3))


class LinkDynamics(NamedTuple):
    """Per-frame kinematics and inertial wrench of one link (eqs. 55–56)."""

    omega: Bivector  # Ω_S, spatial angular velocity (coefficients: ω)
    omega_dot: Bivector  # Ω̇_S
    com: jnp.ndarray  # (T, 3) world CoM y = t + c
    com_acc: jnp.ndarray  # (T, 3) ÿ = c̈ + ẗ
    force: jnp.ndarray  # (T, 3) inertial force F = m ÿ
    torque: Bivector  # inertial torque about the CoM, τ = L̇ (coefficients: the vector)


def link_dynamics(B: Bivector, B_dot: Bivector, B_ddot: Bivector, t, t_ddot, com_local,
                  mass, inertia) -> LinkDynamics:
    """Eqs. 55–56 for one link: B (T,) its rotational bivectors (principal axes → world),
    t, ẗ (T, 3) its joint location and acceleration, ``com_local`` the CoM relative to the
    joint in principal axes, mass, inertia (3, 3) the principal inertia tensor."""
    R_T = exp(B)
    omega = angular_velocity_from_bivector(B, B_dot)
    omega_dot = angular_acceleration_from_bivector(B, B_dot, B_ddot)
    c = R_T.apply(Vector(jnp.broadcast_to(jnp.asarray(com_local, t.dtype), t.shape))).coeffs
    com_acc = point_acceleration(t + c, t, omega, omega_dot, t_ddot)
    R_rev = R_T.reverse()
    omega_b, omega_b_dot = R_rev.apply(omega), R_rev.apply(omega_dot)
    torque = inertial_torque(R_T, jnp.asarray(inertia, t.dtype), omega_b, omega_b_dot)
    return LinkDynamics(omega, omega_dot, t + c, com_acc, jnp.asarray(mass) * com_acc, torque)


def chain_wrenches(links, joints, end_point, masses, gravity, end_force=None, end_moment=None):
    """Joint forces and moments along a chain, from its free end (eqs. 50–51, torques alike).

    links: LinkDynamics of links 1…L (root to tip); joints: (L, T, 3) joint locations t(l);
    end_point: (T, 3) where the end force acts; end_force/end_moment: (T, 3) wrench the end
    exerts on the environment (default 0). Returns (F, N), each (L, T, 3): the force of the
    parent on link l and its moment about t(l):
    F(l) = F(l+1) + m(l)(ÿ(l) − g),
    N(l) = N(l+1) + τ(l) + (y(l) − t(l)) × F(l) + (t(l+1) − y(l)) × F(l+1).
    """
    gravity = jnp.asarray(gravity, joints.dtype)
    F_next = jnp.zeros_like(end_point) if end_force is None else end_force
    N_next = jnp.zeros_like(end_point) if end_moment is None else end_moment
    p_next = end_point
    forces, moments = [], []
    for l in reversed(range(len(links))):
        link = links[l]
        F = F_next + link.force - masses[l] * gravity
        arm = Vector(link.com - joints[l])
        N = (N_next + link.torque.coeffs + (arm ^ Vector(F)).coeffs
             + (Vector(p_next - link.com) ^ Vector(F_next)).coeffs)
        forces.append(F)
        moments.append(N)
        F_next, N_next, p_next = F, N, joints[l]
    return jnp.stack(forces[::-1]), jnp.stack(moments[::-1])


def external_wrench(links, masses, gravity, point):
    """Total external force and moment about ``point`` (T, 3) on a system of bodies
    (eqs. 52–54 with the central body among ``links``): Σ m(ÿ − g) and
    Σ [τ + (y − point) × m(ÿ − g)]."""
    gravity = jnp.asarray(gravity)
    force = sum(m * (lk.com_acc - gravity) for lk, m in zip(links, masses))
    moment = sum(lk.torque.coeffs
                 + (Vector(lk.com - point) ^ Vector(m * (lk.com_acc - gravity))).coeffs
                 for lk, m in zip(links, masses))
    return force, moment


class MarkerChain(NamedTuple):
    """What §3's assumptions 3–6 give: per body (0: the central body, 1…L: the chain from
    root to tip) the marker vectors from its joint in the reference frame, the rotation
    from its principal axes to the reference frame, its CoM relative to the joint in
    principal axes, mass and principal inertia tensor."""

    marker_offsets: tuple  # per body (P, 3)
    principal: Rotor  # batch (nb,)
    com_local: jnp.ndarray  # (nb, 3)
    mass: jnp.ndarray  # (nb,)
    inertia: jnp.ndarray  # (nb, 3, 3)


class MarkerInverseDynamics(NamedTuple):
    bivectors: jnp.ndarray  # (nb, T, 3) rotational bivectors B_T (smoothed for savgol)
    joints: jnp.ndarray  # (nb, T, 3) joint locations t
    links: tuple  # LinkDynamics per body
    forces: jnp.ndarray  # (L, T, 3) force of the parent on each chain link at its joint
    moments: jnp.ndarray  # (L, T, 3) its moment about the joint
    external_force: jnp.ndarray  # (T, 3) on the whole system (eqs. 52–54)
    external_moment: jnp.ndarray  # (T, 3) about the central body's joint point


def inverse_dynamics_from_markers(markers, dt, chain: MarkerChain, gravity=(0.0, 0.0, -9.81),
                                  method: str = "savgol", window_length: int = 9,
                                  polyorder: int = 3, weights=None) -> MarkerInverseDynamics:
    """The whole §3 pipeline for a central body with one chain (module docstring).

    markers: per body (T, P_b, 3); weights: per body (T, P_b) or None. The chain's free
    end exerts no wrench on the environment. Bodies are processed together (vmap; marker
    sets padded to the largest with zero weights). Jittable (``method``, sizes static).
    """
    nb = len(chain.marker_offsets)
    if len(markers) != nb:
        raise ValueError(f"{len(markers)} marker sets for {nb} bodies")
    P = max(np.shape(m)[-2] for m in markers)
    T = np.shape(markers[0])[0]

    def pad(x, n, value=0.0):
        x = jnp.asarray(x)
        width = [(0, 0)] * (x.ndim - 2) + [(0, n - x.shape[-2]), (0, 0)]
        return jnp.pad(x, width, constant_values=value)

    mk = jnp.stack([pad(m, P) for m in markers])
    off = jnp.stack([pad(o, P) for o in chain.marker_offsets])
    w = jnp.stack([pad((jnp.ones((T, np.shape(m)[-2])) if weights is None else
                        jnp.asarray(weights[b]))[..., None], P)[..., 0]
                   for b, m in enumerate(markers)]).astype(mk.dtype)
    gravity = jnp.asarray(gravity, mk.dtype)

    def body(mk, off, w, principal, com_local, mass, inertia):
        R, t = fit_link_motion(mk, off, w)
        B = rotational_bivectors(R, Rotor(principal)).coeffs
        B, B_dot, B_ddot = differentiate(B, dt, method, window_length, polyorder)
        t, _, t_ddot = differentiate(t, dt, method, window_length, polyorder)
        return B, t, link_dynamics(Bivector(B), Bivector(B_dot), Bivector(B_ddot), t, t_ddot,
                                   com_local, mass, inertia)

    B, joints, stacked = jax.vmap(body)(mk, off, w, chain.principal.coeffs,
                                        jnp.asarray(chain.com_local, mk.dtype),
                                        jnp.asarray(chain.mass, mk.dtype),
                                        jnp.asarray(chain.inertia, mk.dtype))
    links = tuple(jax.tree_util.tree_map(lambda x, b=b: x[b], stacked) for b in range(nb))
    mass = jnp.asarray(chain.mass, mk.dtype)
    forces, moments = chain_wrenches(links[1:], joints[1:], links[-1].com, mass[1:], gravity)
    force, moment = external_wrench(links, mass, gravity, joints[0])
    return MarkerInverseDynamics(B, joints, links, forces, moments, force, moment)
