"""The native forward pass (`optim._forward`) against the XLA scan it replaces, on the
Kinova (three continuous joints, whose feedback differences wrap): with and without gaps,
a torque box that clips, float64 and float32, under jax.vmap (lanes and the one-by-one
tail), and where it does not apply."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from lietorch_cartan import optim
from lietorch_cartan.dynamics._fast import native
from lietorch_cartan.groups import SE3, SO3
from lietorch_cartan.models import robots
from lietorch_cartan.optim import _dynamics, _forward, ddp

pytestmark = pytest.mark.skipif(not native.available(), reason="needs a C++ compiler")
T = 12


@pytest.fixture(scope="module")
def kinova():
    return robots.load_example_robot("kinova")


def _problem(model, **kw):
    return optim.reach_problem(model, "j2s6s200_end_effector", horizon=T, dt=0.01,
                               weights=dict(placement=1.0, state=0.1, control=0.1,
                                            terminal=1000.0), **kw)


def _case(model, seed, dtype):
    """A trajectory, gains and gaps; the current states' continuous angles 2π away from
    the rolled-out ones at some nodes (the feedback must wrap them)."""
    rng = np.random.default_rng(seed)
    nv = model.nv
    x0 = np.concatenate([rng.uniform(-1, 1, nv), 0.1 * rng.normal(size=nv)])
    xs = np.tile(x0, (T + 1, 1)) + 0.05 * rng.normal(size=(T + 1, 2 * nv))
    circle = np.flatnonzero(np.asarray(model.topology.joint_types) == "continuous")
    assert circle.size == 3
    xs[3:7, circle] += 2 * np.pi
    us = 5.0 * rng.normal(size=(T, nv))
    k = rng.normal(size=(T, nv))
    K = 2.0 * rng.normal(size=(T, nv, 2 * nv))
    gaps = 0.01 * rng.normal(size=(T + 1, 2 * nv))
    target = SE3(SO3.identity(), jnp.asarray([0.6, 0.2, 0.5], dtype))
    params = dict(target=target, x_ref=jnp.asarray(x0, dtype))
    cast = lambda a: jnp.asarray(a, dtype)  # noqa: E731
    return params, *map(cast, (x0, xs, us, k, K, gaps))


def _forward_pass(problem, params, x0, xs, us, k, K, gaps, alpha, lo, hi, native_pass,
                  monkeypatch):
    with monkeypatch.context() as m:
        m.setattr(_forward, "available", lambda problem, dtype: native_pass)
        obj = ddp.objective(problem, params)
        return jax.jit(lambda *a: ddp._forward(problem, *a, obj, lo, hi))(
            x0, xs, us, gaps, k, K, alpha)


@pytest.mark.parametrize("dtype, tol", [(jnp.float64, 1e-12), (jnp.float32, 2e-4)])
@pytest.mark.parametrize("with_gaps", [False, True])
def test_native_forward_pass_equals_the_scan(kinova, dtype, tol, with_gaps, monkeypatch):
    kinova = kinova.astype(dtype)
    problem = _problem(kinova)
    assert _forward.available(problem, dtype)
    params, x0, xs, us, k, K, gaps = _case(kinova, 0, dtype)
    gaps = gaps if with_gaps else None
    lo, hi = jnp.full(kinova.nv, -8.0, dtype), jnp.full(kinova.nv, 8.0, dtype)
    alpha = jnp.asarray(0.5, dtype)
    ours = _forward_pass(problem, params, x0, xs, us, k, K, gaps, alpha, lo, hi, True,
                         monkeypatch)
    ref = _forward_pass(problem, params, x0, xs, us, k, K, gaps, alpha, lo, hi, False,
                        monkeypatch)
    u_new = np.asarray(ref[1])
    assert np.any(u_new == 8.0) and np.any(u_new == -8.0)  # the box clips some controls
    for name, a, b in zip(("x", "u", "gaps", "cost"), ours, ref):
        if b is None:
            assert a is None and not with_gaps, name
            continue
        assert a.dtype == b.dtype, name
        scale = max(float(jnp.max(jnp.abs(b))), 1.0)
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), atol=tol * scale, rtol=0,
                                   err_msg=name)


@pytest.mark.parametrize("batch", [3, 9])  # the one-by-one tail alone; two lane groups + 1
def test_native_forward_pass_under_vmap_equals_one_by_one(kinova, batch, monkeypatch):
    problem = _problem(kinova)
    params, x0, xs, us, k, K, gaps = _case(kinova, 1, jnp.float64)
    rng = np.random.default_rng(2)
    Ks = K + 0.1 * jnp.asarray(rng.normal(size=(batch,) + K.shape))
    alphas = jnp.asarray(rng.uniform(0.1, 1.0, batch))
    his = jnp.asarray(rng.uniform(5.0, 20.0, (batch, kinova.nv)))
    with monkeypatch.context() as m:
        m.setattr(_forward, "available", lambda problem, dtype: True)
        obj = ddp.objective(problem, params)
        def one(K, a, hi):
            return ddp._forward(problem, x0, xs, us, gaps, k, K, a, obj, -hi, hi)

        batched = jax.jit(jax.vmap(one))(Ks, alphas, his)
        for b in range(batch):
            single = jax.jit(one)(Ks[b], alphas[b], his[b])
            for name, x, y in zip(("x", "u", "gaps", "cost"), batched, single):
                np.testing.assert_allclose(np.asarray(x[b]), np.asarray(y), rtol=1e-13,
                                           atol=1e-13, err_msg=f"{name}, problem {b}")


@pytest.mark.parametrize("dtype, tol", [(jnp.float64, 1e-12), (jnp.float32, 2e-4)])
def test_native_rollout_equals_the_scan(kinova, dtype, tol):
    """The solve's initial rollout (`_forward.rollout`: the pass at α = 1 with zero gains)
    is `_dynamics.rollout`'s scan, under jax.vmap too, and ``solve`` starts from it."""
    kinova = kinova.astype(dtype)
    problem = _problem(kinova)
    _, x0, _, us, *_ = _case(kinova, 3, dtype)
    ref = jax.jit(lambda x0, us: _dynamics.rollout(problem, x0, us))(x0, us)
    ours = jax.jit(lambda x0, us: _forward.rollout(problem, x0, us))(x0, us)
    assert ours.dtype == ref.dtype and ours.shape == (T + 1, 2 * kinova.nv)
    assert float(jnp.max(jnp.abs(ref[1:] - x0))) > 0.1  # the controls move the arm
    scale = max(float(jnp.max(jnp.abs(ref))), 1.0)
    np.testing.assert_allclose(np.asarray(ours), np.asarray(ref), atol=tol * scale, rtol=0)
    us5 = us + 0.05 * jnp.arange(5, dtype=dtype)[:, None, None]
    batched = jax.jit(jax.vmap(lambda u: _forward.rollout(problem, x0, u)))(us5)
    for b in range(5):
        one = _dynamics.rollout(problem, x0, us5[b])
        np.testing.assert_allclose(np.asarray(batched[b]), np.asarray(one),
                                   atol=tol * max(float(jnp.max(jnp.abs(one))), 1.0), rtol=0)
    start = ddp._initial_states(problem, x0, us, None)
    assert start[1] is None
    np.testing.assert_array_equal(np.asarray(start[0]), np.asarray(ours))


def test_native_forward_pass_applies_to_fixed_base_euler_only(kinova):
    assert _forward.available(_problem(kinova), jnp.float64)
    assert not _forward.available(_problem(kinova, integrator="rk4"), jnp.float64)
    assert not _forward.available(_problem(kinova), jnp.float16)
