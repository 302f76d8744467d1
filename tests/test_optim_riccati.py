"""The native Riccati backward pass against the XLA scan it replaces (random stage models,
general steps and semi-implicit Euler ones given by their factors, with and without gaps,
without and with an active control box, float32 and float64, under jax.vmap), and its
failure signal."""

from types import SimpleNamespace

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from lietorch_cartan.dynamics._fast import native
from lietorch_cartan.optim import _dynamics, _riccati, ddp

pytestmark = pytest.mark.skipif(not native.available(), reason="needs a C++ compiler")
T, NX, NU, DT = 7, 6, 3, 0.05


def stage_models(seed, dtype, spd=True, euler=False):
    """(lin as ddp._linearise returns it, gaps); ``euler``: the steps semi-implicit Euler
    ones, their factors (∂q̈/∂q, ∂q̈/∂q̇, M⁻¹) in lin."""
    rng = np.random.default_rng(seed)

    def sym(n, shift):
        a = rng.normal(size=(n, n))
        return a @ a.T / n + shift * np.eye(n)

    if euler:
        factors = (rng.normal(size=(T, NU, NU)), rng.normal(size=(T, NU, NU)),
                   np.stack([sym(NU, 0.5) for _ in range(T)]))
        fx, fu = map(np.asarray, _dynamics.euler_jacobians(DT, *factors))
    else:
        factors = None
        fx = np.eye(NX) + 0.1 * rng.normal(size=(T, NX, NX))
        fu = 0.1 * rng.normal(size=(T, NX, NU))
    lx, lu = rng.normal(size=(T, NX)), rng.normal(size=(T, NU))
    lxx = np.stack([sym(NX, 0.1) for _ in range(T)])
    luu = np.stack([sym(NU, 0.5 if spd else -3.0) for _ in range(T)])
    lux = 0.1 * rng.normal(size=(T, NU, NX))
    Vx, Vxx = rng.normal(size=NX), sym(NX, 1.0)
    gaps = 0.01 * rng.normal(size=(T + 1, NX))
    cast = lambda a: jnp.asarray(a, dtype)  # noqa: E731
    lin = (cast(fx), cast(fu), None if factors is None else tuple(map(cast, factors)),
           (None, *map(cast, (lx, lu, lxx, lux, luu))),
           (None, cast(Vx), None, cast(Vxx), None, None))
    return lin, cast(gaps)


PROBLEM = SimpleNamespace(nx=NX, nu=NU, horizon=T, dt=DT)


def backward(lin, gaps, reg, native_pass: bool, monkeypatch, box=None):
    """ddp._backward on the native pass or the XLA scan; ``box`` None or (us, lo, hi)."""
    with monkeypatch.context() as m:
        m.setattr(_riccati, "available", lambda dtype, nz: native_pass)
        if box is None:
            us = jnp.zeros((T, NU), lin[0].dtype)
            return ddp._backward(PROBLEM, us, gaps, lin, reg, None, None, boxed=False)
        return ddp._backward(PROBLEM, box[0], gaps, lin, reg, box[1], box[2], boxed=True)


def box(seed, dtype):
    """(us, lo, hi): controls and a box (one side infinite) that clamps some of δu."""
    rng = np.random.default_rng(seed)
    us = jnp.asarray(rng.normal(size=(T, NU)), dtype)
    return us, jnp.asarray([-0.3, -np.inf, -1.0], dtype), jnp.asarray([0.2, 0.5, np.inf], dtype)


@pytest.mark.parametrize("dtype, tol", [(jnp.float64, 1e-12), (jnp.float32, 2e-5)])
@pytest.mark.parametrize("with_gaps", [False, True])
@pytest.mark.parametrize("euler", [False, True])
@pytest.mark.parametrize("boxed", [False, True])
def test_native_pass_equals_the_xla_scan(dtype, tol, with_gaps, euler, boxed, monkeypatch):
    lin, gaps = stage_models(0, dtype, euler=euler)
    gaps = gaps if with_gaps else None
    reg = jnp.asarray(1e-3, dtype)
    b = box(0, dtype) if boxed else None
    ours = backward(lin, gaps, reg, True, monkeypatch, b)
    ref = backward(lin, gaps, reg, False, monkeypatch, b)
    if boxed:  # the box is active: some controls clamped at some nodes, some free
        k = np.asarray(ref[0])
        at_bound = np.isclose(np.asarray(b[0]) - k, np.asarray(b[1])) | np.isclose(
            np.asarray(b[0]) - k, np.asarray(b[2]))
        assert 0 < at_bound.sum() < at_bound.size
    names = ("k", "K", "d1", "d2", "Vxx_f", "ok", "grad")
    assert bool(ours[5]) and bool(ref[5])
    for name, a, b in zip(names, ours, ref):
        if b is None:
            assert a is None, name
            continue
        assert a.dtype == b.dtype, name
        scale = max(float(jnp.max(jnp.abs(b))), 1.0)
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), atol=tol * scale, rtol=0,
                                   err_msg=name)


@pytest.mark.parametrize("euler", [False, True])
@pytest.mark.parametrize("boxed", [False, True])
def test_native_pass_under_vmap_equals_one_by_one(euler, boxed, monkeypatch):
    cases = [stage_models(seed, jnp.float64, euler=euler) for seed in range(3)]
    lins = jax.tree.map(lambda *xs: jnp.stack(xs), *[c[0] for c in cases])
    gaps = jnp.stack([c[1] for c in cases])
    regs = jnp.asarray([1e-9, 1e-3, 1.0])
    us, lo, hi = box(1, jnp.float64) if boxed else (jnp.zeros((T, NU)), None, None)
    with monkeypatch.context() as m:
        m.setattr(_riccati, "available", lambda dtype, nz: True)
        batched = jax.jit(jax.vmap(lambda lin, g, r: ddp._backward(
            PROBLEM, us, g, lin, r, lo, hi, boxed=boxed)))(lins, gaps, regs)
        for b, (lin, g) in enumerate(cases):
            one = ddp._backward(PROBLEM, us, g, lin, regs[b], lo, hi, boxed=boxed)
            for a, c in zip(batched, one):
                np.testing.assert_array_equal(np.asarray(a[b]), np.asarray(c))


@pytest.mark.parametrize("euler", [False, True])
def test_native_pass_reports_an_indefinite_q_uu(euler, monkeypatch):
    lin, _ = stage_models(1, jnp.float64, spd=False, euler=euler)
    ours = backward(lin, None, jnp.asarray(1e-9), True, monkeypatch)
    ref = backward(lin, None, jnp.asarray(1e-9), False, monkeypatch)
    assert not bool(ours[5]) and not bool(ref[5])
