"""The batched fast path against the per-sample reference dynamics, Pinocchio and autodiff.

Errors are relative to the largest reference entry over the batch: max|ours − ref| / max|ref|.
"""

import functools
import json
import os

import jax
import jax.numpy as jnp
import numpy as np
import pinocchio as pin
import pytest

from lietorch_cartan.dynamics import batched, derivatives, forward_dynamics, mass_matrix, rnea
from lietorch_cartan.dynamics._fast import native
from lietorch_cartan.dynamics._fast.trig import sincos
from lietorch_cartan.models import pinocchio_indices, random_tree

NATIVE = pytest.mark.skipif(not native.available(), reason="no C++ compiler")
BACKENDS = [pytest.param("native", marks=NATIVE), "xla"]


def robot_backends(names, xla_names):
    """(name, backend) cases: every robot on the native backend, ``xla_names`` on xla."""
    return ([pytest.param(n, "native", marks=NATIVE) for n in names]
            + [(n, "xla") for n in xla_names])


TOL = 1e-12


def rel(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def states(n, batch, seed=0, dtype=np.float64):
    """Batch-minor (n, batch) q, qd, qdd."""
    rng = np.random.default_rng(seed)
    return tuple(x.astype(dtype) for x in (rng.uniform(-np.pi, np.pi, (n, batch)),
                                           rng.normal(size=(n, batch)), rng.normal(size=(n, batch))))


_REFERENCE = {}


def reference(fn, model, *xs):
    """The per-sample reference, vmapped over batch-minor inputs, batch-minor output (one
    compilation per (function, model), shared by the backends' tests)."""
    key = (fn, id(model))
    if key not in _REFERENCE:
        _REFERENCE[key] = (model, jax.jit(jax.vmap(lambda *a: fn(model, *a), in_axes=-1, out_axes=-1)))
    return np.asarray(_REFERENCE[key][1](*xs))


# Talos not on xla: XLA:CPU compiles its fenced 32-body recursions for minutes.
@pytest.mark.parametrize("name, backend", robot_backends(["panda", "ur5", "talos"], ["panda", "ur5"]))
def test_matches_reference_dynamics(robot_zoo, name, backend):
    model = robot_zoo(name).model
    q, qd, qdd = states(model.nv, 24)
    tau = batched.rnea(model, q, qd, qdd, backend=backend)
    assert rel(tau, reference(rnea, model, q, qd, qdd)) < TOL
    M = batched.mass_matrix(model, q, backend=backend)
    assert rel(M, reference(mass_matrix, model, q)) < TOL
    acc = batched.forward_dynamics(model, q, qd, tau, backend=backend)
    assert rel(acc, reference(forward_dynamics, model, q, qd, tau)) < TOL
    assert rel(acc, qdd) < 1e-10  # ABA ∘ RNEA = id (conditioning of M enters here)


_random_tree = functools.cache(lambda seed: random_tree(seed, 6))


def rnea_g(model, q, qd, qdd):
    return rnea(model, q, qd, qdd, gravity=(0.3, -1.2, -9.0))


@pytest.mark.parametrize("backend", BACKENDS)
def test_random_trees_general_axes_and_gravity(backend):
    """Random topologies with prismatic joints and axes along no basis vector (the rotated
    computation frames), a gravity that is not along z, a state of batch shape (3, 5)."""
    g = (0.3, -1.2, -9.0)
    for seed in range(2 if backend == "native" else 1):
        model = _random_tree(seed)
        q, qd, qdd = (x.reshape(6, 3, 5) for x in states(6, 15, seed))
        tau = batched.rnea(model, q, qd, qdd, gravity=g, backend=backend)
        ref = reference(rnea_g, model, *(x.reshape(6, 15) for x in (q, qd, qdd)))
        assert tau.shape == (6, 3, 5)
        assert rel(tau.reshape(6, 15), ref) < TOL
        acc = batched.forward_dynamics(model, q, qd, tau, gravity=g, backend=backend)
        assert rel(acc, qdd) < 1e-10


def pin_batch(fn, pm, idx_v, *xs):
    """Pinocchio per sample (our joint order mapped by name), stacked batch-minor."""
    data = pm.createData()
    outs = []
    for k in range(xs[0].shape[1]):
        args = []
        for x in xs:
            full = np.zeros(pm.nv)
            full[idx_v] = x[:, k]
            args.append(full)
        res = fn(pm, data, *args)
        outs.append([np.array(r)[np.ix_(idx_v, idx_v)] for r in res])
    return [np.stack(c, axis=-1) for c in zip(*outs)]


def upper_to_full(A):
    """(n, n, batch) symmetric matrices of which Pinocchio fills the upper triangle."""
    A = np.moveaxis(A, -1, 0)
    return np.moveaxis(np.triu(A) + np.swapaxes(np.triu(A, 1), 1, 2), 0, -1)


# The Panda not on xla: XLA:CPU compiles its derivative programs slowly; the UR5 covers xla.
@pytest.mark.parametrize("name, backend", robot_backends(["panda", "ur5"], ["ur5"]))
def test_derivatives_match_pinocchio(robot_zoo, name, backend):
    case = robot_zoo(name)
    model, pm = case.model, case.pin_model
    _, nq_j, idx_v = pinocchio_indices(model, pm)
    assert np.all(nq_j == 1)
    q, qd, qdd = states(model.nv, 16, seed=1)
    dq, dv, M = derivatives.rnea_derivatives(model, q, qd, qdd, backend=backend)
    rq, rv, rM = pin_batch(pin.computeRNEADerivatives, pm, idx_v, q, qd, qdd)
    assert rel(dq, rq) < TOL and rel(dv, rv) < TOL and rel(M, upper_to_full(rM)) < TOL
    if backend == "xla":
        return  # the forward-dynamics kernel shares every building block tested above and below
    tau = batched.rnea(model, q, qd, qdd, backend=backend)
    aq, av, Minv = derivatives.forward_dynamics_derivatives(model, q, qd, tau, backend=backend)
    rq, rv, rMi = pin_batch(pin.computeABADerivatives, pm, idx_v, q, qd, tau)
    assert rel(aq, rq) < 1e-10 and rel(av, rv) < 1e-10 and rel(Minv, upper_to_full(rMi)) < 1e-10


def test_custom_jvp_forward_and_reverse_against_jacfwd_of_reference(robot_zoo):
    """The JVP rules (the derivative kernels, contracted by einsum): forward and reverse mode
    (the wiring is backend-independent; the kernels of each backend are tested above)."""
    backend = "native" if native.available() else "xla"
    model = robot_zoo("ur5").model
    q, qd, qdd = (x[:, 0] for x in states(model.nv, 1, seed=2))
    n = model.nv

    def fast(q, qd, qdd):  # one sample through the batched path (batch shape ())
        return batched.rnea(model, q, qd, qdd, backend=backend)

    ref = jax.jacfwd(lambda *a: rnea(model, *a), argnums=(0, 1, 2))(q, qd, qdd)
    fwd = jax.jacfwd(fast, argnums=(0, 1, 2))(q, qd, qdd)
    rev = jax.jacrev(fast, argnums=(0, 1, 2))(q, qd, qdd)
    for r, f, b in zip(ref, fwd, rev):
        assert f.shape == (n, n)
        assert rel(f, r) < TOL and rel(b, r) < TOL
    tau = fast(q, qd, qdd)
    ref = jax.jacfwd(lambda *a: forward_dynamics(model, *a), argnums=(0, 1, 2))(q, qd, tau)
    fd = jax.jacrev(lambda *a: batched.forward_dynamics(model, *a, backend=backend),
                    argnums=(0, 1, 2))(q, qd, tau)
    for r, b in zip(ref, fd):
        assert rel(b, r) < 1e-10


def test_xla_mass_matrix_autodiff_under_jit_and_vmap(robot_zoo):
    """The xla backend's mass matrix is differentiated by JAX itself: jit(vmap(jacfwd)) equals
    jacfwd of the reference (regression: the XLA:CPU fences once broke jacfwd under jit)."""
    model = robot_zoo("ur5").model
    q = states(model.nv, 3, seed=4)[0].T
    fast = jax.jit(jax.vmap(jax.jacfwd(
        lambda x: batched.mass_matrix(model, x[:, None], backend="xla")[:, :, 0])))(q)
    ref = jax.vmap(jax.jacfwd(lambda x: mass_matrix(model, x)))(q)
    assert fast.shape == (3, model.nv, model.nv, model.nv)
    assert rel(fast, ref) < TOL


def test_vmap_joins_the_batch(robot_zoo):
    model = robot_zoo("ur5").model
    q, qd, qdd = states(model.nv, 12, seed=3)
    direct = batched.rnea(model, q, qd, qdd)
    per_sample = jax.vmap(lambda a, b, c: batched.rnea(model, a, b, c), in_axes=(1, 1, None),
                          out_axes=1)(q, qd, qdd[:, 0])
    qdd0 = np.repeat(qdd[:, :1], 12, axis=1)
    assert rel(per_sample, batched.rnea(model, q, qd, qdd0)) < 1e-15
    nested = jax.jit(jax.vmap(jax.vmap(lambda a, b, c: batched.rnea(model, a, b, c))))(
        *(x.T.reshape(3, 4, model.nv) for x in (q, qd, qdd)))
    assert rel(nested.reshape(12, model.nv).T, direct) < 1e-15


@pytest.mark.parametrize("backend", BACKENDS)
def test_float32(robot_zoo, backend):
    """float32 kernels compute in float32; error against float64 reported, bounded."""
    model = robot_zoo("panda").model
    q, qd, qdd = states(model.nv, 40, seed=4)
    t64 = batched.rnea(model, q, qd, qdd, backend=backend)
    t32 = batched.rnea(model, *(x.astype(np.float32) for x in (q, qd, qdd)), backend=backend)
    assert t32.dtype == jnp.float32
    assert rel(t32, t64) < 2e-5
    if backend == "xla":
        return
    a32 = batched.forward_dynamics(model, *(x.astype(np.float32) for x in (q, qd, np.asarray(t64))),
                                   backend=backend)
    assert rel(a32, qdd) < 5e-3  # M's condition number (about 1e3 for the Panda) amplifies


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
    q = np.zeros((model.nv, 4))
    with pytest.raises(ValueError, match="qd must have shape"):
        batched.rnea(model, q, np.zeros((model.nv + 1, 4)), q)
    with pytest.raises(ValueError, match="qdd has batch shape"):
        batched.rnea(model, q, q, np.zeros((model.nv, 5)))
    with pytest.raises(ValueError, match="unknown backend"):
        batched.rnea(model, q, q, q, backend="cuda")
    with pytest.raises(TypeError, match="concrete"):
        jax.grad(lambda m: batched.rnea(m, q, q, q).sum(), allow_int=True)(model)


def test_pallas_kernel_in_interpreter(robot_zoo):
    """The GPU kernel's indexing (flat rows, padded blocks), run by Pallas' interpreter."""
    model = robot_zoo("ur5").model
    q, qd, qdd = states(model.nv, 150, seed=5)  # 150: two blocks of 128, the last one padded
    ref = reference(rnea, model, q, qd, qdd)
    assert rel(batched.rnea(model, q, qd, qdd, backend="pallas"), ref) < TOL


def load_experiment(name: str):
    """The module of the script ``experiments/<name>.py``."""
    import importlib.util
    import pathlib

    path = pathlib.Path(__file__).parents[1] / "experiments" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_benchmark_harness_smoke(tmp_path):
    """experiments/bench_dynamics.py end to end on a tiny configuration."""
    bench = load_experiment("bench_dynamics")
    cfg = {"robots": ["ur5"], "batch_sizes": [3], "dtypes": ["float64"],
           "functions": ["rnea", "rnea_derivatives"], "backends": ["native"],
           "peers": ["pinocchio", "mujoco", "autodiff"], "rounds": 1, "min_seconds": 0.001,
           "dispatch_floor": True}
    res = bench.run(cfg)
    impls = {(r["function"], r["impl"]) for r in res["rows"]}
    assert {("rnea", "ours-native"), ("rnea", f"pinocchio-{os.cpu_count()}t"), ("rnea", "mujoco"),
            ("rnea_derivatives", "pinocchio"), ("rnea_derivatives", "jax-jacfwd"),
            ("rnea", bench.FLOOR)} <= impls
    md = bench.markdown(res)
    assert "ours/mujoco" in md and "ur5 | rnea | float64 | 3" in md
    assert "ours/jax-jacfwd" in md and f"ours/{bench.FLOOR}" not in md  # the floor is no peer
    assert any("analytical kernels / AD" in t["target"] for t in bench.targets(res))
    assert bench.union_length([(0, 2), (1, 3), (5, 6), (5.5, 5.7)]) == 4.0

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
    assert prof.main(["--robot", "ur5", "--function", "rnea", "--backend", "xla", "--batch", "8",
                      "--dtype", "float64", "--depth", "1", "--calls", "2", "--out", str(tmp_path)]) == 0
    report = json.loads((tmp_path / "profile.json").read_text())
    assert report["ours"]["wall_us_per_call"] > 0 and report["buffers_MB"]["output"] > 0
    assert report["host"] and all(r["us_per_call"] >= 0 for r in report["host"])
    # events of a thread pool's threads are one group, per call
    events = [("/host:CPU", "pool/1", "k", 0, 3000.0, {}), ("/host:CPU", "pool/-2", "k", 5, 1000.0, {})]
    assert prof.by_name(events, calls=2, top=5) == [
        {"line": "pool", "name": "k", "per_call": 1.0, "us_per_call": 2.0, "stats": {}}]
