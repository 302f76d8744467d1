"""Trajectory optimisation (lietorch_cartan.optim) on Craig's planar 2-link arm, T = 20:
the step derivatives against jax.jacfwd of the reference step, the box QP against scipy, the
DDP solution against first-order optimality computed independently (jax.grad through the
reference rollout), exact torque boxes with KKT signs, and vmap against one-by-one solves."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

from lietorch_cartan import dynamics, models, optim
from lietorch_cartan.dynamics.rollout import euler_step, rk4_step
from lietorch_cartan.kinematics import frame_pose
from lietorch_cartan.optim import _dynamics

GRAVITY = (0.0, -9.81, 0.0)
T, DT = 20, 0.02


@pytest.fixture(scope="module")
def arm():
    return models.planar_2link()


def _problem(arm, **kw):
    tip = optim.frame_placement(arm, "tip")
    return optim.Problem(arm, T, DT, gravity=GRAVITY,
                         running=[optim.Residual(tip, 1.0), optim.Residual(optim.state_error(), 0.1),
                                  optim.Residual(optim.control_error(), 0.01)],
                         terminal=[optim.Residual(tip, 100.0)], **kw)


def _params(q1, q2, x0):
    """The target: the tip's pose at joint angles (q1, q2) (reachable in the plane)."""
    return dict(target=frame_pose(models.planar_2link(), jnp.array([q1, q2]), "tip"), x_ref=x0)


TARGET = (0.6, 0.9)


X0 = jnp.array([-1.2, 0.4, 0.0, 0.0])


@pytest.fixture(scope="module")
def problem(arm):
    return _problem(arm)


@pytest.fixture(scope="module")
def solution(problem):
    return optim.solve(problem, X0, _params(*TARGET, X0))


@pytest.fixture(scope="module")
def reference_gradient(problem):
    """∂J/∂u (T, nu) of the total cost through the reference rollout (independent of the
    solver's step and derivatives), jitted once."""
    params = _params(*TARGET, X0)

    def cost(us):
        q, qd = dynamics.rollout(problem.model, X0[:2], X0[2:], us, DT, gravity=GRAVITY,
                                 impl="reference")
        return problem.total_cost(jnp.concatenate([q, qd], axis=1), us, params)

    return jax.jit(jax.value_and_grad(cost))


def test_step_derivatives_match_jacfwd_of_reference_step(problem):
    def ref(x, u):
        return jnp.concatenate(euler_step(problem.model, x[:2], x[2:], u, DT, GRAVITY))

    rng = np.random.default_rng(0)
    x, u = jnp.asarray(rng.normal(size=(3, 4))), jnp.asarray(rng.normal(size=(3, 2)))
    ours = jax.jit(jax.vmap(lambda x, u: _dynamics.step_derivatives(problem, x, u)))(x, u)
    theirs = jax.jit(jax.vmap(lambda x, u: (ref(x, u),) + jax.jacfwd(ref, (0, 1))(x, u)))(x, u)
    for (f, fx, fu), (r, rx, ru) in zip(zip(*ours), zip(*theirs)):
        np.testing.assert_allclose(f, r, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(fx, rx, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(fu, ru, rtol=1e-10, atol=1e-10)


def test_rk4_step_derivatives_match_central_differences(arm):
    problem = _problem(arm, integrator="rk4")
    x, u = np.array([0.3, -0.2, 0.5, 1.0]), np.array([0.4, -0.7])
    f, fx, fu = jax.jit(lambda x, u: _dynamics.step_derivatives(problem, x, u))(x, u)
    np.testing.assert_allclose(f, np.concatenate(rk4_step(arm, x[:2], x[2:], u, DT, GRAVITY)),
                               rtol=1e-14, atol=1e-14)
    step = jax.jit(lambda z: _dynamics.step(problem, z[:4], z[4:]))
    z, h = np.concatenate([x, u]), 1e-6
    fd = np.stack([(step(z + h * e) - step(z - h * e)) / (2 * h) for e in np.eye(6)], axis=1)
    np.testing.assert_allclose(np.concatenate([fx, fu], axis=1), fd, atol=1e-8)


def test_frame_placement_is_the_matrix_log_of_the_pose_error(arm):
    p = _params(*TARGET, X0)
    q = jnp.array([0.3, -0.7])
    r = optim.frame_placement(arm, "tip")(jnp.concatenate([q, jnp.zeros(2)]), None, p)
    E = np.linalg.inv(np.asarray(p["target"].as_matrix())) @ np.asarray(
        frame_pose(arm, q, "tip").as_matrix())
    L = np.real(scipy.linalg.logm(E))
    np.testing.assert_allclose(r, [L[2, 1], L[0, 2], L[1, 0], *L[:3, 3]], atol=1e-10)


def test_frame_placement_jacobian_matches_autodiff():
    """The pose residual's analytic Jacobian [J_r(r)⁻¹ J_b, 0] (what the DDP's Gauss–Newton
    model uses) equals forward-mode AD of the residual, for a 3-D arm with a target that is
    rotated and translated away (r large: J_r far from 1)."""
    from lietorch_cartan.groups import SE3

    model = models.random_tree(3, 6)  # tilted axes, slides and hinges
    frame = model.topology.body_names[-1]
    residual = optim.frame_placement(model, frame)
    rng = np.random.default_rng(0)
    target = SE3.exp(jnp.asarray(rng.normal(size=6)))
    for _ in range(3):
        x = jnp.asarray(rng.normal(size=2 * model.nv))
        u = jnp.asarray(rng.normal(size=model.nv))
        p = dict(target=target)
        want = jax.jacfwd(lambda z: residual(z[:x.size], z[x.size:], p))(jnp.concatenate([x, u]))
        r, J = residual.value_and_jacobian(x, u, p)
        np.testing.assert_allclose(r, residual(x, u, p), atol=1e-13, rtol=0)
        np.testing.assert_allclose(J, want, atol=1e-11)


def test_quadratic_model_is_the_dense_gauss_newton_model():
    """`problem.quadratic_model` (blocks confined to a residual's columns, small Gram
    matrices unrolled, larger ones by a product, each padded into its block) equals the
    dense Gauss–Newton model Σ w (½|r|², Jᵀr, JᵀJ) with J by jax.jacfwd, plus the exact
    second derivatives of a scalar cost: a pose residual (6 rows on the q columns), the
    state and control errors (identities on x and on u), a 20-row residual of (x, u) and a
    scalar cost, on a 4-joint random tree."""
    from lietorch_cartan.groups import SE3
    from lietorch_cartan.optim.problem import quadratic_model

    model = models.random_tree(4, 3)
    nv = model.nv
    rng = np.random.default_rng(4)
    mix = jnp.asarray(rng.normal(size=(20, 3 * nv)))
    wide = lambda x, u, p: jnp.sin(mix @ jnp.concatenate([x, u]))  # noqa: E731
    scalar = lambda x, u, p: jnp.sum(jnp.cos(x)) * jnp.sum(u ** 3)  # noqa: E731
    terms = [optim.Residual(optim.frame_placement(model, model.topology.body_names[-1]), 2.0),
             optim.Residual(optim.state_error(), 0.3), optim.Residual(optim.control_error(), 0.2),
             optim.Residual(wide, 0.7),
             optim.Cost(scalar, 0.05)]
    x = jnp.asarray(rng.normal(size=2 * nv))
    u = jnp.asarray(rng.normal(size=nv))
    p = dict(target=SE3.exp(jnp.asarray(rng.normal(size=6))), x_ref=x + 0.1)
    z = jnp.concatenate([x, u])
    value, grad, hess = 0.0, jnp.zeros(z.size), jnp.zeros((z.size, z.size))
    for t in terms:
        f = lambda z, t=t: t.fn(z[:x.size], z[x.size:], p)  # noqa: E731
        if isinstance(t, optim.Residual):
            r, J = f(z), jax.jacfwd(f)(z)
            value += 0.5 * t.weight * r @ r
            grad += t.weight * J.T @ r
            hess += t.weight * J.T @ J
        else:
            value += t.weight * f(z)
            grad += t.weight * jax.grad(f)(z)
            hess += t.weight * jax.hessian(f)(z)
    got = jax.jit(lambda x, u: quadratic_model(terms, x, u, p, 1.5))(x, u)
    n = x.size
    want = (value, grad[:n], grad[n:], hess[:n, :n], hess[n:, :n], hess[n:, n:])
    for name, a, b in zip(("l", "lx", "lu", "lxx", "lux", "luu"), got, want):
        np.testing.assert_allclose(a, 1.5 * b, rtol=1e-12, atol=1e-12, err_msg=name)


def test_acceleration_residuals_against_autodiff_of_the_motion(arm):
    """joint_acceleration is forward dynamics; frame_acceleration is d/dt of the tip's
    spatial velocity V = vee(Ġ G⁻¹) along q(t) = q + tq̇ + ½t²q̈ (autodiff of frame_pose)."""
    from lietorch_cartan.groups import SE3

    x, u = jnp.array([0.3, -0.7, 0.9, -0.4]), jnp.array([1.5, -0.8])
    a = optim.joint_acceleration(arm, GRAVITY)(x, u, None)
    want = dynamics.forward_dynamics(arm, x[:2], x[2:], u, GRAVITY, impl="reference")
    np.testing.assert_allclose(a, want, rtol=1e-12, atol=1e-12)

    def V(t):
        G = lambda s: frame_pose(arm, x[:2] + s * x[2:] + 0.5 * s * s * a, "tip").as_matrix()  # noqa: E731
        return SE3.vee(jax.jacfwd(G)(t) @ jnp.linalg.inv(G(t)))

    Vdot = optim.frame_acceleration(arm, "tip", GRAVITY)(x, u, None)
    np.testing.assert_allclose(Vdot, jax.jacfwd(V)(0.0), rtol=1e-12, atol=1e-12)
    with pytest.raises(ValueError, match="nowhere"):
        optim.frame_acceleration(arm, "nowhere")


def test_minimum_joint_acceleration_reaches_a_first_order_optimum(arm):
    """The reach with a joint-acceleration term (½w‖q̈‖², Gauss–Newton through the
    analytical forward-dynamics derivatives) converges, and its projected gradient against
    jax.grad of the cost through the reference rollout is at the solver's tolerance."""
    tip = optim.frame_placement(arm, "tip")
    problem = optim.Problem(arm, T, DT, gravity=GRAVITY, running=[
        optim.Residual(tip, 1.0), optim.Residual(optim.joint_acceleration(arm, GRAVITY), 1e-3)],
        terminal=[optim.Residual(tip, 100.0)])
    params = _params(*TARGET, X0)
    sol = optim.solve(problem, X0, params)
    assert bool(sol.converged) and not bool(sol.failed)

    def cost(us):
        q, qd = dynamics.rollout(arm, X0[:2], X0[2:], us, DT, gravity=GRAVITY, impl="reference")
        return problem.total_cost(jnp.concatenate([q, qd], axis=1), us, params)

    value, grad = jax.value_and_grad(cost)(sol.u)
    np.testing.assert_allclose(value, sol.cost, rtol=1e-12)
    g0 = jax.grad(cost)(jnp.zeros_like(sol.u))
    assert np.max(np.abs(grad)) < 1e-6 * np.max(np.abs(g0))


def test_box_qp_matches_scipy():
    rng = np.random.default_rng(1)
    for _ in range(5):
        A = rng.normal(size=(5, 5))
        H, g = A @ A.T + 0.1 * np.eye(5), 3 * rng.normal(size=5)
        lo, hi = -rng.uniform(0.1, 1, 5), rng.uniform(0.1, 1, 5)
        d, free, _ = optim.box_qp(jnp.asarray(H), jnp.asarray(g), jnp.asarray(lo), jnp.asarray(hi))
        ref = scipy.optimize.minimize(lambda z: 0.5 * z @ H @ z + g @ z, np.zeros(5),
                                      jac=lambda z: H @ z + g, bounds=list(zip(lo, hi)),
                                      method="L-BFGS-B", options=dict(ftol=1e-15, gtol=1e-12))
        np.testing.assert_allclose(d, ref.x, atol=1e-6)
        assert np.all((np.asarray(d) >= lo) & (np.asarray(d) <= hi))
        np.testing.assert_array_equal(free, (np.asarray(d) > lo) & (np.asarray(d) < hi))


def test_ddp_converges_to_a_first_order_optimum(problem, solution, reference_gradient):
    s = solution
    assert bool(s.converged) and not bool(s.failed) and 0 < int(s.iterations) < 100
    cost, grad = reference_gradient(s.u)
    np.testing.assert_allclose(cost, s.cost, rtol=1e-12)
    g0 = reference_gradient(jnp.zeros_like(s.u))[1]
    assert np.max(np.abs(grad)) < 1e-6 * np.max(np.abs(g0))
    # the trajectory is the reference rollout of the controls
    q, qd = dynamics.rollout(problem.model, X0[:2], X0[2:], s.u, DT, gravity=GRAVITY,
                             impl="reference")
    np.testing.assert_allclose(s.x, jnp.concatenate([q, qd], axis=1), atol=1e-12)


def test_torque_box_holds_exactly_with_kkt_signs(problem, solution, reference_gradient):
    bound = 0.5 * float(np.max(np.abs(solution.u)))
    params = _params(*TARGET, X0)
    s = optim.solve(problem, X0, params, u_lower=jnp.full(2, -bound),
                    u_upper=jnp.full(2, bound))
    assert bool(s.converged)
    u = np.asarray(s.u)
    assert np.all(np.abs(u) <= bound)
    at_lo, at_hi = u == -bound, u == bound
    assert at_lo.any() or at_hi.any()
    grad = np.asarray(reference_gradient(s.u)[1])
    scale = np.max(np.abs(grad))
    free = ~(at_lo | at_hi)
    assert np.max(np.abs(grad[free])) < 1e-5 * scale
    assert np.all(grad[at_lo] >= -1e-8 * scale) and np.all(grad[at_hi] <= 1e-8 * scale)
    assert s.cost > solution.cost  # the box is active


def test_vmap_over_problems_matches_one_by_one(problem):
    targets = [TARGET, (1.5, -0.4), (-0.3, 2.0)]
    x0s = jnp.stack([X0, X0 + 0.1, X0 - 0.1])
    bounds = jnp.array([[3.0, 8.0], [2.0, 2.0], [50.0, 50.0]])
    params = [_params(*t, x0) for t, x0 in zip(targets, x0s)]
    batched = jax.vmap(lambda x0, p, b: optim.solve(problem, x0, p, u_lower=-b, u_upper=b))(
        x0s, jax.tree.map(lambda *a: jnp.stack(a), *params), bounds)
    for i, (x0, p, b) in enumerate(zip(x0s, params, bounds)):
        one = optim.solve(problem, x0, p, u_lower=-b, u_upper=b)
        assert bool(one.converged)
        assert int(batched.iterations[i]) == int(one.iterations)
        assert bool(batched.converged[i]) == bool(one.converged)
        np.testing.assert_allclose(batched.cost[i], one.cost, rtol=1e-9)
        np.testing.assert_allclose(batched.u[i], one.u, atol=1e-7)
        assert np.all(np.abs(np.asarray(batched.u[i])) <= np.asarray(b))


def test_reach_problem_is_crocoddyls_reach(arm):
    """`optim.reach_problem`: the placement, state and control terms and the terminal
    placement with their weights (the total cost of random trajectories equals the problem
    written term by term), options passed to `Problem`, missing weights named."""
    w = dict(placement=2.0, state=0.3, control=0.05, terminal=70.0)
    reach = optim.reach_problem(arm, "tip", horizon=T, dt=DT, weights=w, gravity=GRAVITY,
                                u_upper=5.0)
    tip = optim.frame_placement(arm, "tip")
    by_hand = optim.Problem(
        arm, T, DT, gravity=GRAVITY,
        running=[optim.Residual(tip, 2.0), optim.Residual(optim.state_error(model=arm), 0.3),
                 optim.Residual(optim.control_error(), 0.05)],
        terminal=[optim.Residual(tip, 70.0)])
    rng = np.random.default_rng(3)
    xs, us = rng.normal(size=(T + 1, 4)), rng.normal(size=(T, 2))
    p = _params(*TARGET, X0)
    assert reach.total_cost(xs, us, p) == pytest.approx(float(by_hand.total_cost(xs, us, p)),
                                                        rel=1e-14)
    assert np.all(reach.u_upper == 5.0) and reach.gravity == GRAVITY
    with pytest.raises(ValueError, match=r"weights lack \['terminal'\]"):
        optim.reach_problem(arm, "tip", horizon=T, dt=DT,
                            weights=dict(placement=1, state=1, control=1))


def test_shared_residuals_give_the_per_node_cost_and_models(arm, problem):
    """A residual in both the running and the terminal cost (the tip placement) is taken at
    the T + 1 nodes in one batch: the total cost and the DDP's stage models equal those
    taken node by node (`running_cost`, `terminal_cost`, `quadratic_model`), with a
    per-node target (PerStep, row T the terminal node's)."""
    from lietorch_cartan.optim import ddp
    from lietorch_cartan.optim.problem import quadratic_model

    tip = problem.running[0].fn
    assert problem.shared_residuals() == (tip,)
    other = optim.Problem(arm, T, DT, gravity=GRAVITY, running=problem.running,
                          terminal=[optim.Residual(optim.frame_placement(arm, "tip"), 1.0)])
    assert other.shared_residuals() == ()
    rng = np.random.default_rng(5)
    xs, us = jnp.asarray(rng.normal(size=(T + 1, 4))), jnp.asarray(rng.normal(size=(T, 2)))
    targets = jax.vmap(lambda q: frame_pose(arm, q, "tip"))(
        jnp.asarray(rng.normal(size=(T + 1, 2))))
    p = dict(target=optim.PerStep(targets), x_ref=X0)
    by_node = sum(problem.running_cost(xs[k], us[k], p, k) for k in range(T))
    by_node += problem.terminal_cost(xs[T], p)
    assert float(problem.total_cost(xs, us, p)) == pytest.approx(float(by_node), rel=1e-14)
    run, term = jax.jit(ddp.objective(problem, p).quadratic)(xs, us)
    for k in range(T + 1):
        last = k == T
        want = quadratic_model(problem.terminal if last else problem.running, xs[k],
                               jnp.zeros(2) if last else us[k], problem.node_params(p, k),
                               1.0 if last else DT)
        got = term if last else tuple(a[k] for a in run)
        for name, a, b in zip(("l", "lx", "lu", "lxx", "lux", "luu"), got, want):
            np.testing.assert_allclose(a, b, rtol=1e-13, atol=1e-13, err_msg=f"{name} {k}")


def test_bad_inputs_raise(arm, problem):
    tip = optim.frame_placement(arm, "tip")
    with pytest.raises(ValueError, match="integrator"):
        optim.Problem(arm, T, DT, [optim.Residual(tip)], [], integrator="euler")
    with pytest.raises(ValueError, match="horizon"):
        optim.Problem(arm, 0, DT, [optim.Residual(tip)], [])
    with pytest.raises(ValueError, match="u_lower"):
        optim.Problem(arm, T, DT, [], [], u_lower=1.0, u_upper=-1.0)
    with pytest.raises(TypeError, match="Residual or Cost"):
        optim.Problem(arm, T, DT, [tip], [])
    with pytest.raises(ValueError, match="x0"):
        optim.solve(problem, jnp.zeros(3), _params(*TARGET, X0))
    with pytest.raises(ValueError, match="u_init"):
        optim.solve(problem, X0, _params(*TARGET, X0), jnp.zeros((T, 3)))
