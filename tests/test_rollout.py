"""dynamics.rollout / simulate against MuJoCo C mj_step, invariants and finite differences."""

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from lietorch_cartan import dynamics
from lietorch_cartan.dynamics import kinetic_energy, mass_matrix, potential_energy
from lietorch_cartan.dynamics.rollout import INTEGRATORS, rollout, simulate
from lietorch_cartan.groundtruth import ground_truth, mujoco_rollouts, random_inputs
from lietorch_cartan.models import load_example_robot

STEPS = 1000
DT = 1e-3  # 1000 steps = 1 s (see test_rollout_matches_mj_step_1000_steps)


@pytest.fixture(scope="module", params=["double_pendulum", "panda"])
def robot(request):
    return request.param


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_rollout_matches_mj_step_1000_steps(robot, integrator):
    """Same integrator and dt in float64: ≤ 1e-9 in q after 1000 steps of mj_step (measured
    ~1e-12: rounding amplified by the dynamics, as large as MuJoCo's own divergence from a
    start moved by one ulp). Over longer horizons (2 s) the unlimited Panda turns chaotic
    and both gaps grow together (the experiment plots them)."""
    gt = ground_truth(robot, dt=DT, integrator=integrator)
    q0, qd0, tau = random_inputs(gt, 1, STEPS, seed=1)
    q_mj, qd_mj = mujoco_rollouts(gt, q0, qd0, tau)
    q, qd = rollout(gt.model, q0[0], qd0[0], tau[0], gt.dt, integrator, gt.gravity)
    assert q.shape == qd.shape == (STEPS + 1, gt.nv)
    assert np.max(np.abs(np.asarray(q[-1]) - q_mj[0, -1])) <= 1e-9
    assert np.max(np.abs(np.asarray(q) - q_mj[0])) <= 1e-9
    assert np.max(np.abs(np.asarray(qd) - qd_mj[0])) <= 1e-8
    q_ulp, _ = mujoco_rollouts(gt, np.nextafter(q0, np.inf), qd0, tau)
    floor = np.max(np.abs(q_ulp[0, -1] - q_mj[0, -1]))
    assert np.max(np.abs(np.asarray(q[-1]) - q_mj[0, -1])) <= max(100 * floor, 1e-12)
    # the trajectory moves: an explicit-Euler position update would be far off
    if integrator == "semi_implicit_euler":
        explicit = np.asarray(q[:-1] + gt.dt * qd[:-1])
        assert np.max(np.abs(explicit - q_mj[0, 1:])) > 1e-6
        np.testing.assert_allclose(np.asarray(q[1:] - q[:-1]), gt.dt * np.asarray(qd[1:]),
                                   rtol=0, atol=1e-13)


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_kernel_rollout_matches_mj_step_and_rollout(robot, integrator):
    """dynamics.rollout on the kernels (impl="auto"), batched, over 1000 steps: ≤ 1e-9 from
    mj_step and from the reference rollout, for 8 random starts (those chaotic at 1 s
    excluded by the same one-ulp floor as above)."""
    gt = ground_truth(robot, dt=DT, integrator=integrator)
    q0, qd0, tau = random_inputs(gt, 8, STEPS, seed=2)
    q_mj, _ = mujoco_rollouts(gt, q0, qd0, tau)
    q_ulp, _ = mujoco_rollouts(gt, np.nextafter(q0, np.inf), qd0, tau)
    fast = jax.jit(lambda a, b, c: dynamics.rollout(gt.model, a, b, c, gt.dt, integrator,
                                                    gt.gravity))
    q, qd = fast(q0, qd0, tau)
    assert q.shape == qd.shape == (8, STEPS + 1, gt.nv)
    q = np.asarray(q)
    err = np.abs(q - q_mj).max(axis=(1, 2))
    floor = np.abs(q_ulp - q_mj).max(axis=(1, 2))
    assert np.all(err <= np.maximum(1e-9, 100 * floor)), (err, floor)
    assert np.sum(err <= 1e-9) >= 6, err
    q_ref, _ = jax.vmap(lambda a, b, c: rollout(gt.model, a, b, c, gt.dt, integrator,
                                                gt.gravity))(q0[:2], qd0[:2], tau[:2])
    np.testing.assert_allclose(q[:2], np.asarray(q_ref), rtol=0, atol=max(1e-9, 100 * floor.max()))


def test_kernel_rollout_gradients_and_errors():
    """Reverse-mode gradients through the kernels' rollout equal the reference rollout's; bad
    shapes and integrators raise."""
    model = load_example_robot("double_pendulum")
    rng = np.random.default_rng(3)
    q0, qd0 = rng.normal(size=(2, 4, 2))
    tau = rng.normal(size=(4, 50, 2))

    def loss(impl):
        def f(q0, qd0, tau):
            q, qd = dynamics.rollout(model, q0, qd0, tau, 0.002, "rk4", impl=impl)
            return jnp.sum(jnp.sin(q[:, -1])) + jnp.sum(qd[:, -1] ** 2)
        return f

    loss_fast, loss_ref = loss("auto"), loss("reference")

    g_fast = jax.jit(jax.grad(loss_fast, argnums=(0, 1, 2)))(q0, qd0, tau)
    g_ref = jax.grad(loss_ref, argnums=(0, 1, 2))(q0, qd0, tau)
    for a, b in zip(g_fast, g_ref):
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-10, atol=1e-12)
    with pytest.raises(ValueError, match="integrator"):
        dynamics.rollout(model, q0, qd0, tau, 0.002, "leapfrog")
    with pytest.raises(ValueError, match="tau must have shape"):
        dynamics.rollout(model, q0, qd0, tau[:, :, :1], 0.002)
    with pytest.raises(ValueError, match="q0 must have shape"):
        dynamics.rollout(model, q0.T, qd0, tau, 0.002)


def _energy(model, q, qd, gravity):
    e = jax.vmap(lambda a, b: kinetic_energy(model, a, b) + potential_energy(model, a, gravity))
    return np.asarray(e(q, qd))


def test_rk4_energy_drift_order_4():
    """Unforced double pendulum, 0.5 s: max |E(t) − E(0)| ∝ dt⁴ under RK4 (fitted slope).
    (One scan length for every dt, so one compilation; the drift is read over t ≤ 0.5 s.)"""
    model = load_example_robot("double_pendulum")
    q0, qd0 = jnp.array([0.6, -0.4]), jnp.array([0.5, 0.0])
    g = (0.0, 0.0, -9.81)
    dts = np.array([2e-3, 1e-3, 5e-4])
    drift = []
    for dt in dts:
        q, qd = rollout(model, q0, qd0, jnp.zeros((STEPS, 2)), dt, "rk4", g)
        n = int(round(0.5 / dt))
        e = _energy(model, q[: n + 1], qd[: n + 1], g)
        drift.append(np.max(np.abs(e - e[0])) / np.abs(e[0]))
    slope = np.polyfit(np.log(dts), np.log(drift), 1)[0]
    assert 3.6 <= slope <= 4.4, (slope, drift)
    # semi-implicit Euler is first order: its energy error is orders of magnitude larger
    q, qd = rollout(model, q0, qd0, jnp.zeros((STEPS, 2)), 5e-4, "semi_implicit_euler", g)
    e = _energy(model, q, qd, g)
    assert np.max(np.abs(e - e[0])) / np.abs(e[0]) > 1e3 * drift[-1]


def _p1(model, q, qd):
    """Generalised momentum of joint 1, (M(q) q̇)₁: the angular momentum about its axis."""
    return np.asarray(jax.vmap(lambda a, b: (mass_matrix(model, a) @ b)[0])(q, qd))


@pytest.mark.parametrize("robot, gravity", [("double_pendulum", (-9.81, 0.0, 0.0)),
                                            ("double_pendulum", (0.0, 0.0, 0.0)),
                                            ("panda", (0.0, 0.0, -9.81))])
def test_momentum_about_first_axis_conserved(robot, gravity):
    """The first joint axis is fixed in space; with gravity along it (or none) the system
    is symmetric under rotation about it, so p₁ = (M q̇)₁ is conserved whatever torques act
    on the other joints (τ₁ = 0); under RK4 its drift converges at order 4 in dt; with a
    torque on joint 1 it changes by ∫τ₁ dt."""
    gt = ground_truth(robot, dt=0.002, integrator="rk4", gravity=gravity)
    model = gt.model
    axis0 = np.asarray(model.topology.axes[0])
    assert np.allclose(np.cross(axis0, [1, 0, 0] if robot == "double_pendulum" else [0, 0, 1]), 0)
    q0, qd0, tau = random_inputs(gt, 1, STEPS, seed=2)
    tau = tau[0].copy()
    tau[:, 0] = 0.0
    half = STEPS // 2
    drifts = []
    # 1 s at dt = 2e-3 (first half of the scan) and at 1e-3 (each torque held two steps)
    for dt, tau_dt, n in ((2e-3, tau, half), (1e-3, np.repeat(tau[:half], 2, axis=0), STEPS)):
        q, qd = rollout(model, q0[0], qd0[0], tau_dt, dt, "rk4", gravity)
        p = _p1(model, q[: n + 1], qd[: n + 1])
        drifts.append(np.max(np.abs(p - p[0])))
    scale = np.max(np.abs(p)) + np.max(np.abs(tau))
    assert drifts[1] < 1e-7 * scale, drifts
    assert drifts[0] / drifts[1] > 8.0 or drifts[1] < 1e-13 * scale, drifts
    forced = tau.copy()
    forced[:, 0] = 0.1 * np.max(np.abs(tau))
    q, qd = rollout(model, q0[0], qd0[0], forced, 2e-3, "rk4", gravity)
    p = _p1(model, q[: half + 1], qd[: half + 1])
    np.testing.assert_allclose(p[-1] - p[0], forced[0, 0] * 1.0, rtol=1e-5)


def _fd(f, x, eps=1e-6):
    cols = []
    for i in range(x.size):
        e = np.zeros(x.size)
        e[i] = eps
        cols.append((f(x + e.reshape(x.shape)) - f(x - e.reshape(x.shape))) / (2 * eps))
    return np.stack(cols, axis=-1)


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_gradients_match_finite_differences(integrator):
    """d(q_T, q̇_T)/d(q0, q̇0) and d(q_T, q̇_T)/dτ (reverse mode) equal central differences
    (τ: a random subset of its entries)."""
    model = load_example_robot("double_pendulum")
    rng = np.random.default_rng(3)
    q0, qd0 = rng.uniform(-1, 1, 2), rng.normal(size=2)
    tau = 0.01 * rng.normal(size=(50, 2))
    dt = 0.002

    def final(q0, qd0, tau):
        q, qd = rollout(model, q0, qd0, tau, dt, integrator)
        return jnp.concatenate([q[-1], qd[-1]])

    jac = jax.jacrev(final, argnums=(0, 1, 2))(q0, qd0, tau)
    picks = rng.choice(tau.size, 8, replace=False)

    def of_tau(entries):
        t = tau.copy().reshape(-1)
        t[picks] = entries
        return np.asarray(final(q0, qd0, t.reshape(tau.shape)))

    for analytic, fd in ((jac[0], _fd(lambda y: np.asarray(final(y, qd0, tau)), q0)),
                         (jac[1], _fd(lambda y: np.asarray(final(q0, y, tau)), qd0)),
                         (np.asarray(jac[2]).reshape(4, -1)[:, picks],
                          _fd(of_tau, tau.reshape(-1)[picks]))):
        np.testing.assert_allclose(np.asarray(analytic), fd, rtol=1e-6,
                                   atol=1e-7 * np.max(np.abs(fd)))
    if integrator == "semi_implicit_euler":  # forward mode agrees with reverse mode
        jf = jax.jacfwd(final, argnums=0)(q0, qd0, tau)
        np.testing.assert_allclose(np.asarray(jf), np.asarray(jac[0]), rtol=1e-10, atol=1e-12)


def test_simulate_is_the_limit_of_rk4():
    """The adaptive diffrax solution is the dt → 0 limit: RK4 rollouts converge to it at
    order 4 (torques constant over the horizon so every dt sees the same input)."""
    model = load_example_robot("double_pendulum")
    q0, qd0 = jnp.array([0.6, -0.4]), jnp.array([0.5, 0.0])
    tau_const = jnp.array([0.01, -0.02])
    n_knots, t1 = 20, 0.4
    tsit5 = diffrax.Tsit5()  # 7 stages: half the compilation of the default Dopri8
    q_ref, qd_ref = simulate(model, q0, qd0, jnp.tile(tau_const, (n_knots, 1)), t1 / n_knots,
                             rtol=1e-12, atol=1e-12, solver=tsit5)
    assert q_ref.shape == (n_knots + 1, 2)
    errs = []
    for sub in (10, 20):  # dt = 2e-3, 1e-3
        q, _ = rollout(model, q0, qd0, jnp.tile(tau_const, (n_knots * sub, 1)),
                       t1 / (n_knots * sub), "rk4")
        errs.append(np.max(np.abs(np.asarray(q[::sub]) - np.asarray(q_ref))))
    assert 3.5 < np.log2(errs[0] / errs[1]) < 4.5, errs
    # gradients through the diffrax solve equal finite differences (forward mode: its
    # compilation is ~3× cheaper than reverse mode's checkpointed adjoint)
    f = lambda x: simulate(model, x, qd0, jnp.tile(tau_const, (4, 1)), 0.05,  # noqa: E731
                           rtol=1e-12, atol=1e-12, solver=tsit5,
                           adjoint=diffrax.ForwardMode())[0][-1]
    g = np.asarray(jax.jacfwd(f)(q0))
    np.testing.assert_allclose(g, _fd(lambda x: np.asarray(f(jnp.asarray(x))), np.asarray(q0)),
                               rtol=1e-5, atol=1e-8)


def test_float32_rollout_stays_float32():
    model = load_example_robot("double_pendulum").astype(jnp.float32)
    q, qd = rollout(model, jnp.zeros(2, jnp.float32), jnp.ones(2, jnp.float32),
                    jnp.zeros((10, 2), jnp.float32), 0.002, "rk4")
    assert q.dtype == qd.dtype == jnp.float32


def test_bad_inputs_raise():
    model = load_example_robot("double_pendulum")
    with pytest.raises(ValueError, match="integrator"):
        rollout(model, jnp.zeros(2), jnp.zeros(2), jnp.zeros((3, 2)), 0.01, "leapfrog")
    with pytest.raises(ValueError, match="tau must have shape"):
        rollout(model, jnp.zeros(2), jnp.zeros(2), jnp.zeros((3, 3)), 0.01)
    with pytest.raises(ValueError, match="q0 must have shape"):
        rollout(model, jnp.zeros(3), jnp.zeros(2), jnp.zeros((3, 2)), 0.01)


def test_public_names():
    """The entry points hang off the dynamics package; the batch-minor module is gone."""
    from lietorch_cartan.dynamics import api

    assert dynamics.rollout is api.rollout and dynamics.simulate is simulate
    assert not hasattr(dynamics, "batched")
