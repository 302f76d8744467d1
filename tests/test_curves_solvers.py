"""Lie-group solvers in diffrax: convergence orders against scipy, group drift, invariants,
adaptive stepping, float32, failure status, vmap."""

import functools

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from _curves_reference import stationary_curve

from lietorch_cartan.curves.invariants import first_integral, inner, lie_quadratic_constant
from lietorch_cartan.curves.solvers import CF4, CG3, RKMK4, RKMK45, LieODETerm, fixed_step_solve
from lietorch_cartan.curves.stationary import (
    first_integral_vf,
    integrate_stationary_acceleration,
)
from lietorch_cartan.groups import SE3, SO3

# A non-commuting SE(3) problem: V̈ = Ad(G) X (eq. 59) with generic data.
XI0 = np.array([0.3, 0.1, -0.2, 1.0, 2.0, 3.0])
V0 = np.array([0.3, -0.5, 0.8, 0.2, 0.4, -0.1])
DV0 = np.array([0.5, 0.2, -0.3, 0.1, -0.6, 0.3])
X = np.array([0.4, -0.2, 0.5, 0.3, 0.1, -0.7])
T_END = 2.0


def _scipy_reference(t_end):
    G0 = np.asarray(SE3.exp(jnp.asarray(XI0)).as_matrix())
    G, V, dV = stationary_curve(G0, V0, DV0, X, [0.0, t_end])
    return G[-1], V[-1], dV[-1]


@functools.partial(jax.jit, static_argnums=0)
def _solve(solver, dt, t1, y0):
    sol = diffrax.diffeqsolve(LieODETerm(first_integral_vf), solver, 0.0, t1, dt, y0,
                              args=jnp.asarray(X), max_steps=10_001,
                              saveat=diffrax.SaveAt(ts=jnp.linspace(0.0, t1, 11)))
    return sol.ys


def _y0(dtype=jnp.float64):
    return (SE3.exp(jnp.asarray(XI0, dtype)), jnp.asarray(V0, dtype), jnp.asarray(DV0, dtype))


@pytest.fixture(scope="module")
def reference():
    return _scipy_reference(T_END)


def _error(ys, ref):
    G, V, dV = ys
    Gref, Vref, dVref = ref
    dG = (G[-1] @ SE3.from_matrix(jnp.asarray(Gref)).inverse()).log()
    return max(np.abs(dG).max(), np.abs(V[-1] - Vref).max(), np.abs(dV[-1] - dVref).max())


@pytest.mark.parametrize("solver,order", [(RKMK4(), 4), (CF4(), 4), (CG3(), 3), (RKMK45(), 5)])
def test_convergence_order(solver, order, reference):
    steps = np.array([25, 50, 100, 200]) if order < 5 else np.array([20, 30, 40, 60])
    errs = np.array([_error(_solve(solver, T_END / n, T_END, _y0()), reference) for n in steps])
    slope = -np.polyfit(np.log(steps), np.log(errs), 1)[0]
    print(type(solver).__name__, dict(zip(steps.tolist(), errs.tolist())), "order", slope)
    assert errs[-1] < 1e-6
    tol = 0.3 if order < 5 else 0.5
    assert abs(slope - order) <= tol, (slope, errs)


@pytest.mark.parametrize("solver", [RKMK4(), CF4(), CG3(), RKMK4(normalize=False)])
def test_group_constraint_and_invariant_drift_1e4_steps(solver):
    """10⁴ steps on [0, 10]: quaternion norm and RᵀR − I stay at rounding (≤ 1e-13; without the
    per-step re-normalisation ≤ 1e-12); in the first-integral form X = Ad(G⁻¹)V̈ and
    ⟨V̈, V̈⟩_{Q_p} are conserved to rounding."""
    G, V, dV = _solve(solver, 1e-3, 10.0, _y0())
    q = np.asarray(G.rotation.wxyz)
    R = np.asarray(G.rotation.as_matrix())
    drift_q = np.abs(np.linalg.norm(q, axis=-1) - 1).max()
    drift_R = np.abs(np.swapaxes(R, -1, -2) @ R - np.eye(3)).max()
    print(type(solver).__name__, solver.normalize, "drift |q|-1", drift_q, "RtR-I", drift_R)
    bound = 1e-13 if solver.normalize else 1e-12
    assert drift_q <= bound and drift_R <= bound
    ddV = jnp.einsum("tij,j->ti", G.adjoint(), jnp.asarray(X))
    Xt = first_integral(G, ddV)
    assert np.abs(Xt - X).max() <= 1e-10
    for alpha, beta in [(1.0, 0.0), (0.0, 1.0), (1.0, 1.0), (-0.5, 2.0)]:
        J = inner(SE3, ddV, ddV, alpha, beta)
        assert np.abs(J - inner(SE3, X, X, alpha, beta)).max() <= 1e-10


def test_third_order_form_invariants():
    """Eq. 56 integrated literally: X, C = V̈ + [V̇, V] and ⟨V̈, V̈⟩ drift ≤ 1e-10 in 10⁴ steps."""
    G0, V0_, dV0_ = _y0()
    ddV0 = G0.adjoint() @ jnp.asarray(X)
    ts = jnp.linspace(0.0, T_END, 11)
    res = jax.jit(lambda *a: integrate_stationary_acceleration(*a, ts, dt=T_END / 10_000,
                                                               form="third_order"))(
        G0, V0_, dV0_, ddV0)
    assert int(res.num_steps) == 10_000 and bool(res.converged)
    Xt = first_integral(res.G, res.ddV)
    C = lie_quadratic_constant(SE3, res.V, res.dV, res.ddV)
    assert np.abs(Xt - X).max() <= 1e-10
    assert np.abs(C - C[0]).max() <= 1e-10
    for alpha, beta in [(1.0, 0.0), (0.0, 1.0), (1.0, 1.0)]:
        J = inner(SE3, res.ddV, res.ddV, alpha, beta)
        assert np.abs(J - J[0]).max() <= 1e-10
    # the same curve as the first-integral form
    ref = _solve(RKMK4(), T_END / 10_000, T_END, _y0())
    assert np.abs((res.G @ ref[0].inverse()).log()).max() < 1e-11


def test_rkmk45_on_vector_space_is_dopri5():
    """With only array leaves RKMK is plain RK: RKMK45 must equal diffrax.Dopri5 step by step."""
    vf = lambda t, y, args: (-y[1] * jnp.cos(t), y[0] - 0.3 * y[1] ** 2)  # noqa: E731
    y0 = (jnp.array(0.7), jnp.array(-0.2))
    kw = dict(t0=0.0, t1=3.0, dt0=0.1, y0=y0, saveat=diffrax.SaveAt(ts=jnp.linspace(0, 3, 31)))
    ours = diffrax.diffeqsolve(LieODETerm(vf), RKMK45(), **kw).ys
    theirs = diffrax.diffeqsolve(diffrax.ODETerm(vf), diffrax.Dopri5(), **kw).ys
    for a, b in zip(ours, theirs):
        # dense output differs (Hermite vs Dopri5's quartic) only between steps; ts are on steps
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-14)


def test_adaptive_rkmk45(reference):
    """PID-controlled RKMK45: the error follows the tolerance and needs few steps."""
    f = jax.jit(lambda tol: diffrax.diffeqsolve(
        LieODETerm(first_integral_vf), RKMK45(), 0.0, T_END, 0.05, _y0(), args=jnp.asarray(X),
        stepsize_controller=diffrax.PIDController(rtol=tol, atol=tol), max_steps=4096))
    loose, tight = f(1e-6), f(1e-11)
    e_loose = _error(loose.ys, reference)
    e_tight = _error(tight.ys, reference)
    n_tight = int(tight.stats["num_steps"])
    print("adaptive errors", e_loose, e_tight, "steps", int(loose.stats["num_steps"]), n_tight)
    assert e_tight < 1e-9 < e_loose * 1e3
    assert e_tight < e_loose / 100
    assert n_tight < 400
    assert tight.result == diffrax.RESULTS.successful


def test_dense_output_between_steps(reference):
    """SaveAt(ts) off the step grid (dense output on the group) keeps 4th-order accuracy."""
    ts = jnp.array([0.0, 0.3333, 1.2345, T_END])
    sol = diffrax.diffeqsolve(LieODETerm(first_integral_vf), RKMK4(), 0.0, T_END, 0.01, _y0(),
                              args=jnp.asarray(X), saveat=diffrax.SaveAt(ts=ts))
    G_ref, V_ref, _ = zip(*[_scipy_reference(float(t)) if t > 0 else
                            (np.asarray(SE3.exp(jnp.asarray(XI0)).as_matrix()), V0, DV0)
                            for t in ts])
    for i in range(len(ts)):
        dG = (sol.ys[0][i] @ SE3.from_matrix(jnp.asarray(G_ref[i])).inverse()).log()
        assert np.abs(dG).max() < 1e-8
        assert np.abs(sol.ys[1][i] - V_ref[i]).max() < 1e-8


def test_float32_path():
    y32 = _y0(jnp.float32)
    ddV = (y32[0].adjoint() @ jnp.asarray(X, jnp.float32))
    ts = jnp.linspace(0, T_END, 5, dtype=jnp.float32)
    r32 = integrate_stationary_acceleration(*y32, ddV, ts, dt=0.01)
    r64 = integrate_stationary_acceleration(*_y0(), y32[0].adjoint().astype(jnp.float64) @ X,
                                            ts.astype(jnp.float64), dt=0.01)
    assert r32.G.translation.dtype == jnp.float32 and r32.V.dtype == jnp.float32
    assert bool(r32.converged)
    q = np.asarray(r32.G.rotation.wxyz, np.float64)
    assert np.abs(np.linalg.norm(q, axis=-1) - 1).max() < 1e-6
    assert np.abs(np.asarray(r32.G.translation) - np.asarray(r64.G.translation)).max() < 1e-4
    assert np.abs(np.asarray(r32.V) - np.asarray(r64.V)).max() < 1e-4


def test_failure_is_reported_and_raises_on_request():
    G0, a, b = _y0()
    c = G0.adjoint() @ jnp.asarray(X)
    ts = jnp.linspace(0, 1, 3)
    res = integrate_stationary_acceleration(G0, a, b, c, ts, dt=1e-3, max_steps=16)
    assert not bool(res.converged)
    assert res.result == diffrax.RESULTS.max_steps_reached
    with pytest.raises(Exception, match="max_steps"):
        integrate_stationary_acceleration(G0, a, b, c, ts, dt=1e-3, max_steps=16, throw=True)


def test_bad_input_is_named():
    G0, a, b = _y0()
    with pytest.raises(ValueError, match="dV0"):
        integrate_stationary_acceleration(G0, a, b[:3], a, jnp.linspace(0, 1, 3))
    with pytest.raises(TypeError, match="G0"):
        integrate_stationary_acceleration(jnp.eye(4), a, b, a, jnp.linspace(0, 1, 3))
    with pytest.raises(ValueError, match="form"):
        integrate_stationary_acceleration(G0, a, b, a, jnp.linspace(0, 1, 3), form="cubic")
    with pytest.raises(ValueError, match="n_steps"):
        fixed_step_solve(RKMK4(), LieODETerm(first_integral_vf), (G0, a, b), 0.0, 1.0, 0)


def test_vmap_over_initial_conditions_and_so3():
    """vmap over a batch equals the loop; SO3 states work the same way (quaternion leaves)."""
    key = jax.random.PRNGKey(3)
    R0 = SO3.sample_uniform(key, (3,))
    W = jax.random.normal(jax.random.PRNGKey(4), (3, 3, 3))
    ts = jnp.linspace(0.0, 1.0, 4)
    f = jax.jit(jax.vmap(lambda g, v, dv, ddv: integrate_stationary_acceleration(
        g, v, dv, ddv, ts, dt=0.01)))
    batch = f(R0, W[:, 0], W[:, 1], W[:, 2])
    assert batch.G.wxyz.shape == (3, 4, 4)
    for i in range(3):
        one = integrate_stationary_acceleration(R0[i], W[i, 0], W[i, 1], W[i, 2], ts, dt=0.01)
        np.testing.assert_allclose(batch.G.wxyz[i], one.G.wxyz, atol=1e-14)
        np.testing.assert_allclose(batch.V[i], one.V, atol=1e-14)
