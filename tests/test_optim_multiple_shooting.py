"""Multiple shooting (FDDP gaps) in optim.solve, on Craig's planar 2-link arm, T = 20: from
infeasible state guesses with large gaps (x_init[0] ≠ x0 too) the gaps close by (1 − α) per
accepted step and to exactly 0, the solution is the reference rollout of its controls, its
cost is the feasible-start optimum's and its projected gradient (jax.grad through the
reference rollout) vanishes; a feasible x_init reproduces the single-shooting iterates;
state differences wrap continuous joints."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from lietorch_cartan import dynamics, models, optim
from lietorch_cartan.kinematics import frame_pose
from lietorch_cartan.models import Model, Topology
from lietorch_cartan.optim import _dynamics

GRAVITY = (0.0, -9.81, 0.0)
T, DT = 20, 0.02
X0 = jnp.array([-1.2, 0.4, 0.0, 0.0])
TARGET = (0.6, 0.9)  # the tip's target: its pose at these joint angles
TOL = 1e-12


@pytest.fixture(scope="module")
def arm():
    return models.planar_2link()


@pytest.fixture(scope="module")
def problem(arm):
    tip = optim.frame_placement(arm, "tip")
    return optim.Problem(arm, T, DT, gravity=GRAVITY,
                         running=[optim.Residual(tip, 1.0), optim.Residual(optim.state_error(), 0.1),
                                  optim.Residual(optim.control_error(), 0.01)],
                         terminal=[optim.Residual(tip, 100.0)])


@pytest.fixture(scope="module")
def params(arm):
    return dict(target=frame_pose(arm, jnp.array(TARGET), "tip"), x_ref=X0)


@pytest.fixture(scope="module")
def feasible(problem, params):
    s = optim.solve(problem, X0, params, tol=TOL)
    assert bool(s.converged)
    return s


@pytest.fixture(scope="module")
def reference_cost(problem, params):
    """J(u) through the reference rollout from X0 (independent of the solver's step)."""
    def cost(us):
        q, qd = dynamics.rollout(problem.model, X0[:2], X0[2:], us, DT, gravity=GRAVITY,
                                 impl="reference")
        return problem.total_cost(jnp.concatenate([q, qd], axis=1), us, params)

    return jax.jit(jax.value_and_grad(cost))


def _guess(name):
    """Infeasible state guesses (T+1, 4): all at the target configuration at rest (x̄₀ ≠ x0),
    joint angles interpolated from q0 to it at zero velocity, or N(0, 1.5²) (seed)."""
    qt = jnp.array(TARGET)
    if name == "target":
        return jnp.broadcast_to(jnp.concatenate([qt, jnp.zeros(2)]), (T + 1, 4))
    if name == "interpolated":
        s = jnp.linspace(0.0, 1.0, T + 1)[:, None]
        return jnp.concatenate([X0[:2] + s * (qt - X0[:2]), jnp.zeros((T + 1, 2))], axis=1)
    return jnp.asarray(1.5 * np.random.default_rng(int(name)).normal(size=(T + 1, 4)))


def _check_multiple_shooting(problem, s, reference_cost):
    """Converged; the gaps start above 0.2, leave (1 − α) of themselves after each accepted
    step (FDDP's forward pass; rounding aside) and end exactly 0; the solution is the
    reference rollout of its controls (1e-12) and a first-order optimum: projected gradient
    below 1e-7 of the gradient at the gravity torques."""
    assert bool(s.converged) and not bool(s.failed)
    n = int(s.iterations)
    gap, step = np.asarray(s.log.gap), np.asarray(s.log.step)
    assert gap[0] > 0.2 and gap[n] == 0.0
    for i in np.flatnonzero(gap[:n] > 0):
        np.testing.assert_allclose(gap[i + 1], (1 - step[i]) * gap[i], rtol=1e-9, atol=1e-12)
    q, qd = dynamics.rollout(problem.model, X0[:2], X0[2:], s.u, DT, gravity=GRAVITY,
                             impl="reference")
    np.testing.assert_allclose(s.x, jnp.concatenate([q, qd], axis=1), atol=1e-12)
    cost, grad = reference_cost(s.u)
    np.testing.assert_allclose(cost, s.cost, rtol=1e-12)
    u0 = jnp.broadcast_to(dynamics.gravity_torques(problem.model, X0[:2], GRAVITY), (T, 2))
    assert np.max(np.abs(grad)) < 1e-7 * np.max(np.abs(reference_cost(u0)[1]))
    return gap, step


@pytest.mark.parametrize("guess", ["target", "interpolated", "1"])
def test_infeasible_start_reaches_the_feasible_optimum(problem, params, feasible,
                                                      reference_cost, guess):
    """From zero torques and an infeasible guess (gaps 1.8, 0.29, 5.6 at the start; the
    random one closes them in two steps, α = ½ then 1), multiple shooting reaches the
    feasible start's optimum: cost to 1e-10 relative (both solved to d₁ < 1e-12),
    controls to 1e-5 of their range."""
    s = optim.solve(problem, X0, params, jnp.zeros((T, 2)), _guess(guess), tol=TOL)
    gap, step = _check_multiple_shooting(problem, s, reference_cost)
    if guess == "1":
        assert step[0] == 0.5 and 0 < gap[1] < gap[0]
    np.testing.assert_allclose(s.cost, feasible.cost, rtol=1e-10)
    np.testing.assert_allclose(s.u, feasible.u, atol=1e-5 * np.ptp(np.asarray(feasible.u)))


def test_random_infeasible_starts_reach_first_order_optima(problem, params, reference_cost):
    """The reach is nonconvex: from six N(0, 1.5²) guesses every solve converges, feasible
    and first-order optimal, though seeds 2 and 5 end in other local minima (costs 24.29,
    31.29 against 14.12)."""
    costs = []
    for seed in range(6):
        s = optim.solve(problem, X0, params, jnp.zeros((T, 2)), _guess(str(seed)), tol=TOL)
        _check_multiple_shooting(problem, s, reference_cost)
        costs.append(float(s.cost))
    assert len({round(c, 6) for c in costs}) >= 2


def test_a_feasible_state_guess_reproduces_single_shooting(problem, params, feasible):
    """x_init = the rollout of u_init: gaps at rounding level (the step evaluated apart from
    the rollout's scan), 0 after the first step, and the multiple-shooting iterates are the
    single-shooting ones (same iteration count and steps, cost to rounding)."""
    u0 = jnp.broadcast_to(dynamics.gravity_torques(problem.model, X0[:2], GRAVITY), (T, 2))
    x_init = _dynamics.rollout(problem, X0, u0)
    s = optim.solve(problem, X0, params, u0, x_init, tol=TOL)
    n = int(feasible.iterations)
    gap = np.asarray(s.log.gap)
    assert int(s.iterations) == n and gap[0] < 1e-14 and np.all(gap[1:n + 1] == 0.0)
    np.testing.assert_array_equal(s.log.step[:n], feasible.log.step[:n])
    np.testing.assert_allclose(s.log.cost[:n + 1], feasible.log.cost[:n + 1], rtol=1e-12)
    np.testing.assert_allclose(s.u, feasible.u, atol=1e-10)


def test_bad_state_guess_raises(problem, params):
    with pytest.raises(ValueError, match="x_init"):
        optim.solve(problem, X0, params, None, jnp.zeros((T, 4)))


def test_difference_wraps_continuous_joints_only():
    """⊖ wraps the angle of a continuous joint into [−π, π] (and is exact below π), not a
    revolute angle nor the velocities."""
    top = Topology(parents=(-1, 0), joint_types=("continuous", "revolute"),
                   axes=((0.0, 0.0, 1.0), (0.0, 0.0, 1.0)), joint_names=("a", "b"),
                   body_names=("A", "B"))
    model = Model(top, jnp.array([[1.0, 0, 0, 0]] * 2), jnp.zeros((2, 3)), jnp.ones(2),
                  jnp.zeros((2, 3)), jnp.stack([jnp.eye(3)] * 2))
    x1 = jnp.array([3.0, 3.0, 7.0, 7.0])
    x0 = jnp.array([-3.0, -3.0, 0.0, 0.0])
    d = _dynamics.difference(model, x1, x0)
    np.testing.assert_allclose(d, [6.0 - 2 * np.pi, 6.0, 7.0, 7.0], rtol=1e-15)
    small = jnp.array([0.1234567, -2.5, 0.3, 0.0])
    np.testing.assert_array_equal(_dynamics.difference(model, small, x0 * 0), small)
    err = optim.state_error(model=model)(x1, None, dict(x_ref=x0))
    np.testing.assert_allclose(err, d, rtol=1e-15)


def test_one_full_step_solves_a_linear_quadratic_problem_from_any_guess():
    """Two stacked prismatic joints (x then y, gravity along z): M = diag(m₁ + m₂, m₂), so the
    Euler step is the linear xₖ₊₁ = A xₖ + B uₖ and the quadratic costs make the DDP's model
    exact. From an infeasible guess (gaps ~3, x̄₀ ≠ x0 too) the first step (α = 1, the gaps
    in the backward pass) lands on the optimum: converged at the next check (iterations =
    1), gaps 0, the controls those of the least-squares problem written out by hand from A, B
    to 1e-9 relative (measured 4e-14; without regularisation, μ = 0: μ = 1e-9 alone moves
    them by 1e-7)."""
    top = Topology(parents=(-1, 0), joint_types=("prismatic", "prismatic"),
                   axes=((1.0, 0.0, 0.0), (0.0, 1.0, 0.0)), joint_names=("x", "y"),
                   body_names=("X", "Y"))
    masses, dt, n = np.array([2.0, 0.5]), 0.05, 10
    model = Model(top, jnp.array([[1.0, 0, 0, 0]] * 2), jnp.zeros((2, 3)), jnp.asarray(masses),
                  jnp.zeros((2, 3)), jnp.stack([jnp.eye(3)] * 2))
    w_x, w_u, w_T = 1.0, 0.1, 50.0
    problem = optim.Problem(model, n, dt, gravity=(0.0, 0.0, -9.81),
                            running=[optim.Residual(optim.state_error(), w_x),
                                     optim.Residual(optim.control_error(), w_u)],
                            terminal=[optim.Residual(optim.state_error(), w_T)])
    x0, ref = np.array([0.5, -0.3, 0.0, 0.2]), np.array([1.0, 1.0, 0.0, 0.0])
    x_init = jnp.asarray(2.0 * np.random.default_rng(0).normal(size=(n + 1, 4)))
    s = optim.solve(problem, jnp.asarray(x0), dict(x_ref=jnp.asarray(ref)), jnp.zeros((n, 2)),
                    x_init, reg_init=0.0, reg_min=0.0)
    assert float(s.log.gap[0]) > 2.0 and float(s.log.gap[1]) == 0.0
    assert bool(s.converged) and int(s.iterations) == 1 and float(s.log.step[0]) == 1.0
    # xₖ = Φₖx0 + Gₖu (u stacked), J = Σₖ dt·½(w_x‖xₖ − r‖² + w_u‖uₖ‖²) + ½w_T‖x_T − r‖²
    Minv, eye = np.diag([1 / masses.sum(), 1 / masses[1]]), np.eye(2)
    A = np.block([[eye, dt * eye], [0 * eye, eye]])
    B = np.vstack([dt * dt * Minv, dt * Minv])
    Phi, G = [np.eye(4)], [np.zeros((4, 2 * n))]
    for k in range(n):
        Gk = A @ G[-1]
        Gk[:, 2 * k:2 * k + 2] += B
        Phi.append(A @ Phi[-1])
        G.append(Gk)
    weights = [dt * w_x] * n + [w_T]
    H = sum(w * Gk.T @ Gk for w, Gk in zip(weights, G)) + dt * w_u * np.eye(2 * n)
    g = sum(w * Gk.T @ (Pk @ x0 - ref) for w, Gk, Pk in zip(weights, G, Phi))
    u_star = -np.linalg.solve(H, g).reshape(n, 2)
    np.testing.assert_allclose(s.u, u_star, atol=1e-9 * np.max(np.abs(u_star)))
    np.testing.assert_allclose(s.x, np.stack([Pk @ x0 + Gk @ u_star.ravel()
                                              for Pk, Gk in zip(Phi, G)]), atol=1e-9)
