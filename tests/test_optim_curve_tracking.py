"""Time-varying parameters (optim.PerStep) and tracking a curve of stationary acceleration
(optim.stationary_curve_path) on a planar 3-link chain, T = 20: a constant PerStep against
the plain parameter, total_cost against a sum written out node by node, the tracked path
against the exact tracker's cost bound and the minimum-torque reach, vmap over paths, and
the gradient of the optimal cost in a node's pose against re-solved differences.

One Problem serves both the reach and the tracking: its running placement term reads
``p["path"]``, a plain SE3 (the target at every node: the minimum-torque reach, the effort
½w_u‖τ‖²) or a PerStep of poses (the curve). The 3-link chain reaches every planar pose of
its workspace (3 joints for SE(2)), and a stationary curve between planar poses at rest
stays planar, so the path can be followed exactly."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from lietorch_cartan import curves, dynamics, models, optim
from lietorch_cartan.dynamics import gravity_torques
from lietorch_cartan.groups import SE3
from lietorch_cartan.kinematics import frame_pose
from lietorch_cartan.optim import _dynamics
from lietorch_cartan.optim.constrained import constraint_values

GRAVITY = (0.0, -9.81, 0.0)
T, DT = 20, 0.025
L = 0.5  # link lengths
X0 = jnp.array([-1.0, 0.8, 0.5, 0.0, 0.0, 0.0])
Q_GOAL = jnp.array([0.3, 0.9, -0.4])
Q_OTHER = jnp.array([0.1, 1.3, -0.9])  # a second goal for the vmap test
W_PATH, W_STATE, W_CONTROL, W_TERMINAL = 100.0, 1e-3, 1e-3, 100.0
TIGHT = 1e-13  # DDP tolerance where finite differences compare re-solved costs


@pytest.fixture(scope="module")
def arm():
    return models.planar_chain(3, lengths=L)


@pytest.fixture(scope="module")
def problem(arm):
    return optim.Problem(
        arm, T, DT, gravity=GRAVITY,
        running=[optim.Residual(optim.frame_placement(arm, "tip", target="path"), W_PATH),
                 optim.Residual(optim.state_error(), W_STATE),
                 optim.Residual(optim.control_error(), W_CONTROL)],
        terminal=[optim.Residual(optim.frame_placement(arm, "tip"), W_TERMINAL)])


_bvp = jax.jit(curves.solve_bvp)


def _curve(arm, q_goal):
    c = _bvp(frame_pose(arm, X0[:3], "tip"), frame_pose(arm, q_goal, "tip"), jnp.zeros(6),
             jnp.zeros(6), T * DT)
    assert bool(c.converged)
    return c


def _params(arm, q_goal, path=None):
    """The reach to the tip pose at q_goal (path None: that pose at every node) or the
    tracking of ``path``."""
    target = frame_pose(arm, q_goal, "tip")
    return dict(target=target, x_ref=X0, path=target if path is None else path)


def _solve(problem, p, u_init, tol=1e-10):
    return optim.solve(problem, X0, p, u_init, tol=tol)


@pytest.fixture(scope="module")
def cold(arm):
    """The default start (gravity torques at q0), explicit so that the solves share one
    compilation per parameter structure."""
    return jnp.broadcast_to(gravity_torques(arm, X0[:3], GRAVITY), (T, 3))


@pytest.fixture(scope="module")
def curve(arm):
    return _curve(arm, Q_GOAL)


@pytest.fixture(scope="module")
def path(curve):
    return optim.stationary_curve_path(curve, T, DT)


@pytest.fixture(scope="module")
def reach(arm, problem, cold):
    s = _solve(problem, _params(arm, Q_GOAL), cold, TIGHT)
    assert bool(s.converged)
    return s


@pytest.fixture(scope="module")
def tracking(arm, problem, path, cold):
    s = _solve(problem, _params(arm, Q_GOAL, path), cold, TIGHT)
    assert bool(s.converged)
    return s


def _pose_errors(arm, xs, poses):
    """‖log(Pₖ⁻¹ G_tip(qₖ))‖ (T+1,) against the poses P (an SE3 batch (T+1,))."""
    G = jax.vmap(lambda q: frame_pose(arm, q, "tip"))(xs[:, :3])
    return np.linalg.norm(np.asarray((poses.inverse() @ G).log()), axis=-1)


def test_path_samples_the_curve(arm, path):
    """The poses run from the tip's pose at q0 to the goal's, in the plane."""
    assert path.values.batch_shape == (T + 1,)
    goal = frame_pose(arm, Q_GOAL, "tip")
    start = frame_pose(arm, X0[:3], "tip")
    assert np.abs(np.asarray((start.inverse() @ path.values[0]).log())).max() < 1e-14
    assert np.abs(np.asarray((goal.inverse() @ path.values[T]).log())).max() < 1e-10
    # planar: no z translation, rotation about z only
    assert np.abs(np.asarray(path.values.translation[:, 2])).max() < 1e-12
    assert np.abs(np.asarray(path.values.rotation.log()[:, :2])).max() < 1e-12


def test_constant_per_step_is_the_plain_parameter(arm, problem, reach, cold):
    """A PerStep holding the target at every node solves to the plain parameter's
    solution: same iterations, states, controls and cost to rounding."""
    p = _params(arm, Q_GOAL)
    const = dict(p, path=optim.PerStep(jax.tree.map(
        lambda a: jnp.broadcast_to(a, (T + 1,) + a.shape), p["target"])))
    s = _solve(problem, const, cold, TIGHT)
    assert int(s.iterations) == int(reach.iterations)
    np.testing.assert_allclose(s.cost, reach.cost, rtol=1e-12)
    np.testing.assert_allclose(s.x, reach.x, atol=1e-12)
    np.testing.assert_allclose(s.u, reach.u, atol=1e-10)  # τ ~ 10 N·m
    np.testing.assert_allclose(problem.total_cost(s.x, s.u, const),
                               problem.total_cost(s.x, s.u, p), rtol=1e-14)


def test_total_cost_is_the_sum_over_nodes_of_each_row(arm, problem, path):
    """total_cost with a PerStep against the objective written out node by node (row k of
    the path at step k, the terminal cost at x_T), on random states and controls; and a
    terminal term reading the path sees row T, a constraint at step k row k."""
    rng = np.random.default_rng(1)
    xs, us = jnp.asarray(rng.normal(size=(T + 1, 6))), jnp.asarray(rng.normal(size=(T, 3)))
    p = _params(arm, Q_GOAL, path)

    def err(pose, q):
        return (pose.inverse() @ frame_pose(arm, q, "tip")).log()

    expected = 0.0
    for k in range(T):
        r = err(path.values[k], xs[k, :3])
        expected += DT * 0.5 * (W_PATH * r @ r + W_STATE * (xs[k] - X0) @ (xs[k] - X0)
                                + W_CONTROL * us[k] @ us[k])
    r = err(p["target"], xs[T, :3])
    expected += 0.5 * W_TERMINAL * r @ r
    np.testing.assert_allclose(problem.total_cost(xs, us, p), expected, rtol=1e-13)

    both = optim.Problem(
        arm, T, DT, gravity=GRAVITY, running=[],
        terminal=[optim.Residual(optim.frame_placement(arm, "tip", target="path"))],
        constraints=[optim.Equality(lambda x, u, p: x[:3] - p["goal"])])
    goals = jnp.asarray(rng.normal(size=(T + 1, 3)))
    p2 = dict(path=path, goal=optim.PerStep(goals))
    r = err(path.values[T], xs[T, :3])
    np.testing.assert_allclose(both.total_cost(xs, us, p2), 0.5 * r @ r, rtol=1e-13)
    h = constraint_values(both, xs, us, p2).eq
    np.testing.assert_allclose(h, xs[:-1, :3] - goals[:-1], rtol=0, atol=0)


def _exact_tracker(arm, path):
    """Controls (T, 3) whose semi-implicit Euler rollout from X0 puts the tip on the path at
    every node: closed-form inverse kinematics qₖ of the planar poses (elbow branch of q0),
    q̇ₖ₊₁ = (qₖ₊₁ − qₖ)/dt, q̈ₖ = (q̇ₖ₊₁ − q̇ₖ)/dt, τₖ = RNEA(qₖ, q̇ₖ, q̈ₖ)."""
    p = np.asarray(path.values.translation)
    phi = np.unwrap(np.asarray(path.values.rotation.log())[:, 2])
    w = p[:, :2] - L * np.stack([np.cos(phi), np.sin(phi)], -1)
    q2 = np.arccos((np.sum(w * w, -1) - 2 * L * L) / (2 * L * L))  # q0's branch: q2 > 0
    q1 = np.arctan2(w[:, 1], w[:, 0]) - np.arctan2(L * np.sin(q2), L + L * np.cos(q2))
    q1 = np.unwrap(q1)
    q = np.stack([q1, q2, phi - q1 - q2], -1)
    np.testing.assert_allclose(q[0], X0[:3], atol=1e-12)
    v = np.concatenate([np.zeros((1, 3)), np.diff(q, axis=0) / DT])
    a = np.diff(v, axis=0) / DT
    return dynamics.rnea(arm, jnp.asarray(q[:-1]), jnp.asarray(v[:-1]), jnp.asarray(a),
                         GRAVITY)


def test_tracking_follows_the_curve(arm, problem, path, reach, tracking):
    """The exact tracker (zero path error) costs J_track (its torques and the small state
    term); the optimum costs no more, J* ≤ J_track, and every term of J* is non-negative,
    so each node's pose error is bounded by the weights: dt·w_p/2·‖rₖ‖² ≤ J_track (k < T),
    w_T/2·‖r_T‖² ≤ J_track (the path ends at the target), and their mean square by
    dt·w_p/2·Σₖ‖rₖ‖² ≤ J_track. The minimum-torque reach leaves the path by far more (it
    heads for the target at once): ≥ 10× the tracking's largest error."""
    p = _params(arm, Q_GOAL, path)
    u = _exact_tracker(arm, path)
    xs = _dynamics.rollout(problem, X0, u)
    assert _pose_errors(arm, xs, path.values).max() < 1e-9
    j_track = float(problem.total_cost(xs, u, p))
    assert float(tracking.cost) <= j_track
    bound = np.sqrt(2 * j_track / np.r_[np.full(T, DT * W_PATH), W_TERMINAL])
    bound[T] += 1e-9  # the terminal term compares with the target, path[T] to 1e-10
    err = _pose_errors(arm, tracking.x, path.values)
    assert np.all(err <= bound)
    rms = np.sqrt(np.mean(err[:T] ** 2))
    assert rms <= np.sqrt(2 * j_track / (DT * W_PATH * T))
    reach_err = _pose_errors(arm, reach.x, path.values)
    assert err.max() < 0.1 * reach_err.max()
    print(f"J_track {j_track:.4g}, J* {float(tracking.cost):.4g}; pose error: tracking max "
          f"{err.max():.3g} (bound {bound[:-1].max():.3g}), rms {rms:.3g} (bound "
          f"{np.sqrt(2 * j_track / (DT * W_PATH * T)):.3g}), reach max {reach_err.max():.3g}")


def test_vmap_over_paths_matches_one_by_one(arm, problem, path, tracking, cold):
    other = optim.stationary_curve_path(_curve(arm, Q_OTHER), T, DT)
    ps = [_params(arm, Q_GOAL, path), _params(arm, Q_OTHER, other)]
    batched = jax.vmap(lambda p: _solve(problem, p, cold, TIGHT))(
        jax.tree.map(lambda *a: jnp.stack(a), *ps))
    assert batched.x.shape == (2, T + 1, 6)
    for i, p in enumerate(ps):
        one = tracking if i == 0 else _solve(problem, p, cold, TIGHT)
        assert bool(one.converged) and bool(batched.converged[i])
        assert int(batched.iterations[i]) == int(one.iterations)
        np.testing.assert_allclose(batched.cost[i], one.cost, rtol=1e-9)
        np.testing.assert_allclose(batched.u[i], one.u, atol=1e-7)
    assert np.abs(np.asarray(batched.u[0] - batched.u[1])).max() > 1.0  # different paths


def test_cost_gradient_in_a_node_pose_matches_resolved_differences(arm, problem, path,
                                                                   tracking):
    """dJ*/dtₖ (translation of the path's pose at node k) by the envelope theorem against
    central differences of optimal costs re-solved to d₁ < 1e-13 (h = 1e-4 as in
    test_optim_extras); row T is read by no term, its gradient exactly 0."""
    p = _params(arm, Q_GOAL, path)
    grad = optim.cost_gradient(problem, p, tracking)["path"]
    assert isinstance(grad, optim.PerStep)
    g = np.asarray(grad.values.translation)
    assert np.all(g[T] == 0.0)
    h = 1e-4
    for k, i in ((6, 0), (13, 1)):
        fd = []
        for sign in (1, -1):
            t = path.values.translation.at[k, i].add(sign * h)
            moved = optim.PerStep(SE3(path.values.rotation, t))
            s = _solve(problem, _params(arm, Q_GOAL, moved), tracking.u, TIGHT)
            assert bool(s.converged)
            fd.append(float(s.cost))
        fd = (fd[0] - fd[1]) / (2 * h)
        np.testing.assert_allclose(g[k, i], fd, rtol=1e-5, atol=1e-8)
        assert abs(g[k, i]) > 1e-4  # the pose does pull on the optimum


def test_bad_per_step_and_path_raise(arm, problem, curve, path):
    xs, us = jnp.zeros((T + 1, 6)), jnp.zeros((T, 3))
    short = optim.PerStep(path.values[:T])
    with pytest.raises(ValueError, match="leading axis"):
        problem.total_cost(xs, us, _params(arm, Q_GOAL, short))
    with pytest.raises(ValueError, match="node k"):
        problem.running_cost(xs[0], us[0], _params(arm, Q_GOAL, path))
    with pytest.raises(ValueError, match="horizon"):
        optim.stationary_curve_path(curve, T + 1, DT)
    with pytest.raises(TypeError, match="StationaryCurve"):
        optim.stationary_curve_path(path, T, DT)
