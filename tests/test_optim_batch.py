"""optim.solve_batch: each problem's solution is its own solve's, whatever the worker split
(parts padded to equal size), with shared or per-problem x0, warm starts and torque boxes,
on the CPU's threads and on the vmapped rounds of other backends (narrowed as problems
stop); bad batches refused."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from lietorch_cartan import models, optim
from lietorch_cartan.kinematics import frame_pose
from lietorch_cartan.optim import batch as batch_module

GRAVITY = (0.0, -9.81, 0.0)
B = 5


@pytest.fixture(scope="module")
def setup():
    arm = models.planar_2link()
    tip = optim.frame_placement(arm, "tip")
    problem = optim.Problem(arm, 15, 0.02, gravity=GRAVITY,
                            running=[optim.Residual(tip, 1.0),
                                     optim.Residual(optim.state_error(), 0.1),
                                     optim.Residual(optim.control_error(), 0.01)],
                            terminal=[optim.Residual(tip, 100.0)])
    x0 = jnp.array([-1.2, 0.4, 0.0, 0.0])
    angles = jnp.stack([jnp.linspace(0.3, 0.9, B), jnp.linspace(0.9, 0.2, B)], axis=1)
    params = jax.vmap(lambda q: dict(target=frame_pose(arm, q, "tip"), x_ref=x0))(angles)
    return problem, x0, params


def _one(params, i):
    return jax.tree.map(lambda a: a[i], params)


def _check(batched, singles):
    for i, s in enumerate(singles):
        assert int(batched.iterations[i]) == int(s.iterations), i
        assert bool(batched.converged[i]) == bool(s.converged), i
        for name in ("x", "u", "K", "cost"):
            np.testing.assert_allclose(getattr(batched, name)[i], getattr(s, name),
                                       rtol=1e-10, atol=1e-10, err_msg=f"{name}, problem {i}")


@pytest.mark.parametrize("workers", [1, 2, 3])  # 3: parts of 2, the last padded
def test_solve_batch_is_each_problems_solve(setup, workers):
    problem, x0, params = setup
    x0s = x0 + 0.05 * jnp.arange(B)[:, None]
    hi = jnp.array([30.0, 4.0])  # shared box: the elbow torque clips
    out = optim.solve_batch(problem, x0s, params, u_lower=-hi, u_upper=hi, workers=workers,
                            max_iter=100)
    assert out.x.shape == (B, problem.horizon + 1, 4) and out.iterations.shape == (B,)
    singles = [optim.solve(problem, x0s[i], _one(params, i), u_lower=-hi, u_upper=hi,
                           max_iter=100) for i in range(B)]
    assert any(np.any(np.abs(np.asarray(s.u)) == 4.0) for s in singles)
    assert all(bool(s.converged) for s in singles)
    _check(out, singles)


def test_solve_batch_warm_starts_and_the_vmapped_path(setup, monkeypatch):
    """Per-problem u_init and x_init (multiple shooting); the same batch through the
    vmapped call that other backends take."""
    problem, x0, params = setup
    rng = np.random.default_rng(0)
    u_init = jnp.asarray(rng.normal(size=(B, problem.horizon, 2)))
    x_init = jnp.asarray(rng.normal(size=(B, problem.horizon + 1, 4))) * 0.1 + x0
    out = optim.solve_batch(problem, x0, params, u_init, x_init, workers=2)
    singles = [optim.solve(problem, x0, _one(params, i), u_init[i], x_init[i])
               for i in range(B)]
    _check(out, singles)
    shared = optim.solve_batch(problem, x0, params, u_init[1], x_init[1], workers=2)
    _check(jax.tree.map(lambda a: a[1:2], shared), singles[1:2])  # one guess for all
    monkeypatch.setattr(jax, "default_backend", lambda: "gpu")
    _check(optim.solve_batch(problem, x0, params, u_init, x_init), singles)
    _check(optim.solve_batch(problem, x0, params, u_init, x_init, narrow=True), singles)


def test_rounds_narrow_the_batch_and_keep_each_problems_solve(setup, monkeypatch):
    """The vmapped path in rounds (other backends'): resumed from the DDP's state every
    2 iterations and narrowed to the problems still running (halved while ≥ 2 lanes: 12, 6, 3),
    each problem's solution and log are its own solve's, from an infeasible start with a
    torque box, one of them running to max_iter unconverged (the straggler)."""
    problem, x0, _ = setup
    n = 12
    angles = jnp.stack([jnp.linspace(0.3, 2.9, n), jnp.linspace(0.9, -1.2, n)], axis=1)
    arm = problem.model
    params = jax.vmap(lambda q: dict(target=frame_pose(arm, q, "tip"), x_ref=x0))(angles)
    x_init = x0 + 0.2 * jnp.sin(jnp.arange(n * (problem.horizon + 1.0))).reshape(n, -1, 1)
    hi = jnp.array([30.0, 10.0])
    batch = dict(x0=jnp.broadcast_to(x0, (n, 4)), params=params, x_init=x_init,
                 u_lower=jnp.broadcast_to(-hi, (n, 2)), u_upper=jnp.broadcast_to(hi, (n, 2)))
    widths = []
    programs = batch_module._programs

    def recording(*args):  # the width of every round run
        start, rounds = programs(*args)
        assert sorted(rounds, reverse=True) == [n, n // 2, n // 4]  # 12, 6, 3, built ahead
        return start, {w: lambda *a, w=w, f=f: (widths.append(w), f(*a))[1]
                       for w, f in rounds.items()}

    monkeypatch.setattr(batch_module, "_programs", recording)
    monkeypatch.setattr(jax, "default_backend", lambda: "gpu")  # the XLA passes, as there
    out = batch_module._solve_in_rounds(problem, batch, (("max_iter", 60),), round_iterations=2,
                                        shrink=2, min_width=2)
    singles = [optim.solve(problem, x0, _one(params, i), x_init=x_init[i], u_lower=-hi,
                           u_upper=hi, max_iter=60) for i in range(n)]
    its = [int(s.iterations) for s in singles]
    assert sum(bool(s.converged) for s in singles) == n - 1 and max(its) == 60 > 4 * min(its)
    assert widths[0] == n and min(widths) == 3 and widths == sorted(widths, reverse=True)
    _check(out, singles)
    for i, s in enumerate(singles):
        np.testing.assert_allclose(out.log.cost[i], s.log.cost, rtol=1e-12, equal_nan=True)
        np.testing.assert_array_equal(out.log.step[i], s.log.step)


def test_solve_batch_refuses_bad_batches(setup):
    problem, x0, params = setup
    with pytest.raises(TypeError, match="unsupported option.*progress"):
        optim.solve_batch(problem, x0, params, progress=True)
    with pytest.raises(ValueError, match="leading batch axis"):
        optim.solve_batch(problem, x0, dict(x_ref=jnp.asarray(1.0)))
    with pytest.raises(ValueError, match="disagree on the batch size"):
        optim.solve_batch(problem, x0, dict(params, x_ref=jnp.zeros((B + 1, 4))))
    with pytest.raises(ValueError, match="x0 has 3 problems, params 5"):
        optim.solve_batch(problem, jnp.zeros((3, 4)), params)
    with pytest.raises(ValueError, match=r"x0 must be \(nx,\) or \(B, nx\), got shape \(\)"):
        optim.solve_batch(problem, 0.0, params)
