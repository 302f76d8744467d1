"""Marker-based inverse dynamics with a ball-jointed leg: markers from MuJoCo (``hip="ball"``)
→ link rotors (eq. 48) → joint states of the tree model loaded from the same MJCF
(`mocap.joint_states`) → ``dynamics.rnea``, against MuJoCo's qpos, qvel, qacc and
qfrc_inverse; and the Lasenby chain moment at the hip against the ball joint's torque.

Sign and frame conventions: ``inverse_dynamics_from_markers(...).moments[0]`` is the moment of
the platform on the thigh about the hip centre in world axes, N; the ball joint's torque
(MuJoCo's qfrc_inverse, the toolkit's rnea) is dual to ω in the thigh frame, so
τ · ω = N · (R ω) gives τ = Rᵀ N with R the thigh's orientation: the same moment on the child.
"""

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from lietorch_cartan import dynamics
from lietorch_cartan.ga.g3 import Rotor
from lietorch_cartan.mocap import (add_marker_noise, fit_link_motion, joint_states,
                                   leg_marker_chain, leg_recovery, savgol_weights, simulate_leg)
from lietorch_cartan.mocap.synthetic import LegMotion, leg_mjcf
from lietorch_cartan.models import from_mjcf

RATE, DURATION = 100.0, 2.0
SIGMA = 0.0005  # marker noise (m)


@pytest.fixture(scope="module")
def leg():
    data = simulate_leg(DURATION, RATE, hip="ball")
    return data, from_mjcf(leg_mjcf("ball")), leg_marker_chain(data)


def test_ball_hip_ground_truth_is_the_hinge_hip(leg):
    """The ball hip's quaternion q_x ⊗ q_y ⊗ q_z of the hinge angles, with its analytic ω, ω̇
    (``LegMotion.ball``), is the three-hinge motion: the same markers and wrenches, and
    each hinge torque is its axis · the ball's moment R τ_ball (R: the thigh axes)."""
    ball = leg[0]
    hinges = simulate_leg(DURATION, RATE)
    scale = np.abs(hinges.joint_torque).max()
    assert max(np.abs(a - b).max() for a, b in zip(ball.markers, hinges.markers)) < 1e-12
    assert np.abs(ball.moment - hinges.moment).max() < 1e-12 * scale
    N = np.einsum("tki,tk->ti", ball.joint_axis[:, 1:4], ball.joint_torque[:, 1:4])
    tau = np.einsum("tji,ti->tj", hinges.joint_axis[:, 1:4], N)
    assert np.abs(tau - hinges.joint_torque[:, 1:4]).max() < 1e-12 * scale
    keep = [0, 4, 5]  # slide, knee, ankle
    assert np.abs(ball.joint_torque[:, keep] - hinges.joint_torque[:, keep]).max() < 1e-12 * scale


@jax.jit
def _fit(markers, chain):
    fits = [fit_link_motion(mk, off) for mk, off in zip(markers, chain.marker_offsets)]
    return Rotor(jnp.stack([f[0].coeffs for f in fits])), jnp.stack([f[1] for f in fits])


@functools.partial(jax.jit, static_argnames=("filters",))
def _states(model, R, t, dt, filters):
    return tuple(joint_states(model, R, t, dt, *f) for f in filters)


@jax.jit
def _rnea(model, s, gravity):
    return dynamics.rnea(model, s.q, s.v, s.a, gravity=gravity)


def recover(leg, markers, filters):
    """markers → the fitted rotors (4, T) and per filter (method, window, polyorder) of
    ``differentiate`` (JointStates, τ (T, 6)), as NumPy (one compilation per filters)."""
    data, model, chain = leg
    R, t = _fit(tuple(jnp.asarray(m) for m in markers), chain)
    out = []
    for s in _states(model, R, t, float(data.t[1] - data.t[0]), filters):
        tau = _rnea(model, s, jnp.asarray(data.gravity))
        out.append((jax.tree_util.tree_map(np.asarray, s), np.asarray(tau)))
    return R, out


def hip_error(q, q_ref):
    """Rotation vector (T, 3) of the hip error in the thigh frame, q = q_ref exp(δφ)."""
    return (Rotation.from_quat(q_ref[:, 1:5], scalar_first=True).inv()
            * Rotation.from_quat(q[:, 1:5], scalar_first=True)).as_rotvec()


def coordinate_error(q, q_ref):
    """(T, 6) errors in the velocity coordinates: slide, hip δφ, knee, ankle."""
    return np.concatenate([q[:, :1] - q_ref[:, :1], hip_error(q, q_ref),
                           q[:, 5:] - q_ref[:, 5:]], 1)


def rms(x, s):
    return np.sqrt(np.mean(np.asarray(x)[s] ** 2, 0))


def gain_error(window, polyorder, deriv, frequency, dt):
    """|H(ω)/(iω)^d − 1|: the relative error of the interior Savitzky–Golay d-th derivative of
    a sinusoid of the given frequency (Hz), the filter's bias."""
    j = np.arange(window) - window // 2
    w = 2 * np.pi * frequency
    H = np.sum(savgol_weights(window, polyorder, deriv)[0] * np.exp(1j * w * j * dt)) / dt**deriv
    return abs(H / (1j * w) ** deriv - 1)


def hip_moment_in_thigh_frame(leg, markers, R, window, polyorder):
    """Rᵀ N: the Lasenby chain moment at the hip (world) in the fitted thigh frame (T, 3)."""
    out = leg_recovery(leg[0], "savgol", window, polyorder)(tuple(jnp.asarray(m) for m in markers))
    return np.einsum("tji,tj->ti", np.asarray(R[1].as_matrix()), np.asarray(out.moments[0]))


def test_ball_leg_noise_free(leg):
    """No noise: the marker → joint map is exact and the only error is the Savitzky–Golay
    bias (degree 4, 9 samples at 100 Hz), the filter's gain error at the motion's highest
    frequency, 2.3 Hz: ≤ 2.9e-4 for ẋ, 1.7e-4 for ẍ, 1.4e-6 for x."""
    data, _, _ = leg
    window, polyorder = 9, 4
    R, [(raw, _), (s, tau)] = recover(leg, data.markers, (("central", window, polyorder),
                                                          ("savgol", window, polyorder)))
    assert np.abs(coordinate_error(raw.q, data.q)).max() < 1e-12
    interior = slice(window // 2, -(window // 2))
    dt, f_max = data.t[1] - data.t[0], LegMotion.default().frequency.max()
    bias = [gain_error(window, polyorder, d, f_max, dt) for d in range(3)]
    # |q| = 1 components: the angle error is at most twice the smoothed components' error
    assert np.linalg.norm(hip_error(s.q, data.q), axis=-1)[interior].max() < 2 * bias[0]
    # spectrum of the 1-DoF coordinates ≤ 2.3 Hz: relative RMS ≤ the gain error there; the
    # hip (quaternion: harmonics of the angles) and τ (nonlinear in q, v, a) within 1.5×
    tol = 1.5 * max(bias[1:])
    rel = lambda x, ref: rms(x - ref, interior) / rms(ref, interior)  # noqa: E731
    assert np.all(rel(s.v, data.v) < tol), rel(s.v, data.v)
    assert np.all(rel(s.a, data.a) < tol), rel(s.a, data.a)
    assert np.all(rel(tau, data.joint_torque) < tol), rel(tau, data.joint_torque)
    # the same physical moment from the Lasenby chain (its own bias: the filter on each
    # link's bivector and joint location, §3 step 3)
    N = hip_moment_in_thigh_frame(leg, data.markers, R, window, polyorder)
    assert np.all(rel(N, data.joint_torque[:, 1:4]) < 2 * tol)
    assert np.all(rel(N, tau[:, 1:4]) < 2 * tol)


def kabsch_covariance(offsets, sigma):
    """σ² A⁻¹, A = Σ_p (|r_p|² I − r_p r_pᵀ) (r_p the centred offsets): the covariance of
    the fitted rotation's body-frame error δφ, R̂ = R exp(δφ), for i.i.d. marker noise σ."""
    r = offsets - offsets.mean(0)
    A = np.sum(np.sum(r * r, -1)) * np.eye(3) - r.T @ r
    return sigma**2 * np.linalg.inv(A)


def raw_noise_covariance(data, chain, sigma):
    """(T, 6, 6) covariance of the unsmoothed coordinate errors (``coordinate_error``) to
    first order: slide δt_y = δv̄_y + (R[ē]× δφ_platform)_y, hip δφ_thigh − Jᵀ δφ_platform
    (J the hip rotation), knee n · (δφ_shank − δφ_thigh), ankle n · (δφ_foot − δφ_shank)."""
    offsets = [np.asarray(o) for o in chain.marker_offsets]
    cov = [kabsch_covariance(o, sigma) for o in offsets]
    e_bar = offsets[0].mean(0)
    ex = np.cross(np.eye(3), e_bar)  # [ē]×: row i is e_i × ē
    T = len(data.t)
    Sigma = np.zeros((15, 15))
    Sigma[:3, :3] = sigma**2 / len(offsets[0]) * np.eye(3)
    for k in range(4):
        Sigma[3 + 3 * k:6 + 3 * k, 3 + 3 * k:6 + 3 * k] = cov[k]
    J = Rotation.from_quat(data.q[:, 1:5], scalar_first=True).as_matrix()
    Rp = Rotation.from_quat(data.rotation[:, 0], scalar_first=True).as_matrix()
    y, n = np.array([0.0, 1.0, 0.0]), np.array([0.0, 1.0, 0.0])  # slide and hinge axes
    G = np.zeros((T, 6, 15))
    G[:, 0, :3] = y
    G[:, 0, 3:6] = np.einsum("i,tij,jk->tk", y, Rp, ex)
    G[:, 1:4, 3:6] = -np.swapaxes(J, 1, 2)
    G[:, 1:4, 6:9] = np.eye(3)
    G[:, 4, 6:9], G[:, 4, 9:12] = -n, n
    G[:, 5, 9:12], G[:, 5, 12:15] = -n, n
    return G @ Sigma @ np.swapaxes(G, 1, 2)


def test_ball_leg_with_marker_noise(leg):
    """0.5 mm marker noise: the errors are the filter's bias plus its noise gain ‖c_d‖/h^d
    (interior weights) on the coordinates' per-frame noise, white in time and predicted
    from the marker geometry (Kabsch covariance); accelerations carry it to τ through
    M(q) (velocity terms and the hip's ω × δφ neglected). The measured RMS errors of q (the
    hip: its rotation-vector error), v, a and τ agree with sqrt(bias² + noise²) to the
    scatter of an RMS over 171 samples correlated across the 31-sample window (≈ 10
    independent: ±25 % per σ; bounds 0.5–1.5)."""
    data, model, chain = leg
    noisy = add_marker_noise(data.markers, SIGMA, seed=4)
    dt = data.t[1] - data.t[0]
    window, polyorder = 31, 4
    filters = (("central", window, polyorder), ("savgol", window, polyorder))
    _, [_, (clean, tau_clean)] = recover(leg, data.markers, filters)
    _, [(raw, _), (s, tau)] = recover(leg, noisy, filters)
    cov = raw_noise_covariance(data, chain, SIGMA)
    var = np.diagonal(cov, 0, 1, 2)
    measured = rms(coordinate_error(raw.q, data.q), slice(None))
    predicted = np.sqrt(np.mean(var, 0))
    assert np.all(np.abs(measured / predicted - 1) < 0.2), measured / predicted  # 201 samples
    interior = slice(window // 2, -(window // 2))
    gain = [np.linalg.norm(savgol_weights(window, polyorder, d)[0]) / dt**d for d in range(3)]
    M = np.asarray(dynamics.mass_matrix(model, jnp.asarray(data.q)))
    # per quantity: (error with noise, error without (the bias), predicted noise variance)
    cases = {
        "q": (coordinate_error(s.q, data.q), coordinate_error(clean.q, data.q), gain[0]**2 * var),
        "v": (s.v - data.v, clean.v - data.v, gain[1] ** 2 * var),
        "a": (s.a - data.a, clean.a - data.a, gain[2] ** 2 * var),
        "tau": (tau - data.joint_torque, tau_clean - data.joint_torque,
                gain[2] ** 2 * np.einsum("tij,tjk,tik->ti", M, cov, M))}
    for key, (err, bias, noise_var) in cases.items():
        expected = np.sqrt(rms(bias, interior) ** 2 + np.mean(noise_var[interior], 0))
        ratio = rms(err, interior) / expected
        assert np.all((ratio > 0.5) & (ratio < 1.5)), (key, ratio)


def test_joint_states_rejects_wrong_inputs(leg):
    model = leg[1]
    R = Rotor.identity((4, 5))
    with pytest.raises(ValueError, match=r"\(nb, T\) and \(nb, T, 3\)"):
        joint_states(model, R, np.zeros((3, 5, 3)), 0.01)
    free = from_mjcf('<mujoco><worldbody><body><freejoint name="base"/>'
                     '<inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/></body></worldbody>'
                     '</mujoco>')
    with pytest.raises(ValueError, match="free joint 'base'"):
        joint_states(free, Rotor.identity((1, 5)), np.zeros((1, 5, 3)), 0.01)
