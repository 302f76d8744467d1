"""optim beyond the DDP itself, on Craig's planar 2-link arm, T = 20: the gradient of the
optimal cost and the controls' sensitivity against central differences of re-solved
problems, warm starts and receding-horizon control, the progress display (silent under
vmap) and the per-iteration logs, and the optax direct method against the DDP optimum.

Two problems: ``reach`` (the SE(3) tip target of tests/test_optim.py) and ``joint`` (a
joint-space goal: position error every step, state error at the end), which compiles
several times faster (no kinematics in the costs) and carries most tests."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from lietorch_cartan import models, optim
from lietorch_cartan.dynamics import gravity_torques
from lietorch_cartan.groups import SE3
from lietorch_cartan.kinematics import frame_pose
from lietorch_cartan.optim import _dynamics, ddp

GRAVITY = (0.0, -9.81, 0.0)
T, DT = 20, 0.02
X0 = jnp.array([-1.2, 0.4, 0.0, 0.0])
GOAL = jnp.array([-0.6, 0.9, 0.0, 0.0])
BOUND = jnp.full(2, 100.0)  # active on the joint reach's first steps
WIDE = jnp.full(2, 1e3)  # inactive
TIGHT = 1e-13  # DDP tolerance of the re-solves that finite differences compare


@pytest.fixture(scope="module")
def arm():
    return models.planar_2link()


@pytest.fixture(scope="module")
def reach(arm):
    tip = optim.frame_placement(arm, "tip")
    return optim.Problem(arm, T, DT, gravity=GRAVITY,
                         running=[optim.Residual(tip, 1.0),
                                  optim.Residual(optim.state_error(), 0.1),
                                  optim.Residual(optim.control_error(), 0.01)],
                         terminal=[optim.Residual(tip, 100.0)])


@pytest.fixture(scope="module")
def joint(arm):
    return optim.Problem(arm, T, DT, gravity=GRAVITY,
                         running=[optim.Residual(lambda x, u, p: x[:2] - p["x_goal"][:2], 1000.0),
                                  optim.Residual(optim.control_error(), 1e-3)],
                         terminal=[optim.Residual(optim.state_error("x_goal"), 100.0)])


@pytest.fixture(scope="module")
def target(arm):
    return frame_pose(arm, jnp.array([0.6, 0.9]), "tip")


def _reach_params(target, t):
    return dict(target=SE3(target.rotation, t), x_ref=X0)


def _cold(arm):
    """The solvers' default start (gravity torques at q0), passed explicitly so that every
    DDP call of this file shares one compilation per problem."""
    return jnp.broadcast_to(gravity_torques(arm, X0[:2], GRAVITY), (T, 2))


def _ddp(problem, x0, p, u_init, bound, tol=1e-9, **kw):
    return optim.solve(problem, x0, p, u_init, u_lower=-bound, u_upper=bound, tol=tol, **kw)


@pytest.fixture(scope="module")
def reach_solution(arm, reach, target):
    return _ddp(reach, X0, _reach_params(target, target.translation), _cold(arm), WIDE, TIGHT)


@pytest.fixture(scope="module")
def joint_solution(arm, joint):
    return _ddp(joint, X0, dict(x_goal=GOAL), _cold(arm), BOUND)


@pytest.mark.parametrize("bound", [WIDE, jnp.full(2, 80.0)], ids=["free", "boxed"])
def test_cost_gradient_matches_differences_of_resolved_costs(reach, target, reach_solution,
                                                             bound):
    """dJ*/dt (the target's translation) by the envelope theorem against central
    differences of optimal costs re-solved to d₁ < 1e-13 (cost error ~1e-13, so h = 1e-4
    leaves ~1e-9 of rounding and O(h²) truncation)."""
    t0 = target.translation
    s = _ddp(reach, X0, _reach_params(target, t0), reach_solution.u, bound, TIGHT)
    assert bool(s.converged)
    if bound[0] < 1e3:
        assert np.any(np.abs(np.asarray(s.u)) == 80.0)  # the box is active
    grad = optim.cost_gradient(reach, _reach_params(target, t0), s)["target"].translation
    h, fd = 1e-4, []
    for e in np.eye(3):
        plus, minus = (_ddp(reach, X0, _reach_params(target, t0 + sign * h * e), s.u, bound,
                            TIGHT) for sign in (1, -1))
        assert bool(plus.converged) and bool(minus.converged)
        fd.append((plus.cost - minus.cost) / (2 * h))
    np.testing.assert_allclose(grad, fd, rtol=1e-6, atol=1e-7 * np.max(np.abs(fd)))
    assert np.max(np.abs(grad)) > 1.0


def test_control_sensitivity_matches_differences_of_resolved_controls(arm, joint):
    """du*/dθ·dθ for a move of the goal, with the box active on some controls, against
    central differences of re-solved controls (h = 1e-3: the reduced Hessian's smallest
    eigenvalues ~1e-4 turn d₁ < 1e-13 into control errors ~1e-6)."""
    p = dict(x_goal=GOAL)
    bound = jnp.full(2, 60.0)
    s = _ddp(joint, X0, p, _cold(arm), bound, TIGHT)
    clamped = np.abs(np.asarray(s.u)) == 60.0
    assert bool(s.converged) and clamped.any() and not clamped.all()
    dp = dict(x_goal=jnp.array([0.3, -0.5, 0.0, 0.0]))
    du = optim.control_sensitivity(joint, p, s, dp, u_lower=-bound, u_upper=bound)
    h = 1e-3
    plus, minus = (_ddp(joint, X0, dict(x_goal=GOAL + sign * h * dp["x_goal"]), s.u, bound,
                        TIGHT) for sign in (1, -1))
    fd = (plus.u - minus.u) / (2 * h)
    assert np.all(np.asarray(du)[clamped] == 0.0)
    np.testing.assert_allclose(du, fd, atol=1e-4 * np.max(np.abs(fd)))


def test_warm_start_of_the_same_problem_converges_at_once(arm, reach, target, reach_solution):
    p = _reach_params(target, target.translation)
    s = _ddp(reach, X0, p, reach_solution.u, WIDE)
    assert bool(s.converged) and int(s.iterations) <= 2
    np.testing.assert_allclose(s.cost, reach_solution.cost, rtol=1e-12)
    np.testing.assert_array_equal(optim.shift(s)[:-1], s.u[1:])
    np.testing.assert_array_equal(optim.shift(s)[-1], s.u[-1])


def test_mpc_reaches_the_goal_with_warm_restarts(arm, joint):
    """40 steps (0.8 s) of receding-horizon control: the closed loop ends at the goal, the
    box holds, and every warm re-solve takes no more iterations than a cold solve from the
    same state (far fewer in all)."""
    p = dict(x_goal=GOAL)
    cl = optim.mpc(joint, X0, p, 40, _cold(arm), u_lower=-BOUND, u_upper=BOUND)
    assert cl.x.shape == (41, 4) and cl.u.shape == (40, 2) and bool(np.all(cl.converged))
    np.testing.assert_allclose(cl.x[0], X0)
    assert np.max(np.abs(np.asarray(cl.x[-1]) - np.asarray(GOAL))) < 0.01
    assert np.all(np.abs(np.asarray(cl.u)) <= 100.0) and np.any(np.abs(np.asarray(cl.u)) == 100.0)
    nxt = jax.vmap(lambda x, u: _dynamics.step(joint, x, u))(cl.x[:-1], cl.u)
    np.testing.assert_allclose(cl.x[1:], nxt, atol=1e-12)
    cold = np.array([int(_ddp(joint, x, p, _cold(arm), BOUND).iterations) for x in cl.x[1:-1]])
    warm = np.asarray(cl.iterations[1:])
    assert np.all(warm <= cold) and warm.sum() < 0.5 * cold.sum()


def test_progress_display_prints_unbatched_and_is_silent_under_vmap(arm, joint, capsys):
    p = dict(x_goal=GOAL)
    s = _ddp(joint, X0, p, _cold(arm), BOUND, progress=True)
    jax.effects_barrier()
    err = capsys.readouterr().err
    assert bool(s.converged)
    assert "ddp" in err and "converged" in err and "stop=" in err and "reg=" in err
    assert f"{int(s.iterations)}/200" in err and f"cost={float(s.cost):.6g}" in err
    x0s = jnp.stack([X0, X0 + 0.05])
    batched = jax.vmap(lambda x0: _ddp(joint, x0, p, _cold(arm), BOUND, progress=True))(x0s)
    jax.effects_barrier()
    out = capsys.readouterr()
    assert out.out == "" and out.err == ""
    assert bool(np.all(batched.converged))
    np.testing.assert_allclose(batched.cost[0], s.cost, rtol=1e-12)


def test_logs_record_each_iteration(arm, joint, joint_solution):
    s, n = joint_solution, int(joint_solution.iterations)
    log = s.log
    assert all(np.shape(a) == (201,) for a in log)
    cost = np.asarray(log.cost)
    assert np.all(np.isfinite(cost[:n + 1])) and np.all(np.isnan(cost[n + 1:]))
    assert np.all(np.diff(cost[:n + 1]) <= 0) and cost[n] == s.cost
    u0 = _cold(arm)
    cost0 = joint.total_cost(_dynamics.rollout(joint, X0, u0), u0, dict(x_goal=GOAL))
    np.testing.assert_allclose(cost[0], cost0, rtol=1e-12)
    assert log.stop[n] == s.stop and abs(float(s.stop)) < 1e-9
    step = np.asarray(log.step)
    assert np.all(np.isin(step[:n], (0.0,) + ddp.ALPHAS)) and np.isnan(step[n])
    assert np.all(np.asarray(log.reg[:n + 1]) > 0)
    # the logged gradient norm is the projected ∂J/∂u, here at the start (jax.grad)
    def J(u):
        return joint.total_cost(_dynamics.rollout(joint, X0, u), u, dict(x_goal=GOAL))

    g0 = ddp.projected_gradient(jax.grad(J)(u0), u0, -BOUND, BOUND)
    np.testing.assert_allclose(log.grad_norm[0], np.max(np.abs(g0)), rtol=1e-10)
    assert log.grad_norm[n] < 1e-5 * log.grad_norm[0]


def test_direct_lbfgs_with_a_knot_per_step_reaches_the_ddp_optimum(arm, reach, target,
                                                                 reach_solution):
    """The nonconvex SE(3) reach: L-BFGS from the same start finds the DDP's optimum."""
    p = _reach_params(target, target.translation)
    d = optim.solve_direct(reach, X0, p, _cold(arm), optimizer="lbfgs", u_lower=-WIDE,
                           u_upper=WIDE)
    assert bool(d.converged) and int(d.iterations) < 200
    ddp_cost = float(reach_solution.cost)
    assert ddp_cost * (1 - 1e-12) <= float(d.cost) <= ddp_cost * (1 + 1e-8)
    np.testing.assert_allclose(d.u, reach_solution.u, atol=1e-3 * np.max(np.abs(d.u)))


LBFGS = dict(optimizer="lbfgs", max_iter=3000)


@pytest.mark.parametrize("kw, factor", [
    (dict(LBFGS), 1 + 1e-8),
    (dict(LBFGS, knots=6, spline="cubic"), 1.05),
    (dict(optimizer="adam", learning_rate=3.0, max_iter=5000), 1.005)],
    ids=["lbfgs", "lbfgs-6-cubic", "adam"])
def test_direct_method_against_ddp_with_an_active_box(arm, joint, joint_solution, kw, factor):
    """The DDP's cost ≤ the direct method's ≤ factor × it (measured: L-BFGS on T knots
    6e-12 above after ~1900 steps, 6 cubic knots 2.7 % above, Adam 0.07 % above after 5000
    steps, not converged); the box holds."""
    d = optim.solve_direct(joint, X0, dict(x_goal=GOAL), _cold(arm), u_lower=-BOUND,
                           u_upper=BOUND, **kw)
    knots, spline = kw.get("knots"), kw.get("spline", "linear")
    assert bool(d.converged) or kw["optimizer"] == "adam"
    ddp_cost = float(joint_solution.cost)
    assert ddp_cost * (1 - 1e-12) <= float(d.cost) <= factor * ddp_cost
    assert np.all(np.abs(np.asarray(d.u)) <= 100.0)
    assert d.knots.shape == (T if knots is None else knots, 2)
    np.testing.assert_allclose(d.u, optim.spline_basis(T, d.knots.shape[0], spline) @ d.knots,
                               atol=1e-12)
    assert np.asarray(d.log.cost)[int(d.iterations)] == d.cost
    if knots is not None:
        assert float(d.cost) > ddp_cost * (1 + 1e-4)  # fewer knots: a higher cost


def test_direct_method_is_vmappable(arm, joint):
    """Each problem of the batch is solved as alone: converged at its own iteration count
    (its log ends there), its x the rollout of its u, its cost the solve alone's to 1e-8.
    Not bit for bit: L-BFGS in this flat valley takes another path when the batched
    program rounds differently (measured with XLA:CPU's legacy emitters: 1855 against 1386
    steps, u 0.02 apart, costs 5e-10 apart; 45.9 and 94.7 for the two goals)."""
    goals = jnp.stack([GOAL, GOAL + jnp.array([0.2, 0.2, 0.0, 0.0])])
    solve = lambda g: optim.solve_direct(joint, X0, dict(x_goal=g), _cold(arm),  # noqa: E731
                                         u_lower=-BOUND, u_upper=BOUND, **LBFGS)
    batched = jax.vmap(solve)(goals)
    assert np.all(np.asarray(batched.converged))
    n = np.asarray(batched.iterations)
    assert n[0] != n[1]  # per-problem counts, not the batch's
    for i, g in enumerate(goals):
        one = solve(g)
        assert bool(one.converged)
        np.testing.assert_allclose(batched.cost[i], one.cost, rtol=1e-8)
        log = np.asarray(batched.log.cost[i])
        assert np.isfinite(log[:n[i] + 1]).all() and np.isnan(log[n[i] + 1:]).all()
        assert log[n[i]] == batched.cost[i]
        np.testing.assert_allclose(batched.x[i], _dynamics.rollout(joint, X0, batched.u[i]),
                                   atol=1e-12)


def test_bad_options_raise(joint):
    p = dict(x_goal=GOAL)
    for kw, match in [(dict(optimizer="sgd"), "optimizer"), (dict(knots=1), "knots"),
                      (dict(knots=3, spline="cubic"), "knots"), (dict(knots=T + 1), "knots"),
                      (dict(spline="quadratic"), "spline"),
                      (dict(learning_rate=0.1), "learning_rate"),
                      (dict(optimizer="adam"), "learning_rate")]:
        with pytest.raises(ValueError, match=match):
            optim.solve_direct(joint, X0, p, **kw)
    with pytest.raises(ValueError, match="steps"):
        optim.mpc(joint, X0, p, 0)
    with pytest.raises(ValueError, match="x0"):
        optim.mpc(joint, jnp.zeros(3), p, 5)
