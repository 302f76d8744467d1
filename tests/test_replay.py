"""groundtruth.replay: plans played in MuJoCo C and MJX, open loop and with a feedback law,
at the plan's step and at a finer one, against an independent closed loop written with the
toolkit's own rollout (Craig's planar arm, float64)."""

import jax.numpy as jnp
import numpy as np
import pytest

from lietorch_cartan import dynamics, groundtruth as G
from lietorch_cartan.groundtruth import replay

T, DT, SUB = 15, 0.01, 4
GRAVITY = (0.0, -9.81, 0.0)
RNG = np.random.default_rng(3)
X0 = np.array([-1.2, 0.4, 0.3, -0.2])
U = RNG.normal(scale=2.0, size=(T, 2))
K = RNG.normal(scale=5.0, size=(T, 2, 4))
DX = np.array([0.05, -0.04, 0.3, -0.2])  # a perturbed start: feedback acts


@pytest.fixture(scope="module")
def plan():
    """The plan's states: the toolkit's rollout of U from X0 at DT."""
    gt = G.ground_truth("planar_2link", dt=DT, gravity=GRAVITY)
    q, qd = dynamics.rollout(gt.model, jnp.asarray(X0[:2]), jnp.asarray(X0[2:]),
                             jnp.asarray(U), DT, gravity=GRAVITY, impl="reference")
    return gt, np.concatenate([np.asarray(q), np.asarray(qd)], axis=1)


def toolkit_closed_loop(model, x0, x_plan, substeps):
    """u_k − K_k (x_k − x̄_k) held over ``substeps`` toolkit steps of DT / substeps."""
    xs = [np.asarray(x0)]
    for k in range(T):
        u = U[k] - K[k] @ (xs[-1] - x_plan[k])
        q, qd = dynamics.rollout(model, jnp.asarray(xs[-1][:2]), jnp.asarray(xs[-1][2:]),
                                 jnp.tile(jnp.asarray(u), (substeps, 1)), DT / substeps,
                                 gravity=GRAVITY, impl="reference")
        xs.append(np.concatenate([np.asarray(q[-1]), np.asarray(qd[-1])]))
    return np.stack(xs)


@pytest.mark.parametrize("simulator", ["mujoco_c", "mjx_float64"])
def test_replay_reproduces_the_plan_open_loop_and_with_feedback(plan, simulator):
    gt, x_plan = plan
    open_loop = replay(gt, X0, U, simulator=simulator)
    assert open_loop.shape == (T + 1, 4)
    np.testing.assert_allclose(open_loop, x_plan, rtol=0, atol=1e-11)
    # on the plan the feedback term is K·(rounding): the same trajectory
    closed = replay(gt, X0, U, K=K, x_plan=x_plan, simulator=simulator)
    np.testing.assert_allclose(closed, x_plan, rtol=0, atol=1e-10)
    # off the plan the law is u_k − K_k (x_k − x̄_k), held over the step
    perturbed = replay(gt, X0 + DX, U, K=K, x_plan=x_plan, simulator=simulator)
    ref = toolkit_closed_loop(gt.model, X0 + DX, x_plan, 1)
    assert np.abs(perturbed - x_plan).max() > 1e-2  # the check below is not vacuous
    np.testing.assert_allclose(perturbed, ref, rtol=0, atol=1e-9 * max(1, np.abs(ref).max()))


def test_replay_at_a_finer_step_holds_each_plan_torque(plan):
    _, x_plan = plan
    fine = G.ground_truth("planar_2link", dt=DT / SUB, gravity=GRAVITY)
    ref = toolkit_closed_loop(fine.model, X0 + DX, x_plan, SUB)
    for sim in ("mujoco_c", "mjx_float64"):
        got = replay(fine, X0 + DX, U, K=K, x_plan=x_plan, substeps=SUB, simulator=sim)
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9 * max(1, np.abs(ref).max()))
    # the finer step is a different discretisation: it leaves the plan's states
    assert np.abs(replay(fine, X0, U, substeps=SUB) - x_plan).max() > 1e-6


def test_replay_float32_mjx_is_close(plan):
    gt, x_plan = plan
    got = replay(gt, X0, U, simulator="mjx_float32")
    np.testing.assert_allclose(got, x_plan, rtol=0, atol=1e-4)


@pytest.mark.parametrize("kwargs, match", [
    (dict(x0=np.zeros(3)), "x0 must have shape"),
    (dict(u=np.zeros((T, 3))), "u must have shape"),
    (dict(K=K), "needs both K and x_plan"),
    (dict(K=K[:-1], x_plan=np.zeros((T + 1, 4))), "K must have shape"),
    (dict(substeps=0), "substeps must be a positive integer"),
    (dict(simulator="mjx"), "simulator must be one of"),
    (dict(u=np.full((T, 2), np.nan)), "u has non-finite values"),
])
def test_replay_refuses_bad_input(plan, kwargs, match):
    gt, _ = plan
    args = dict(x0=X0, u=U) | kwargs
    with pytest.raises(ValueError, match=match):
        replay(gt, args.pop("x0"), args.pop("u"), **args)
