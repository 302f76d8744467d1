"""Path and terminal constraints (optim.solve_constrained, an augmented Lagrangian around the
box-DDP) on Craig's planar 2-link arm, T = 20, a joint-space reach (position error every
step, state error at the end): a joint position limit and a velocity limit that the
unconstrained optimum violates become active — feasibility, multiplier signs,
complementarity and KKT stationarity (jax.grad of the Lagrangian through the reference
rollout), and the same optimum as SciPy's SLSQP over the controls; a terminal equality; an
infeasible problem reported as failed; vmap against one-by-one solves; URDF limits against
Pinocchio's."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.optimize

from lietorch_cartan import dynamics, models, optim
from lietorch_cartan.optim import _dynamics

GRAVITY = (0.0, -9.81, 0.0)
T, DT = 20, 0.02
X0 = jnp.array([-1.2, 0.4, 0.0, 0.0])
GOAL = jnp.array([-0.6, 0.9, 0.0, 0.0])
Q2_MAX, V1_MAX = 0.8, 3.0  # the unconstrained optimum reaches q2 = 0.91, |q̇1| = 4.7


@pytest.fixture(scope="module")
def arm():
    return models.planar_2link()


def _reach(arm, **kw):
    return optim.Problem(arm, T, DT, gravity=GRAVITY,
                         running=[optim.Residual(lambda x, u, p: x[:2] - p["x_goal"][:2], 1000.0),
                                  optim.Residual(optim.control_error(), 1e-3)],
                         terminal=[optim.Residual(optim.state_error("x_goal"), 100.0)], **kw)


def _limits(arm):
    return [optim.position_limits(arm, -np.inf, [np.inf, Q2_MAX]),
            optim.velocity_limits(arm, [V1_MAX, np.inf])]


@pytest.fixture(scope="module")
def limited(arm):
    return _reach(arm, constraints=_limits(arm), terminal_constraints=_limits(arm))


@pytest.fixture(scope="module")
def free_solution(arm):
    s = optim.solve(_reach(arm), X0, dict(x_goal=GOAL))
    assert bool(s.converged)
    return s


@pytest.fixture(scope="module")
def limited_solution(limited):
    return optim.solve_constrained(limited, X0, dict(x_goal=GOAL))


def _rollout(arm, us):
    q, qd = dynamics.rollout(arm, X0[:2], X0[2:], us, DT, gravity=GRAVITY, impl="reference")
    return jnp.concatenate([q, qd], axis=1)


def _limit_values(xs):
    """g ≤ 0 of the limits at x₀ … x_T (T+1, 3): q2 − 0.8, q̇1 − 3, −3 − q̇1."""
    return jnp.stack([xs[:, 1] - Q2_MAX, xs[:, 2] - V1_MAX, -V1_MAX - xs[:, 2]], axis=1)


def test_unconstrained_optimum_violates_the_limits(free_solution):
    """The mutation check: without the constraints both limits are exceeded."""
    x = np.asarray(free_solution.x)
    assert x[:, 1].max() > Q2_MAX + 0.1 and np.abs(x[:, 2]).max() > V1_MAX + 1.0


def test_active_limits_hold_with_kkt(arm, limited, limited_solution, free_solution):
    """Converged; the limits hold to 1e-8 (measured 8.7e-10, after 13 outer and 30 DDP
    iterations); multipliers ≥ 0, exactly 0 where g < −1e-6 and positive on some active
    constraint of each limit (measured: 14 steps at q2 = 0.8, 7 at q̇1 = 3), where |g| ≤ 1e-8;
    ∇ᵤ(J + Σλᵀg) through the reference rollout < 1e-6 of ∇ᵤJ (measured 7.7e-10: the
    multipliers balance ∇ᵤJ ≠ 0)."""
    s = limited_solution
    assert bool(s.converged) and not bool(s.failed)
    assert float(s.max_inequality) <= 1e-8 and float(s.violation) <= 1e-8
    assert s.multipliers.eq.shape == (T, 0) and s.multipliers.ineq.shape == (T, 3)
    np.testing.assert_allclose(s.x, _rollout(arm, s.u), atol=1e-12)
    g = np.asarray(_limit_values(s.x))
    assert g.max() <= 1e-8
    lam = np.concatenate([np.asarray(s.multipliers.ineq),
                          np.asarray(s.multipliers.terminal_ineq)[None]])
    assert np.all(lam >= 0) and np.all(lam[g < -1e-6] == 0)
    active = lam > 0
    assert active[:, 0].any() and active[:, 1].any()
    assert np.all(np.abs(g[active]) <= 1e-8)  # complementarity
    p = dict(x_goal=GOAL)

    def lagrangian(us, lam):
        xs = _rollout(arm, us)
        return limited.total_cost(xs, us, p) + jnp.sum(lam * _limit_values(xs))

    grad_L = jax.grad(lagrangian)(s.u, jnp.asarray(lam))
    grad_J = jax.grad(lagrangian)(s.u, jnp.zeros_like(lam))
    assert np.max(np.abs(grad_L)) < 1e-6 * np.max(np.abs(grad_J))
    assert float(s.cost) > float(free_solution.cost) * 1.01
    np.testing.assert_allclose(s.cost, limited.total_cost(s.x, s.u, p), rtol=1e-14)


def test_same_optimum_as_slsqp(arm, limited, limited_solution):
    """SciPy's SLSQP over the 40 controls (cost and limits of x₁ … x_T through the same
    rollout, exact Jacobians by JAX, from the gravity torques) finds the same optimum:
    costs to 1e-9 relative, controls to 1e-6 of their range (measured 4e-11, 1.2e-7)."""
    p = dict(x_goal=GOAL)
    rollout = lambda u: _dynamics.rollout(limited, X0, u.reshape(T, 2))  # noqa: E731
    cost = jax.jit(jax.value_and_grad(lambda u: limited.total_cost(rollout(u), u.reshape(T, 2), p)))
    limits = lambda u: -_limit_values(rollout(u))[1:].ravel()  # noqa: E731  (≥ 0 for SciPy)
    cons, jac = jax.jit(limits), jax.jit(jax.jacfwd(limits))
    u0 = np.tile(np.asarray(dynamics.gravity_torques(arm, X0[:2], GRAVITY)), T)
    res = scipy.optimize.minimize(lambda u: tuple(map(np.asarray, cost(u))), u0, jac=True,
                                  method="SLSQP", constraints=[dict(
                                      type="ineq", fun=lambda u: np.asarray(cons(u)),
                                      jac=lambda u: np.asarray(jac(u)))],
                                  options=dict(maxiter=1000, ftol=1e-13))
    assert res.success, res.message
    assert np.min(np.asarray(cons(res.x))) > -1e-8
    s = limited_solution
    np.testing.assert_allclose(s.cost, res.fun, rtol=1e-9)
    u = np.asarray(s.u).ravel()
    np.testing.assert_allclose(u, res.x, atol=1e-6 * np.ptp(u))


@pytest.fixture(scope="module")
def rest_to_rest(arm):
    """Reach GOAL at rest exactly: the terminal equality x_T = GOAL, a weak running cost."""
    return optim.Problem(arm, T, DT, gravity=GRAVITY,
                         running=[optim.Residual(lambda x, u, p: x[:2] - p["x_goal"][:2], 10.0),
                                  optim.Residual(optim.control_error(), 1e-3)], terminal=[],
                         terminal_constraints=[optim.Equality(optim.state_error("x_goal"))])


def test_terminal_equality_holds(arm, rest_to_rest):
    """x_T = GOAL to 1e-8 (measured 1.8e-9 after 13 outer / 31 DDP iterations), while the
    problem without it ends 0.70 from GOAL; the Lagrangian's gradient with the terminal
    multipliers ν is below 1e-6 of ∇ᵤJ (measured 2.9e-7)."""
    p = dict(x_goal=GOAL)
    free = optim.Problem(arm, T, DT, gravity=GRAVITY, running=rest_to_rest.running, terminal=[])
    f = optim.solve(free, X0, p)
    assert bool(f.converged) and np.max(np.abs(np.asarray(f.x[-1] - GOAL))) > 0.1
    s = optim.solve_constrained(rest_to_rest, X0, p)
    assert bool(s.converged) and not bool(s.failed)
    assert float(s.max_equality) <= 1e-8 and float(s.max_inequality) == 0.0
    np.testing.assert_allclose(s.x[-1], GOAL, atol=1e-8)
    nu = s.multipliers.terminal_eq
    assert nu.shape == (4,) and np.max(np.abs(np.asarray(nu))) > 1.0

    def lagrangian(us, nu):
        xs = _rollout(arm, us)
        return rest_to_rest.total_cost(xs, us, p) + nu @ (xs[-1] - GOAL)

    grad_L, grad_J = jax.grad(lagrangian)(s.u, nu), jax.grad(lagrangian)(s.u, 0 * nu)
    assert np.max(np.abs(grad_L)) < 1e-6 * np.max(np.abs(grad_J))


def test_an_infeasible_problem_is_reported_failed(arm, rest_to_rest, capsys):
    """|q̇| ≤ 0.5 cannot bring q1 0.6 rad in 0.4 s: not converged, failed at the penalty's
    cap (measured after 7 outer iterations, |h| = 0.41 left), with the violation reported
    (and shown by the progress display)."""
    lim = optim.velocity_limits(arm, 0.5)
    problem = optim.Problem(arm, T, DT, gravity=GRAVITY, running=rest_to_rest.running,
                            terminal=[], constraints=[lim],
                            terminal_constraints=rest_to_rest.terminal_constraints)
    s = optim.solve_constrained(problem, X0, dict(x_goal=GOAL), penalty_max=1e6, progress=True)
    jax.effects_barrier()
    err = capsys.readouterr().err
    assert "al" in err and "failed" in err and "viol=" in err and "penalty=1.00e+06" in err
    assert not bool(s.converged) and bool(s.failed)
    assert float(s.penalty) == 1e6 and int(s.iterations) < 30
    assert max(float(s.max_equality), float(s.max_inequality)) > 1e-2


def test_vmap_matches_one_by_one(arm):
    """A goal-dependent limit q2 ≤ goal₂ − 0.1 (params): batched solves equal single ones."""
    lim = optim.Inequality(lambda x, u, p: x[1:2] - (p["x_goal"][1] - 0.1))
    problem = _reach(arm, constraints=[lim], terminal_constraints=[lim])
    goals = jnp.stack([GOAL, GOAL + jnp.array([0.2, -0.3, 0.0, 0.0])])
    solve = lambda g: optim.solve_constrained(problem, X0, dict(x_goal=g))  # noqa: E731
    batched = jax.vmap(solve)(goals)
    for i, g in enumerate(goals):
        one = solve(g)
        assert bool(one.converged) and bool(batched.converged[i])
        assert int(batched.iterations[i]) == int(one.iterations)
        assert int(batched.inner_iterations[i]) == int(one.inner_iterations)
        np.testing.assert_allclose(batched.cost[i], one.cost, rtol=1e-9)
        np.testing.assert_allclose(batched.multipliers.ineq[i], one.multipliers.ineq,
                                   atol=1e-6 * np.max(np.abs(np.asarray(one.multipliers.ineq))))
        assert float(one.max_inequality) <= 1e-8


def test_urdf_limits_match_pinocchio():
    pin = pytest.importorskip("pinocchio")
    for name in ("panda", "kinova"):
        urdf = str(models.example_robot_urdf(name))
        model = models.load_example_robot(name)
        lim = models.urdf_joint_limits(urdf, model.joint_names)
        pm = pin.buildModelFromUrdf(urdf)
        iq, nqj, iv = models.pinocchio_indices(model, pm)
        revolute = np.asarray(nqj) == 1
        np.testing.assert_array_equal(lim["lower"][revolute], pm.lowerPositionLimit[iq][revolute])
        np.testing.assert_array_equal(lim["upper"][revolute], pm.upperPositionLimit[iq][revolute])
        assert np.all(np.isinf(lim["lower"][~revolute]))
        assert np.all(np.isinf(lim["upper"][~revolute]))
        np.testing.assert_array_equal(lim["velocity"], pm.velocityLimit[iv])
        np.testing.assert_array_equal(lim["effort"], pm.effortLimit[iv])


def test_bad_constraints_raise(arm, limited):
    with pytest.raises(ValueError, match="solve_constrained"):
        optim.solve(limited, X0, dict(x_goal=GOAL))
    with pytest.raises(ValueError, match="solve_constrained"):
        optim.solve_direct(limited, X0, dict(x_goal=GOAL))
    with pytest.raises(ValueError, match="constraints"):
        optim.cost_gradient(limited, dict(x_goal=GOAL), None)
    with pytest.raises(ValueError, match="no path or terminal constraints"):
        optim.solve_constrained(_reach(arm), X0, dict(x_goal=GOAL))
    with pytest.raises(TypeError, match="Equality or Inequality"):
        _reach(arm, constraints=[lambda x, u, p: x])
    with pytest.raises(ValueError, match="lower must be <= upper"):
        optim.position_limits(arm, 1.0, 0.0)
    with pytest.raises(ValueError, match="positive"):
        optim.velocity_limits(arm, [1.0, 0.0])
