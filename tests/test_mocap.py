"""Marker-based inverse dynamics (Lasenby §3), Savitzky–Golay derivatives, and the
square-root EKF tracker (eq. 8) with its Euler-angle twin."""


import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.signal import savgol_filter as scipy_savgol
from scipy.spatial.transform import Rotation

from lietorch_cartan.dynamics import rnea
from lietorch_cartan.mocap import (MODES, Cameras, TwoRodLegTracking, add_marker_noise,
                                   central_difference, ekf_step, fit_link_motion,
                                   gimbal_lock_sequence, joint_center, leg_recovery,
                                   recovery_errors, run_ekf, savgol_filter, simulate_leg,
                                   track_sequence, tria)
from lietorch_cartan.mocap.ekf import FilterState
from lietorch_cartan.mocap.synthetic import HIP_HEIGHT, JOINT_LINK, LINKS, LegMotion
from lietorch_cartan.models import Model, Topology

RNG = np.random.default_rng(55)


# ---- Savitzky–Golay and central differences -----------------------------------------------

@pytest.mark.parametrize("mode", MODES)
def test_savgol_matches_scipy(mode):
    x = RNG.normal(size=(3, 40, 2))
    worst = 0.0
    for window in (1, 2, 3, 4, 5, 8, 11, 12, 21):
        for polyorder in range(min(window, 5)):
            for deriv in range(polyorder + 2):
                for axis, delta in ((1, 0.3), (-1, 1.0), (0, 2.0)):
                    if mode == "interp" and window > x.shape[axis]:
                        continue
                    ref = scipy_savgol(x, window, polyorder, deriv=deriv, delta=delta,
                                       axis=axis, mode=mode, cval=0.7)
                    got = savgol_filter(x, window, polyorder, deriv=deriv, delta=delta,
                                        axis=axis, mode=mode, cval=0.7)
                    err = np.abs(np.asarray(got) - ref).max() / max(1.0, np.abs(ref).max())
                    worst = max(worst, err)
    assert worst <= 1e-12, worst


def test_savgol_float32_jit_grad_and_errors():
    x = RNG.normal(size=50)
    f = jax.jit(lambda x, d: savgol_filter(x, 7, 3, deriv=1, delta=d))
    y32 = f(x.astype(np.float32), np.float32(0.1))
    assert y32.dtype == jnp.float32
    assert np.allclose(y32, scipy_savgol(x, 7, 3, deriv=1, delta=0.1), atol=1e-4)
    g = jax.grad(lambda d: jnp.sum(f(jnp.asarray(x), d)))(0.1)  # traced delta
    assert np.isclose(g, -np.sum(scipy_savgol(x, 7, 3, deriv=1, delta=0.1)) / 0.1)
    with pytest.raises(ValueError, match="polyorder"):
        savgol_filter(x, 5, 5)
    with pytest.raises(ValueError, match="mode"):
        savgol_filter(x, 5, 2, mode="reflect")
    with pytest.raises(ValueError, match="window_length must be at most"):
        savgol_filter(x[:4], 5, 2)
    with pytest.raises(TypeError, match="window_length"):
        savgol_filter(x, 5.0, 2)


def test_central_difference_eq55():
    x = RNG.normal(size=(30, 3))
    assert np.allclose(central_difference(x, 0.1), np.gradient(x, 0.1, axis=0, edge_order=2))
    t = np.linspace(0, 1, 12)
    cubic = 1 + 2 * t - 3 * t**2 + 0.5 * t**3
    assert np.allclose(central_difference(cubic, t[1], 2, axis=0), -6 + 3 * t, atol=1e-9)


# ---- markers → link poses and joints ------------------------------------------------------

def test_fit_link_motion_least_squares():
    r = Rotation.random(200, random_state=RNG)
    t = RNG.normal(size=(200, 3))
    offsets = RNG.normal(size=(4, 3)) * 0.1
    markers = np.einsum("nij,pj->npi", r.as_matrix(), offsets) + t[:, None]
    R, tt = fit_link_motion(markers, offsets)
    assert np.allclose(R.as_matrix(), r.as_matrix(), atol=1e-12)
    assert np.allclose(tt, t, atol=1e-12)
    # an occluded marker (weight 0) with garbage coordinates changes nothing
    bad = markers.copy()
    bad[:, 2] = 1e3
    w = np.ones((200, 4))
    w[:, 2] = 0
    R2, t2 = fit_link_motion(bad, offsets, w)
    assert np.allclose(R2.as_matrix(), r.as_matrix(), atol=1e-12) and np.allclose(t2, t, atol=1e-12)
    # noisy: the rotation is scipy's weighted Kabsch on the centred clouds
    noisy = markers + 0.01 * RNG.normal(size=markers.shape)
    R3, _ = fit_link_motion(noisy, offsets)
    for k in range(5):
        ref, _ = Rotation.align_vectors(noisy[k] - noisy[k].mean(0), offsets - offsets.mean(0))
        assert np.allclose(R3.as_matrix()[k], ref.as_matrix(), atol=1e-10)


@pytest.fixture(scope="module")
def leg_100hz():
    return simulate_leg(3.0, 100.0)


def test_synthetic_ground_truth_is_consistent(leg_100hz):
    """MuJoCo's interaction wrenches reproduce its joint torques (τ_j = axis·moment) and the
    toolkit's rnea on the same leg reproduces MuJoCo's inverse dynamics."""
    d = leg_100hz
    link_of = [b + 1 for b in JOINT_LINK]
    for j, body in enumerate(link_of):
        wrench = d.force if j == 0 else d.moment
        tau = np.sum(d.joint_axis[:, j] * wrench[:, body], -1)
        assert np.allclose(tau, d.joint_torque[:, j], atol=1e-9)
    model = leg_model(d)
    _, qd, qdd = LegMotion.default()(d.t)
    tau = jax.jit(jax.vmap(lambda q, v, a: rnea(model, q, v, a, gravity=jnp.asarray(d.gravity))))(
        jnp.asarray(d.q), jnp.asarray(qd), jnp.asarray(qdd))
    assert np.allclose(tau, d.joint_torque, atol=1e-9 * np.abs(d.joint_torque).max())


def leg_model(d) -> Model:
    """The toolkit's kinematic-tree model of the simulated platform + leg."""
    z3 = np.zeros((3, 3))
    top = Topology(parents=(-1, 0, 1, 2, 3, 4),
                   joint_types=("prismatic",) + ("revolute",) * 5,
                   axes=((0, 1.0, 0), (1.0, 0, 0), (0, 1.0, 0), (0, 0, 1.0), (0, 1.0, 0),
                         (0, 1.0, 0)),
                   joint_names=("platform_y", "hip_x", "hip_y", "hip_z", "knee", "ankle"),
                   body_names=("platform", "hx", "hy", "thigh", "shank", "foot"))
    mass = [d.mass[0], 0, 0, d.mass[1], d.mass[2], d.mass[3]]
    com = [d.com_local[0], [0, 0, 0], [0, 0, 0], d.com_local[1], d.com_local[2], d.com_local[3]]
    inertia = [d.inertia[0], z3, z3, d.inertia[1], d.inertia[2], d.inertia[3]]
    trans = [[0, 0, HIP_HEIGHT], [0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, -LINKS[0][1]],
             [0, 0, -LINKS[1][1]]]
    return Model(top, joint_rotation=np.tile([1.0, 0, 0, 0], (6, 1)), joint_translation=trans,
                 mass=mass, com=com, inertia=inertia)


def test_joint_center_score(leg_100hz):
    """The hip centre from the platform's and the thigh's marker motions alone."""
    d = leg_100hz
    fits = []
    for b in (0, 1):
        mk = d.markers[b]
        centred = mk[0] - mk[0].mean(0)  # reference cloud: the first frame, centroid origin
        fits.append(fit_link_motion(mk, centred))
    (Rp, tp), (Rc, tc) = fits
    _, _, centre = joint_center(Rp, tp, Rc, tc)
    assert np.abs(centre - d.joint_anchor[:, 1]).max() < 1e-9
    noisy = add_marker_noise(d.markers, 0.001, seed=1)
    fits = [fit_link_motion(noisy[b], noisy[b][0] - noisy[b][0].mean(0)) for b in (0, 1)]
    _, _, centre = joint_center(*fits[0], *fits[1])
    assert np.sqrt(np.mean(np.sum((centre - d.joint_anchor[:, 1]) ** 2, -1))) < 0.01


# ---- inverse dynamics from markers --------------------------------------------------------

def recover(data, markers, method, window=9, polyorder=3):
    return leg_recovery(data, method, window, polyorder)(tuple(jnp.asarray(m) for m in markers))


def test_inverse_dynamics_noise_free_converges_like_h2():
    """Zero noise: the only error is the differentiation error, O(h²) for eq. 55."""
    errs = []
    for rate in (100.0, 200.0, 400.0):  # 201 samples each: one compilation
        data = simulate_leg(200 / rate, rate)
        out = recover(data, data.markers, "central")
        errs.append(recovery_errors(data, out, times=(0.05, 0.45)))  # common to all rates
    for key in ("force", "moment", "torque", "com_acc"):
        e = np.array([x[key] for x in errs])
        order = np.log2(e[:-1] / e[1:])
        assert np.all(np.abs(order - 2) < 0.3), (key, e, order)
    assert errs[-1]["torque"] < 1e-3


def test_inverse_dynamics_with_noise_and_savgol(leg_100hz):
    """2 mm marker noise at 100 Hz: a Savitzky–Golay window beats central differences, and
    the external wrench (eqs. 52–54) matches MuJoCo's world→platform force."""
    data = leg_100hz
    noisy = add_marker_noise(data.markers, 0.002, seed=2)
    central = recovery_errors(data, recover(data, noisy, "central"))
    smooth = recovery_errors(data, recover(data, noisy, "savgol", window=31, polyorder=3), trim=15)
    assert smooth["torque"] < 0.5 * central["torque"]
    assert smooth["force"] < 0.5 * central["force"]
    clean = recovery_errors(data, recover(data, data.markers, "savgol", window=9, polyorder=4))
    assert clean["external"] < 1e-3 and clean["torque"] < 1e-3


# ---- EKF ---------------------------------------------------------------------------------

def test_tria_and_square_root_update_equal_covariance_form():
    """The QR square-root step equals a plain EKF (Joseph form) on the same linearisation."""
    A = RNG.normal(size=(5, 9))
    L = tria(jnp.asarray(A))
    assert np.allclose(L @ L.T, A @ A.T) and np.allclose(np.triu(L, 1), 0)
    cams = Cameras.ring(3)
    model = TwoRodLegTracking(cams, 0.01, parametrisation="bivector")  # additive chart
    seq = gimbal_lock_sequence(model, 6)
    x = model.from_rotor(seq.rotor[0], seq.theta2[0], jnp.asarray([0.1, 0.2, -0.1]), 0.3)
    S = jnp.asarray(np.linalg.cholesky(np.diag(RNG.uniform(0.01, 0.1, 8)) + 0.001))
    mask = seq.mask[1].at[:6].set(False)
    step = jax.jit(lambda st, y, m: ekf_step(model, st, y, m))
    new = step(FilterState(x, S), seq.pixels[1], mask)
    # reference: covariance-form EKF
    F = jax.jacfwd(model.propagate)(x)
    Qs = model.process_sqrt(x.dtype)
    xp = model.propagate(x)
    P = F @ S @ S.T @ F.T + Qs @ Qs.T
    H = jax.jacfwd(model.observe)(xp)[np.asarray(mask)]
    z = (seq.pixels[1] - model.observe(xp))[np.asarray(mask)]
    Rm = model.pixel_noise**2 * np.eye(H.shape[0])
    K = P @ H.T @ np.linalg.inv(H @ P @ H.T + Rm)
    IKH = np.eye(8) - K @ H
    P_new = IKH @ P @ IKH.T + K @ Rm @ K.T
    assert np.allclose(new.x, xp + K @ z, atol=1e-10)
    assert np.allclose(new.S @ new.S.T, P_new, atol=1e-10)


def test_masked_markers_carry_no_information():
    cams = Cameras.ring(4)
    model = TwoRodLegTracking(cams, 0.01)
    seq = gimbal_lock_sequence(model, 30)
    x0 = model.from_rotor(seq.rotor[0], seq.theta2[0], seq.omega[0], seq.theta2_dot[0])
    S0 = 0.1 * jnp.eye(8)
    run = jax.jit(lambda y, m: run_ekf(model, x0, S0, y, m))
    xs, _ = run(seq.pixels, seq.mask)
    garbage = jnp.where(seq.mask, seq.pixels, 1e6)
    xs2, _ = run(garbage, seq.mask)
    assert np.allclose(xs, xs2, atol=1e-12)


def track(parametrisation, seq, cams, pixel_noise=2.0):
    model = TwoRodLegTracking(cams, 0.01, pixel_noise=pixel_noise,
                              parametrisation=parametrisation)
    return np.asarray(track_sequence(model, seq)[1])


def test_ekf_tracks_through_gimbal_lock_where_euler_degrades():
    """3 cameras, 2 px noise, 10 % occlusions; the hip passes 0.1 rad from the ZYX gimbal
    lock at mid-sequence. The group (rotor) filter keeps its accuracy there, the Euler-angle
    filter loses it; away from the lock both agree."""
    cams = Cameras.ring(3)
    seq = gimbal_lock_sequence(TwoRodLegTracking(cams, 0.01, pixel_noise=2.0), 200)
    rms = lambda e, s: float(np.sqrt(np.mean(e[s] ** 2)))
    lock, away = slice(90, 130), slice(20, 80)
    group, euler = track("rotor", seq, cams), track("euler", seq, cams)
    assert rms(group, slice(None)) < 0.05
    assert rms(euler, lock) > 3 * rms(group, lock)
    assert abs(rms(euler, away) - rms(group, away)) < 0.3 * rms(group, away)
