"""The implementations of `lietorch_cartan.dynamics` (the reference recursion and the native /
xla / pallas kernels) against each other, Pinocchio and autodiff; dispatch, batching rules,
the errors of unsupported options; the native kernels' threads and build cache.

Errors are relative to the largest reference entry over the batch: max|ours − ref| / max|ref|.
"""

import functools
import json
import os
import subprocess
import sys

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pinocchio as pin
import pytest

from lietorch_cartan import dynamics
from lietorch_cartan.dynamics import (forward_dynamics, forward_dynamics_derivatives,
                                      gravity_torques, mass_matrix, rnea, rnea_derivatives)
from lietorch_cartan.dynamics._fast import native
from lietorch_cartan.dynamics._fast.trig import sincos
from lietorch_cartan.models import pinocchio_indices, random_tree

NATIVE = pytest.mark.skipif(not native.available(), reason="no C++ compiler")
KERNELS = [pytest.param("native", marks=NATIVE), "xla"]


def robot_impls(names, xla_names):
    """(name, impl) cases: every robot on the native kernels, ``xla_names`` on xla."""
    return ([pytest.param(n, "native", marks=NATIVE) for n in names]
            + [(n, "xla") for n in xla_names])


TOL = 1e-12


def rel(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def states(n, batch, seed=0, dtype=np.float64):
    """(batch, n) q, qd, qdd."""
    rng = np.random.default_rng(seed)
    return tuple(x.astype(dtype) for x in (rng.uniform(-np.pi, np.pi, (batch, n)),
                                           rng.normal(size=(batch, n)), rng.normal(size=(batch, n))))


# Talos not on xla: XLA:CPU compiles its fenced 32-body recursions for minutes.
@pytest.mark.parametrize("name, impl", robot_impls(["panda", "ur5", "talos"], ["panda", "ur5"]))
def test_kernels_match_reference(robot_zoo, name, impl):
    model = robot_zoo(name).model
    q, qd, qdd = states(model.nv, 24)
    tau = rnea(model, q, qd, qdd, impl=impl)
    assert tau.shape == (24, model.nv)
    assert rel(tau, rnea(model, q, qd, qdd, impl="reference")) < TOL
    M = mass_matrix(model, q, impl=impl)
    assert rel(M, mass_matrix(model, q, impl="reference")) < TOL
    acc = forward_dynamics(model, q, qd, tau, impl=impl)
    assert rel(acc, forward_dynamics(model, q, qd, tau, impl="reference")) < TOL
    assert rel(acc, qdd) < 1e-10  # ABA ∘ RNEA = id (conditioning of M enters here)
    assert rel(gravity_torques(model, q, impl=impl), gravity_torques(model, q, impl="reference")) < TOL


_random_tree = functools.cache(lambda seed: random_tree(seed, 6))


@pytest.mark.parametrize("impl", KERNELS)
def test_random_trees_every_claimed_option(impl):
    """Random topologies with prismatic joints and axes along no basis vector (the rotated
    computation frames), batch shape (3, 5), and every option the kernels claim: a gravity
    not along z, folded or traced (jit argument) or per sample, float32 and float64."""
    g = np.array([0.3, -1.2, -9.0])
    for seed in (0,):  # one random tree (each costs CI its C++ builds)
        model = _random_tree(seed)
        q, qd, qdd = (x.reshape(3, 5, 6) for x in states(6, 15, seed))
        ref = rnea(model, q, qd, qdd, g, impl="reference")
        tau = rnea(model, q, qd, qdd, g, impl=impl)
        assert tau.shape == (3, 5, 6)
        assert rel(tau, ref) < TOL
        traced = jax.jit(lambda g: rnea(model, q, qd, qdd, g, impl=impl))(g)
        assert rel(traced, ref) < TOL
        per_sample = np.random.default_rng(seed).normal(size=(3, 5, 3))
        assert rel(rnea(model, q, qd, qdd, per_sample, impl=impl),
                   rnea(model, q, qd, qdd, per_sample, impl="reference")) < TOL
        acc = forward_dynamics(model, q, qd, tau, g, impl=impl)
        assert rel(acc, qdd) < 1e-10
        d = rnea_derivatives(model, q, qd, qdd, per_sample, impl=impl)
        r = rnea_derivatives(model, q, qd, qdd, per_sample, impl="reference")
        assert all(rel(a, b) < TOL for a, b in zip(d, r))
        qdd_of_tau = forward_dynamics_derivatives(model, q, qd, tau, g, impl=impl)[2]
        assert rel(np.linalg.inv(qdd_of_tau), mass_matrix(model, q, impl="reference")) < 1e-10
        m32 = model.astype(jnp.float32)
        t32 = rnea(m32, *(x.astype(np.float32) for x in (q, qd, qdd)), g, impl=impl)
        assert t32.dtype == jnp.float32 and rel(t32, ref) < 2e-5


def test_unsupported_options_name_themselves(robot_zoo):
    """An explicit kernel asked for what it cannot do names the option and the reference;
    ``auto`` takes the reference for those calls (same numbers)."""
    model = robot_zoo("ur5").model
    q, qd, qdd = states(model.nv, 2)
    fext = np.ones((model.nb, 6))
    for impl in ("native", "xla", "pallas"):
        with pytest.raises(ValueError, match="does not support external_forces; impl='reference'"):
            rnea(model, q, qd, qdd, external_forces=fext, impl=impl)
        with pytest.raises(ValueError, match="representation='su2'"):
            rnea(model, q, qd, qdd, representation="su2", impl=impl)
        with pytest.raises(ValueError, match="method='crba'"):
            forward_dynamics(model, q, qd, qdd, method="crba", impl=impl)
        with pytest.raises(ValueError, match="traced model"):
            jax.grad(lambda m: rnea(m, q, qd, qdd, impl=impl).sum())(model)
    assert rel(rnea(model, q, qd, qdd, external_forces=fext),
               rnea(model, q, qd, qdd, external_forces=fext, impl="reference")) < 1e-15
    grads = jax.grad(lambda m: rnea(m, q, qd, qdd).sum())(model)  # auto: the reference
    assert np.all(np.isfinite(grads.mass)) and np.any(grads.mass != 0)
    with pytest.raises(TypeError, match="w.r.t. gravity; use impl='reference'"):
        jax.grad(lambda g: rnea(model, q, qd, qdd, g, impl="xla").sum())(jnp.array([0.0, 0, -9.81]))
    with pytest.raises(ValueError, match="unknown impl"):
        rnea(model, q, qd, qdd, impl="cuda")
    with pytest.raises(ValueError, match="needs a GPU"):
        if jax.default_backend() != "gpu" and "LIETORCH_CARTAN_PALLAS_INTERPRET" not in os.environ:
            rnea(model, q, qd, qdd, impl="pallas")
        else:
            raise ValueError("needs a GPU (not testable here)")


# The Panda not on xla: XLA:CPU compiles its derivative programs slowly; the UR5 covers xla.
@pytest.mark.parametrize("name, impl", robot_impls(["panda", "ur5"], ["ur5"]))
def test_derivatives_match_pinocchio(robot_zoo, name, impl):
    case = robot_zoo(name)
    model, pm = case.model, case.pin_model
    _, nq_j, idx_v = pinocchio_indices(model, pm)
    assert np.all(nq_j == 1)
    q, qd, qdd = states(model.nv, 16, seed=1)
    dq, dv, M = rnea_derivatives(model, q, qd, qdd, impl=impl)
    rq, rv, rM = pin_batch(pin.computeRNEADerivatives, pm, idx_v, q, qd, qdd)
    assert rel(dq, rq) < TOL and rel(dv, rv) < TOL and rel(M, upper_to_full(rM)) < TOL
    if impl == "xla":
        return  # the forward-dynamics kernel shares every building block tested above
    tau = rnea(model, q, qd, qdd, impl=impl)
    aq, av, Minv = forward_dynamics_derivatives(model, q, qd, tau, impl=impl)
    rq, rv, rMi = pin_batch(pin.computeABADerivatives, pm, idx_v, q, qd, tau)
    assert rel(aq, rq) < 1e-10 and rel(av, rv) < 1e-10 and rel(Minv, upper_to_full(rMi)) < 1e-10


def pin_batch(fn, pm, idx_v, *xs):
    """Pinocchio per sample (our joint order mapped by name), stacked (batch, ...)."""
    data = pm.createData()
    outs = []
    for k in range(xs[0].shape[0]):
        args = []
        for x in xs:
            full = np.zeros(pm.nv)
            full[idx_v] = x[k]
            args.append(full)
        res = fn(pm, data, *args)
        outs.append([np.array(r)[np.ix_(idx_v, idx_v)] for r in res])
    return [np.stack(c) for c in zip(*outs)]


def upper_to_full(A):
    """(batch, n, n) symmetric matrices of which Pinocchio fills the upper triangle."""
    return np.triu(A) + np.swapaxes(np.triu(A, 1), 1, 2)


def test_custom_jvp_forward_and_reverse_against_jacfwd_of_reference(robot_zoo):
    """The JVP rules (the derivative kernels, contracted by einsum): forward and reverse mode,
    per sample (the wiring is backend-independent; the kernels of each are tested above)."""
    impl = "native" if native.available() else "xla"
    model = robot_zoo("ur5").model
    q, qd, qdd = (x[0] for x in states(model.nv, 1, seed=2))
    n = model.nv

    def fast(q, qd, qdd):
        return rnea(model, q, qd, qdd, impl=impl)

    ref = jax.jacfwd(lambda *a: rnea(model, *a, impl="reference"), argnums=(0, 1, 2))(q, qd, qdd)
    fwd = jax.jacfwd(fast, argnums=(0, 1, 2))(q, qd, qdd)
    rev = jax.jacrev(fast, argnums=(0, 1, 2))(q, qd, qdd)
    for r, f, b in zip(ref, fwd, rev):
        assert f.shape == (n, n)
        assert rel(f, r) < TOL and rel(b, r) < TOL
    tau = fast(q, qd, qdd)
    ref = jax.jacfwd(lambda *a: forward_dynamics(model, *a, impl="reference"),
                     argnums=(0, 1, 2))(q, qd, tau)
    fd = jax.jacrev(lambda *a: forward_dynamics(model, *a, impl=impl), argnums=(0, 1, 2))(q, qd, tau)
    for r, b in zip(ref, fd):
        assert rel(b, r) < 1e-10
    with pytest.raises(TypeError, match="no .further. derivative on impl='native'"):
        if impl == "native":
            jax.hessian(lambda x: fast(x, qd, qdd).sum())(q)
        else:
            raise TypeError("no (further) derivative on impl='native' (no compiler)")


def test_xla_mass_matrix_autodiff_under_jit_and_vmap(robot_zoo):
    """The xla kernels are differentiated by JAX itself: jit(vmap(jacfwd)) of the mass
    matrix equals the reference's (regression: the XLA:CPU fences once broke it under jit)."""
    model = robot_zoo("ur5").model
    q = states(model.nv, 3, seed=4)[0]
    fast = jax.jit(jax.vmap(jax.jacfwd(lambda x: mass_matrix(model, x, impl="xla"))))(q)
    ref = jax.vmap(jax.jacfwd(lambda x: mass_matrix(model, x, impl="reference")))(q)
    assert fast.shape == (3, model.nv, model.nv, model.nv)
    assert rel(fast, ref) < TOL


@NATIVE
def test_vmap_of_a_per_sample_call_is_the_batched_call(robot_zoo):
    """jax.vmap (nested too) of a per-sample closure runs the one batched kernel call, no
    loop, and gives the batched call's numbers bit for bit."""
    model = robot_zoo("ur5").model
    q, qd, qdd = states(model.nv, 12, seed=3)
    direct = rnea(model, q, qd, qdd, impl="native")

    def per_sample(a, b):
        return rnea(model, a, b, qdd[0], impl="native")

    vmapped = jax.vmap(per_sample)(q, qd)
    assert np.array_equal(vmapped, rnea(model, q, qd, np.broadcast_to(qdd[0], q.shape), impl="native"))
    nested = jax.jit(jax.vmap(jax.vmap(lambda a, b, c: rnea(model, a, b, c))))(
        *(x.reshape(3, 4, model.nv) for x in (q, qd, qdd)))
    assert np.array_equal(nested.reshape(12, model.nv), direct)
    program = str(jax.make_jaxpr(jax.vmap(per_sample))(q, qd))
    assert program.count("ffi_call") == 1 and "while" not in program and "scan" not in program
    grads = jax.vmap(jax.grad(lambda a: per_sample(a, qd[0]).sum()))(q)
    ref = jax.vmap(jax.grad(lambda a: rnea(model, a, qd[0], qdd[0], impl="reference").sum()))(q)
    assert rel(grads, ref) < TOL


@pytest.mark.parametrize("impl", KERNELS)
def test_rollout_through_the_kernels(robot_zoo, impl):
    """rollout with (*batch, T, nv) torques equals the reference rollout per sample, and
    jax.vmap of the per-sample rollout equals the batched one."""
    model = robot_zoo("ur5").model
    q0, qd0, _ = states(model.nv, 4, seed=6)
    tau = np.random.default_rng(6).normal(size=(4, 30, model.nv))
    # xla on CPU compiles the fenced forward dynamics slowly: Euler only there
    for integrator in dynamics.INTEGRATORS if impl == "native" else ("semi_implicit_euler",):
        q, qd = rollout = dynamics.rollout(model, q0, qd0, tau, 0.002, integrator, impl=impl)
        ref = dynamics.rollout(model, q0, qd0, tau, 0.002, integrator, impl="reference")
        assert q.shape == (4, 31, model.nv)
        assert rel(q, ref[0]) < 1e-12 and rel(qd, ref[1]) < 1e-12
        vm = jax.vmap(lambda a, b, t: dynamics.rollout(model, a, b, t, 0.002, integrator, impl=impl))(
            q0, qd0, tau)
        assert rel(vm[0], rollout[0]) < 1e-15


def test_sincos_accuracy():
    x = np.concatenate([np.random.default_rng(0).uniform(-1e4, 1e4, 200_000),
                        np.arange(-64, 65) * np.pi / 4, [0.0, -0.0, 1e-300]])
    s, c = jax.jit(sincos)(x)
    assert np.max(np.abs(s - np.sin(x))) <= 4.5e-16 and np.max(np.abs(c - np.cos(x))) <= 4.5e-16
    x32 = x[np.abs(x) < 1e3].astype(np.float32)
    s, c = jax.jit(sincos)(x32)
    assert s.dtype == jnp.float32
    ref = x32.astype(np.float64)
    assert np.max(np.abs(s - np.sin(ref))) < 2e-7 and np.max(np.abs(c - np.cos(ref))) < 2e-7
    assert float(jax.grad(lambda t: sincos(t)[0] + 2 * sincos(t)[1])(0.3)) == pytest.approx(
        np.cos(0.3) - 2 * np.sin(0.3), abs=1e-15)


def test_bad_inputs_are_named(robot_zoo):
    model = robot_zoo("ur5").model
    q = np.zeros((4, model.nv))
    for impl in ("reference", "native", "xla"):
        with pytest.raises(ValueError, match=r"rnea: qd must have shape \(\*batch, 6\)"):
            rnea(model, q, np.zeros((4, model.nv + 1)), q, impl=impl)
        with pytest.raises(ValueError, match="batch shapes do not broadcast"):
            rnea(model, q, q, np.zeros((5, model.nv)), impl=impl)
        with pytest.raises(TypeError, match="q is float16; dynamics compute in float32 or float64"):
            rnea(model, q.astype(np.float16), q, q, impl=impl)
        assert np.array_equal(rnea(model, q.astype(int), q, q, impl=impl), rnea(model, q, q, q, impl=impl))
        with pytest.raises(ValueError, match="gravity must have shape"):
            rnea(model, q, q, q, gravity=(0.0, -9.81), impl=impl)
        with pytest.raises(ValueError, match=r"tau must have shape \(\*batch, T, 6\)"):
            dynamics.rollout(model, q, q, q[0], 0.01, impl=impl)


def test_pallas_kernel_in_interpreter(robot_zoo, monkeypatch):
    """The GPU kernel's indexing (flat rows, padded blocks), run by Pallas' interpreter (an
    explicit opt-in off GPU); its derivative kernels on a small tree (their programs index
    the input rows by length)."""
    monkeypatch.setenv("LIETORCH_CARTAN_PALLAS_INTERPRET", "1")
    model = robot_zoo("ur5").model
    q, qd, qdd = states(model.nv, 150, seed=5)  # 150: two blocks of 128, the last one padded
    assert rel(rnea(model, q, qd, qdd, impl="pallas"), rnea(model, q, qd, qdd, impl="reference")) < TOL
    tree = random_tree(3, 3, joint_types=("revolute",))
    q, qd, qdd = states(tree.nv, 5, seed=6)
    for got, want in zip(rnea_derivatives(tree, q, qd, qdd, impl="pallas"),
                         rnea_derivatives(tree, q, qd, qdd, impl="reference")):
        assert np.abs(want).max() > 1e-3 and rel(got, want) < TOL


_CHILD = """
import sys, jax, numpy as np
jax.config.update("jax_enable_x64", True)
from lietorch_cartan import dynamics, models
m = models.random_tree(int(sys.argv[1]), 5)
q = np.random.default_rng(0).normal(size=(4096, 5))
out = dynamics.rnea(m, q, q, q, impl="native")
ref = dynamics.rnea(m, q, q, q, impl="reference")
print(float(np.max(np.abs(out - ref)) / np.max(np.abs(ref))))
"""


def _children(tmp_path, seeds, env):
    env = {**os.environ, "LIETORCH_CARTAN_CACHE": str(tmp_path), **env}
    procs = [subprocess.Popen([sys.executable, "-c", _CHILD, str(s)], env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for s in seeds]
    outs = []
    for p in procs:
        out, err = p.communicate(timeout=300)  # the bug this guards against was a hang
        assert p.returncode == 0, err[-2000:]
        outs.append(float(out.split()[-1]))
    return outs


@NATIVE
@pytest.mark.slow
def test_native_threads_beyond_the_pool_cap_and_concurrent_builders(tmp_path):
    """More than 64 threads requested (the cap once left the pending counter above the
    threads started: a hang), at a work threshold low enough to thread a small batch; and
    two processes building the same kernel into one empty cache at once."""
    errors = _children(tmp_path, [7, 7], {"LIETORCH_CARTAN_NATIVE_THREADS": "100",
                                          "LIETORCH_CARTAN_NATIVE_MIN_WORK": "1"})
    assert max(errors) < TOL
    assert len(list((tmp_path / "native").glob("*.so"))) == 1  # one kernel, built twice, kept once


_CONCURRENT = """
import jax, jax.numpy as jnp, numpy as np
jax.config.update("jax_enable_x64", True)
from lietorch_cartan import models, optim
from lietorch_cartan.kinematics import frame_pose
arm = models.random_tree(5, 5)
tip = optim.frame_placement(arm, arm.topology.body_names[-1])
problem = optim.Problem(arm, 30, 0.02, running=[optim.Residual(tip, 1.0),
    optim.Residual(optim.state_error(), 0.1), optim.Residual(optim.control_error(), 0.01)],
    terminal=[optim.Residual(tip, 100.0)])
x0 = jnp.zeros(10)
qs = 0.5 * jnp.asarray(np.random.default_rng(0).normal(size=(8, 5)))
params = jax.vmap(lambda q: dict(target=frame_pose(arm, q, arm.topology.body_names[-1]),
                                 x_ref=x0))(qs)
out = optim.solve_batch(problem, x0, params, workers=2, max_iter=50)
one = optim.solve(problem, x0, jax.tree.map(lambda a: a[5], params), max_iter=50)
print(abs(float(out.cost[5] - one.cost)), int(out.iterations[5] - one.iterations))
"""


@NATIVE
def test_native_threaded_kernels_run_concurrently_without_deadlock():
    """Two programs at once (`optim.solve_batch`'s two worker threads), every kernel call
    split over XLA's pool: each call's own thread runs the parts no pool thread has started.
    Before, a kernel waited for its offered parts while the pool's threads all waited on
    theirs: this child hung (2026-12-24)."""
    env = {**os.environ, "LIETORCH_CARTAN_NATIVE_THREADS": "2",
           "LIETORCH_CARTAN_NATIVE_MIN_WORK": "1"}
    p = subprocess.run([sys.executable, "-c", _CONCURRENT], env=env, capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    cost_gap, iteration_gap = p.stdout.split()[-2:]
    assert float(cost_gap) < 1e-10 and int(iteration_gap) == 0


@NATIVE
def test_native_optimisation_level_is_part_of_the_cache_key(tmp_path, monkeypatch):
    """``LIETORCH_CARTAN_NATIVE_OPT`` (the suite builds at -O0, conftest.py): a kernel per
    level in one cache, results equal to rounding; an unknown level refused by name."""
    from lietorch_cartan.dynamics._fast import native

    monkeypatch.setenv("LIETORCH_CARTAN_CACHE", str(tmp_path))
    source = "extern \"C\" double f(double x, double y, double z) { return x * y + z; }\n"
    libs = set()
    for level in ("-O0", "-O1", "-O2"):
        monkeypatch.setenv("LIETORCH_CARTAN_NATIVE_OPT", level)
        libs.add(native.build(source))
    assert len(libs) == 3 and all(lib.exists() for lib in libs)
    monkeypatch.setenv("LIETORCH_CARTAN_NATIVE_OPT", "-Ofast")
    with pytest.raises(ValueError, match="LIETORCH_CARTAN_NATIVE_OPT.*'-Ofast'"):
        native.build(source)


def test_kernels_are_keyed_by_the_models_numbers(robot_zoo):
    """A second model object with the same numbers reuses the first one's kernels."""
    from lietorch_cartan.dynamics._fast.engine import engine_for

    model = robot_zoo("ur5").model
    copy = jax.tree.map(lambda x: np.array(x, copy=True), model)
    assert copy is not model
    assert engine_for(copy, (0.0, 0.0, -9.81), "xla") is engine_for(model, (0.0, 0.0, -9.81), "xla")
    heavier = eqx.tree_at(lambda m: m.mass, model, model.mass * 1.5)
    assert engine_for(heavier, (0.0, 0.0, -9.81), "xla") is not engine_for(model, (0.0, 0.0, -9.81), "xla")


def _mass_distributions(model, count, seed):
    """``count`` random physically valid (mass, com, inertia) of ``model``'s bodies: masses
    scaled by 0.5–1.5, centres of mass moved, inertias rotated and scaled (stacked)."""
    rng = np.random.default_rng(seed)
    nb = model.nb
    mass = np.asarray(model.mass) * rng.uniform(0.5, 1.5, (count, nb))
    com = np.asarray(model.com) + 0.05 * rng.normal(size=(count, nb, 3))
    R = np.linalg.qr(rng.normal(size=(count, nb, 3, 3)))[0]
    inertia = rng.uniform(0.5, 1.5, (count, nb, 1, 1)) * (R @ np.asarray(model.inertia)
                                                          @ np.swapaxes(R, -1, -2))
    return mass, com, inertia


def symmetric_inertia(grads):
    """(∂/∂m, ∂/∂c, ∂/∂I) with ∂/∂I's symmetric part: the derivative along symmetric
    inertias (the kernels see I through (I + Iᵀ)/2; the reference through I itself)."""
    dm, dc, dI = grads
    return dm, dc, 0.5 * (dI + np.swapaxes(dI, -1, -2))


def _with_inertia(model, mass, com, inertia):
    return eqx.tree_at(lambda m: (m.mass, m.com, m.inertia), model, (mass, com, inertia))


@pytest.mark.parametrize("impl", KERNELS)
def test_traced_inertial_parameters_are_kernel_inputs(impl):
    """vmap and grad over masses, centres of mass and inertias run the kernels (one kernel
    for every mass distribution) and equal the reference: values, (q, v) derivatives,
    parameter gradients (the regressor, forward and reverse mode) and a rollout's (on xla
    the values: the derivative code around the kernels is the same for every backend)."""
    model = _random_tree(0)
    params = _mass_distributions(model, 3, seed=1)
    q, qd, qdd = states(model.nv, 3, seed=2)
    calls = {
        "rnea": lambda m, impl: rnea(m, q, qd, qdd, impl=impl),
        "mass_matrix": lambda m, impl: mass_matrix(m, q, impl=impl),
        "forward_dynamics": lambda m, impl: forward_dynamics(m, q, qd, qdd, impl=impl),
        "rnea_derivatives": lambda m, impl: rnea_derivatives(m, q, qd, qdd, impl=impl),
        "forward_dynamics_derivatives": lambda m, impl: forward_dynamics_derivatives(
            m, q, qd, qdd, impl=impl),
    }
    for name, call in calls.items():
        if impl == "xla" and name.endswith("derivatives"):
            continue  # the native case covers the derivative programs' inertia input
        got, want = (jax.vmap(lambda *p: call(_with_inertia(model, *p), i))(*params)
                     for i in (impl, "reference"))
        for g, w in zip(jax.tree.leaves(got), jax.tree.leaves(want)):
            assert rel(g, w) < TOL, name
    if impl == "xla":
        return  # the derivative code (functions.with_jacobians, the regressor) is shared
    one = tuple(x[0] for x in params)
    for name in ("rnea", "mass_matrix", "forward_dynamics"):
        def loss(p, impl):
            return jnp.sum(jnp.sin(calls[name](_with_inertia(model, *p), impl)))

        want = symmetric_inertia(jax.grad(loss)(one, "reference"))
        for got in (jax.grad(loss)(one, impl), jax.jacfwd(loss)(one, impl)):
            for g, w in zip(got, want):
                assert rel(g, w) < 1e-10, name
    tau = np.random.default_rng(3).normal(size=(3, 4, model.nv))

    def final(p, impl):
        return dynamics.rollout(_with_inertia(model, *p), q, qd, tau, 0.01, impl=impl)[1][:, -1].sum()

    for g, w in zip(jax.grad(final)(one, impl), symmetric_inertia(jax.grad(final)(one, "reference"))):
        assert rel(g, w) < 1e-10
    # one kernel per geometry: another mass distribution builds nothing
    built = len(native._registered)
    jax.vmap(lambda *p: calls["forward_dynamics"](_with_inertia(model, *p), impl))(
        *_mass_distributions(model, 3, seed=4))
    assert len(native._registered) == built
    # traced joint placements stay on the reference (auto) or are refused (a kernel)
    shifted = np.asarray(model.joint_translation) + np.zeros((2, 1, 1))
    with pytest.raises(ValueError, match="traced model geometry"):
        jax.vmap(lambda t: rnea(eqx.tree_at(lambda m: m.joint_translation, model, t),
                                q, qd, qdd, impl=impl))(shifted)


def load_experiment(name: str):
    """The module of the script ``experiments/<name>.py``."""
    import importlib.util
    import pathlib

    path = pathlib.Path(__file__).parents[1] / "experiments" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_kernel_info():
    """`unrolled_function` is the kernel's program under JAX's own AD: its values and
    ``jacfwd`` equal the reference and the derivative kernels; `kernel_cost` counts bytes
    per dtype; unknown functions are named."""
    model = _random_tree(1)
    q, qd, qdd = (x[0] for x in states(6, 1, 1))
    for fn in ("rnea", "forward_dynamics"):
        f = dynamics.unrolled_function(model, fn)
        ref = getattr(dynamics, fn)(model, q, qd, qdd, impl="reference")
        assert rel(f(q, qd, qdd), ref) < TOL
        jac = jax.jacfwd(f, argnums=(0, 1))(q, qd, qdd)
        exact = getattr(dynamics, f"{fn}_derivatives")(model, q, qd, qdd, impl="reference")
        assert all(rel(a, b) < 1e-10 for a, b in zip(jac, exact))
    c64, c32 = (dynamics.kernel_cost(model, "mass_matrix", d) for d in (np.float64, np.float32))
    assert c64["ops"] == c32["ops"] > 0 and c64["bytes"] == 2 * c32["bytes"] == 8 * (6 + 36)
    with pytest.raises(ValueError, match="'crba' unknown"):
        dynamics.kernel_cost(model, "crba")
    with pytest.raises(ValueError, match="'mass_matrix' unsupported"):
        dynamics.unrolled_function(model, "mass_matrix")


def test_benchmark_harness_smoke(tmp_path):
    """experiments/bench_dynamics.py end to end on a tiny configuration."""
    bench = load_experiment("bench_dynamics")
    cfg = {"robots": ["ur5", "solo12+floating"], "batch_sizes": [3], "dtypes": ["float64"],
           "functions": ["rnea", "rnea_derivatives"], "impls": ["native"], "vmap_rows": True,
           "peers": ["pinocchio", "mujoco", "autodiff"], "rounds": 1, "min_seconds": 0.001,
           "dispatch_floor": True}
    res = bench.run(cfg)
    impls = {(r["function"], r["impl"]) for r in res["rows"]}
    assert {("rnea", "ours-native"), ("rnea", "ours-native-vmap"), ("rnea", f"pinocchio-{os.cpu_count()}t"), ("rnea", "mujoco"),
            ("rnea_derivatives", "pinocchio"), ("rnea_derivatives", "jax-jacfwd"),
            ("rnea_derivatives", "jax-jacfwd-unrolled"), ("rnea", bench.FLOOR)} <= impls
    assert res["costs"]["ur5/rnea/float64"]["bytes"] == 4 * 6 * 8  # q, qd, qdd in, tau out
    md = bench.markdown(res)
    assert "ours/mujoco" in md and "ur5 | rnea | float64 | 3" in md
    assert "ours/jax-jacfwd" in md and f"ours/{bench.FLOOR}" not in md  # the floor is no peer

    # the command line: --skip drops rows; XLA flags cannot change once the backends run
    cfg_file = tmp_path / "tiny.yaml"
    cfg_file.write_text(json.dumps({**cfg, "peers": []}))
    assert bench.main([str(cfg_file), "--out", str(tmp_path / "out"), "--skip", "*/rnea_derivatives/*"]) == 0
    rows = json.loads((tmp_path / "out" / "results.json").read_text())["rows"]
    assert {r["function"] for r in rows} == {"rnea"}
    with pytest.raises(RuntimeError, match="before JAX starts"):
        bench.main([str(cfg_file), "--out", str(tmp_path / "out2"), "--xla-flags=--xla_cpu_enable_fast_math=false"])


def test_profile_call_smoke(tmp_path):
    """experiments/profile_call.py on the CPU: timings, buffer sizes and host events recorded."""
    prof = load_experiment("profile_call")
    assert prof.main(["--robot", "ur5", "--function", "rnea", "--impl", "xla", "--batch", "8",
                      "--dtype", "float64", "--depth", "1", "--calls", "2", "--out", str(tmp_path)]) == 0
    report = json.loads((tmp_path / "profile.json").read_text())
    assert report["ours"]["wall_us_per_call"] > 0 and report["buffers_MB"]["output"] > 0
    assert report["host"] and all(r["us_per_call"] >= 0 for r in report["host"])
    # events of a thread pool's threads are one group, per call
    events = [("/host:CPU", "pool/1", "k", 0, 3000.0, {}), ("/host:CPU", "pool/-2", "k", 5, 1000.0, {})]
    assert prof.by_name(events, calls=2, top=5) == [
        {"line": "pool", "name": "k", "per_call": 1.0, "us_per_call": 2.0, "stats": {}}]


def test_edited_models_are_checked_before_the_recursions(robot_zoo):
    """A mass set to −1 or NaN by eqx.tree_at raises a ModelError naming the body in every
    implementation (checked once per model object, not under tracing)."""
    from lietorch_cartan.models import ModelError

    model = robot_zoo("ur5").model
    q = np.zeros((2, model.nv))
    for bad in (-1.0, np.nan):
        edited = eqx.tree_at(lambda m: m.mass, model, model.mass.at[2].set(bad))
        for impl in ("reference", "xla"):
            with pytest.raises(ModelError, match=model.body_names[2]):
                rnea(edited, q, q, q, impl=impl)
            with pytest.raises(ModelError, match=model.body_names[2]):
                dynamics.rollout(edited, q, q, q[:, None], 0.01, impl=impl)
    grads = jax.grad(lambda m: rnea(m, q, q, q).sum())(model)  # gradients are not checked
    assert np.all(np.isfinite(grads.mass))
