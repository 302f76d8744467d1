"""Batched dynamics throughput: lietorch_cartan's fast path against Pinocchio, MuJoCo, MJX.

Usage:
    python experiments/bench_dynamics.py [configs/bench_dynamics.yaml] [--out DIR]
    python experiments/bench_dynamics.py configs/bench_dynamics_gpu.yaml      # on a GPU

For every (robot, dtype, batch, function) each implementation is timed side by side in
one process, in alternation (``rounds`` rounds; in each, every implementation loops its
call for ``min_seconds`` with ``block_until_ready``), so that load on a shared machine hits
all alike; the per-sample time is the minimum over rounds (the median is kept too). The
first call is timed apart (compile + one run). With ``pipeline_depth: k`` (GPU configs) the
calls are dispatched k at a time and waited for together, for every implementation alike:
the host's dispatch latency (tens of µs per call) then overlaps device work, so the time
measures the device's throughput rather than one round trip. Peers:

* Pinocchio: ``rneaInParallel``/``abaInParallel`` (``pinocchio_threads`` threads, default
  all cores; batch 1: ``rnea``/``aba``), ``crba``, ``computeRNEADerivatives`` and
  ``computeABADerivatives`` in a Python loop (float64 only);
* MuJoCo C: ``mj_inverse``, ``mj_forward`` (qacc), ``mj_fullM`` after ``mj_forward``, one
  call per sample from Python (float64 only);
* MJX on the JAX device: ``jit(vmap(mjx.inverse))``, the chain ``kinematics → com_pos →
  com_vel → rne(flg_acc=True)``, ``mjx.forward`` and ``jit(vmap(jacfwd(chain)))`` for the
  derivatives (batches up to ``mjx_max_batch``; a batch that does not fit is reported);
* ``autodiff``: JAX's forward-mode AD, ``jit(vmap(jacfwd(f)))``, of the per-sample reference
  ``rnea`` / ``forward_dynamics`` and of the unrolled program of our xla backend without its
  custom rule, for the derivative rows: what the analytical derivative kernels replace.

``dispatch_floor: true`` adds a row ``jax-dispatch-floor``: a jitted trivial elementwise map
of the same inputs, the per-call cost below which no JAX function of them can go (not a
peer). ``device_time: true`` (GPU) records, for every row, the time the card is busy per
call and the kernels and copies it runs per call, from a profiler trace, beside the wall time.
``--xla-flags`` (or ``xla_flags:``) sets XLA flags for the run; ``--skip`` adds skip patterns.
A robot named ``<name>+floating`` is loaded with ``floating_base=True`` (a free root joint:
Pinocchio's ``JointModelFreeFlyer``, MuJoCo's free joint; q on SE(3), random configurations
from ``configuration.random_configuration``).

Ours: the public functions of `lietorch_cartan.dynamics` (``rnea``, ``mass_matrix``,
``forward_dynamics``, ``rnea_derivatives``, ``forward_dynamics_derivatives``) with each
``impl`` of ``impls`` on (batch, n) inputs (row ``ours-<impl>``); with ``vmap_rows: true``
also ``jax.vmap`` of the per-sample call (row ``ours-<impl>-vmap``: what JAX teaches users
to write, which must cost what the batched call costs); with ``randomised_rows: true`` also
``ours-<impl>-randomised``: every sample its own masses and inertias (the kernels'
inertial-parameter input, domain randomisation). Peers get their own layout
(Pinocchio's ``*InParallel``: (n, batch)).
Writes ``results.json`` and ``results.md`` (µs per sample, samples/s, ratio of our best
time to each peer's) into ``out_dir``; goals and their verdicts belong to the issues and the
README, not to the benchmark. The machine
(CPU model, cores, load average before and after, JAX device) is recorded with them.
"""

from __future__ import annotations

import argparse
import fnmatch
import json
import os
import pathlib
import subprocess
import sys
import tempfile

import jax
import numpy as np
import yaml

jax.config.update("jax_enable_x64", True)  # float64 and float32 are both benchmarked

from lietorch_cartan import dynamics  # noqa: E402
from lietorch_cartan.benchmark import bind, device_profile, machine, measure  # noqa: E402
from lietorch_cartan.dynamics import kernel_cost, unrolled_function  # noqa: E402
from lietorch_cartan.models import configuration, load_example_robot  # noqa: E402

FLOOR = "jax-dispatch-floor"  # not a peer: the cost of any jitted call with these arguments
FUNCTIONS = ("rnea", "mass_matrix", "forward_dynamics", "rnea_derivatives",
             "forward_dynamics_derivatives")


# -- implementations ------------------------------------------------------------------------------
def ours_function(fn: str, model, impl: str):
    """Our ``fn`` of three (*batch, n) arrays: (q, qd, qdd), or (q, qd, τ) for forward
    dynamics (the public API of `lietorch_cartan.dynamics`)."""
    if fn == "mass_matrix":
        return lambda q, v, a: dynamics.mass_matrix(model, q, impl=impl)
    f = getattr(dynamics, fn)
    return lambda q, v, x: f(model, q, v, x, impl=impl)


def ours_randomised(fn: str, model, impl: str, args, seed: int = 0):
    """``jax.vmap`` over samples that each carry their own masses and inertias (scaled by
    U(0.8, 1.2) per body, jit arguments): domain randomisation, the kernels' inertial-
    parameter input (row ``ours-<impl>-randomised``)."""
    import equinox as eqx

    scale = np.random.default_rng(seed).uniform(0.8, 1.2, (args[0].shape[1], model.nb))

    def f(q, v, x, s):
        m = eqx.tree_at(lambda m: (m.mass, m.inertia), model,
                        (model.mass * s, model.inertia * s[:, None, None]))
        return ours_function(fn, m, impl)(q, v, x)

    return bind(jax.vmap(f), [np.ascontiguousarray(x.T) for x in args]
                + [scale.astype(args[0].dtype)])


def ours(fn: str, model, impl: str, args, vmapped: bool = False):
    """A bound call of ``fn`` on ``args`` (n, batch), given to it as (batch, n) (transposed
    outside the timing); ``vmapped``: jax.vmap of the per-sample call."""
    f = ours_function(fn, model, impl)
    return bind(jax.vmap(f) if vmapped else f, [np.ascontiguousarray(x.T) for x in args])


def load_robot(robot: str):
    """(model, URDF path, floating) of a config's robot name (``<name>+floating``: free root)."""
    from lietorch_cartan.models import example_robot_urdf

    name, floating = robot.removesuffix("+floating"), robot.endswith("+floating")
    return (load_example_robot(name, floating_base=floating), str(example_robot_urdf(name)),
            floating)


def sample_inputs(model, batch: int, seed: int = 0):
    """(q (nq, batch), qd, qdd, τ = rnea(q, qd, qdd) (nv, batch)), float64: 1-DoF coordinates
    uniform in [-π, π), quaternions Haar-uniform (``random_configuration``), qd and qdd
    standard normal."""
    rng = np.random.default_rng(seed)
    keys = jax.random.split(jax.random.PRNGKey(seed), batch)
    q = np.asarray(jax.vmap(lambda k: configuration.random_configuration(model, k))(keys)).T
    v, a = rng.normal(size=(2, model.nv, batch))
    return q, v, a, np.asarray(dynamics.rnea(model, q.T, v.T, a.T)).T


def arguments(fn: str, inputs):
    """The three arguments of ``fn`` among ``sample_inputs``."""
    q, v, a, tau = inputs
    return (q, v, tau) if fn.startswith("forward") else (q, v, a)


def floor_map(q, v, a):
    """A trivial elementwise map of the three arrays (q (nq, batch), v, a (nv, batch))."""
    return q * 1.0001, v - a


def dispatch_floor(args):
    """``floor_map`` jitted on the same inputs: the time any JAX function with these arguments
    costs per call (host dispatch + one trivial kernel)."""
    return bind(floor_map, args)


class AutoDiff:
    """The derivatives by JAX's forward-mode AD, batch-major ``jit(vmap(jacfwd(f)))``, of
    ``jax-jacfwd``: the per-sample reference functions; ``jax-jacfwd-unrolled``: the same
    unrolled scalar program our xla backend runs, without its custom JVP rule. What the
    analytical derivative kernels replace."""

    name = "jax-jacfwd"

    def __init__(self, model):
        def reference(fn):
            return lambda q, v, x: getattr(dynamics, fn)(model, q, v, x, impl="reference")

        self.fns = {f"{fn}_derivatives": {self.name: reference(fn),
                                          f"{self.name}-unrolled": unrolled_function(model, fn)}
                    for fn in ("rnea", "forward_dynamics")}

    def calls(self, fn, dtype, args):
        if fn not in self.fns:
            return None
        batch_major = [np.ascontiguousarray(x.T.astype(dtype)) for x in args]
        return {name: bind(jax.vmap(jax.jacfwd(f, argnums=(0, 1))), batch_major)
                for name, f in self.fns[fn].items()}


class Pinocchio:
    name = "pinocchio"

    def __init__(self, model, urdf: str, threads: int, floating: bool = False):
        import pinocchio as pin

        from lietorch_cartan.models import pinocchio_configuration, pinocchio_indices

        self.pin = pin
        self.pm = (pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer()) if floating
                   else pin.buildModelFromUrdf(urdf))
        self.data = self.pm.createData()
        _, _, self.iv = pinocchio_indices(model, self.pm)
        self.config = lambda q: np.stack([pinocchio_configuration(model, self.pm, x)  # noqa: E731
                                          for x in q.T], 1)
        self.threads = threads
        self.pool = pin.ModelPool(self.pm, threads)

    def calls(self, fn, dtype, args):
        if dtype != np.float64:
            return None
        pin, pm, d = self.pin, self.pm, self.data
        q = np.asfortranarray(self.config(args[0]))
        v, a = (np.asfortranarray(self._perm(x)) for x in args[1:])
        B = q.shape[1]
        out = np.zeros((pm.nv, B), order="F")
        cols = [(q[:, k].copy(), v[:, k].copy(), a[:, k].copy()) for k in range(B)]
        if fn == "rnea":
            if B == 1:
                return {self.name: lambda: pin.rnea(pm, d, *cols[0])}
            return {f"{self.name}-{self.threads}t": lambda: pin.rneaInParallel(self.threads, self.pool, q, v, a, out)}
        if fn == "forward_dynamics":
            if B == 1:
                return {self.name: lambda: pin.aba(pm, d, *cols[0])}
            return {f"{self.name}-{self.threads}t": lambda: pin.abaInParallel(self.threads, self.pool, q, v, a, out)}
        loop = {"mass_matrix": lambda c: pin.crba(pm, d, c[0]),
                "rnea_derivatives": lambda c: pin.computeRNEADerivatives(pm, d, *c),
                "forward_dynamics_derivatives": lambda c: pin.computeABADerivatives(pm, d, *c)}[fn]
        return {self.name: lambda: [loop(c) for c in cols]}

    def _perm(self, x):
        out = np.zeros((self.pm.nv,) + x.shape[1:])
        out[self.iv] = x
        return out


class MuJoCo:
    name = "mujoco"

    def __init__(self, model, urdf: str, floating: bool = False):
        import mujoco

        from lietorch_cartan.models import mujoco_dof_index, mujoco_from_urdf, mujoco_qpos_index

        self.mujoco = mujoco
        self.m = mujoco_from_urdf(urdf, floating_base=floating)
        self.d = mujoco.MjData(self.m)
        self.idx = mujoco_dof_index(model, self.m)
        self.iq = mujoco_qpos_index(model, self.m)
        self.model = model

    def calls(self, fn, dtype, args):
        if dtype != np.float64 or fn in ("rnea_derivatives", "forward_dynamics_derivatives"):
            return None
        mj, m, d = self.mujoco, self.m, self.d
        cols = []
        for k in range(args[0].shape[1]):  # MuJoCo's coordinates (world-frame free velocity)
            mj_state = configuration.to_mujoco(self.model, args[0][:, k], args[1][:, k])
            c = [np.zeros(m.nq), np.zeros(m.nv), np.zeros(m.nv)]
            c[0][self.iq], c[1][self.idx] = mj_state["qpos"], mj_state["qvel"]
            c[2][self.idx] = args[2][:, k]
            cols.append(c)
        M = np.zeros((m.nv, m.nv))

        def inverse(c):
            d.qpos[:], d.qvel[:], d.qacc[:] = c
            mj.mj_inverse(m, d)

        def forward(c):
            d.qpos[:], d.qvel[:], d.qfrc_applied[:] = c
            mj.mj_forward(m, d)

        def full_m(c):
            d.qpos[:] = c[0]
            mj.mj_forward(m, d)
            mj.mj_fullM(m, d, M)

        step = {"rnea": inverse, "forward_dynamics": forward, "mass_matrix": full_m}[fn]
        return {self.name: lambda: [step(c) for c in cols]}


class MJX:
    name = "mjx"

    def __init__(self, model, urdf: str, max_batch: int, floating: bool = False):
        from mujoco import mjx

        from lietorch_cartan.models import mujoco_dof_index, mujoco_from_urdf, mujoco_qpos_index

        self.mjx = mjx
        m = mujoco_from_urdf(urdf, floating_base=floating)
        self.idx = mujoco_dof_index(model, m)
        # q is MuJoCo's qpos (identity free-joint placement); velocities are passed as they
        # are (a free joint's linear velocity is world-frame there): the same work, timed
        self.iq = mujoco_qpos_index(model, m)
        self.nq = m.nq
        self.model64 = mjx.put_model(m)
        self.max_batch = max_batch
        self.nv = m.nv

    def calls(self, fn, dtype, args):
        B = args[0].shape[1]
        if B > self.max_batch or fn == "mass_matrix":
            return None
        mjx = self.mjx
        cast = lambda tree: jax.tree_util.tree_map(  # noqa: E731
            lambda x: x.astype(dtype) if hasattr(x, "dtype") and np.issubdtype(x.dtype, np.floating) else x, tree)
        mx = cast(self.model64)
        d0 = cast(mjx.make_data(mx))
        full = []
        for x, n, idx in zip(args, (self.nq, self.nv, self.nv), (self.iq, self.idx, self.idx)):
            f = np.zeros((B, n), dtype)
            f[:, idx] = x.T
            full.append(jax.device_put(f))

        def chain(q, v, a):
            d = d0.replace(qpos=q, qvel=v, qacc=a)
            d = mjx.com_vel(mx, mjx.com_pos(mx, mjx.kinematics(mx, d)))
            return mjx.rne(mx, d, flg_acc=True).qfrc_bias

        impls = {}
        if fn == "rnea":
            inv = jax.jit(jax.vmap(lambda q, v, a: mjx.inverse(mx, d0.replace(qpos=q, qvel=v, qacc=a)).qfrc_inverse))
            ch = jax.jit(jax.vmap(chain))
            impls["mjx-inverse"] = lambda: inv(*full)
            impls["mjx-chain"] = lambda: ch(*full)
        elif fn == "forward_dynamics":
            fwd = jax.jit(jax.vmap(lambda q, v, t: mjx.forward(mx, d0.replace(qpos=q, qvel=v, qfrc_applied=t)).qacc))
            impls["mjx-forward"] = lambda: fwd(*full)
        elif fn == "rnea_derivatives":
            jac = jax.jit(jax.vmap(jax.jacfwd(chain, argnums=(0, 1))))
            impls["mjx-chain-jacfwd"] = lambda: jac(*full)
        else:
            return None
        return impls


# -- card / machine ---------------------------------------------------------------------------
def card_limits(min_seconds: float, device_time: bool = False) -> dict:
    """Measured device ceilings: copy bandwidth (bytes read + written) and float32 rate of a
    fused elementwise multiply-add chain (2 flops each; one dependent chain per element, so
    below the card's specified peak). ``device_time``: over the device-busy time, as the rows."""
    import jax.numpy as jnp

    def seconds(call):
        if device_time:
            return device_profile(call, 8)[0]
        return min(measure({"c": call}, 3, min_seconds)["c"][1])

    n = 1 << 28  # 1 GiB of float32
    x = jnp.ones(n, jnp.float32) * 1.0001
    copy = jax.jit(lambda x: x * 1.0001)
    bw = 2 * 4 * n / seconds(lambda: copy(x))

    def chain(x):
        for _ in range(128):
            x = x * 0.999 + 0.001
        return x

    y = x[: 1 << 26]
    fma = jax.jit(chain)
    return {"copy_GBps": bw / 1e9, "fp32_GFLOPs_elementwise": 2 * 128 * y.size / seconds(lambda: fma(y)) / 1e9,
            "over": "device time" if device_time else "wall time"}


def compile_times(robot: str, batch: int) -> dict:
    """First-call times of jit(rnea) on the reference and on the kernels (empty
    kernel cache, each in a fresh process (so nothing is cached in memory either)."""
    code = f"""
import time, jax, numpy as np
jax.config.update("jax_enable_x64", True)
from lietorch_cartan.dynamics import rnea
from lietorch_cartan.models import load_example_robot
m = load_example_robot({robot!r}); x = np.random.default_rng(0).normal(size=({batch}, m.nv))
t = time.perf_counter(); jax.block_until_ready(jax.jit(lambda a, b, c: rnea(m, a, b, c, impl="reference"))(x, x, x))
ref = time.perf_counter() - t
t = time.perf_counter(); jax.block_until_ready(jax.jit(lambda a, b, c: rnea(m, a, b, c))(x, x, x))
print(ref, time.perf_counter() - t)
"""
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, LIETORCH_CARTAN_CACHE=tmp)
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    if out.returncode != 0:
        return {"error": out.stderr[-2000:]}
    ref, fast = (float(x) for x in out.stdout.split()[-2:])
    return {"robot": robot, "batch": batch, "reference_jit_vmap_rnea_s": ref,
            "kernel_rnea_cold_s": fast}


# -- the run ------------------------------------------------------------------------------------
def _skipped(cfg: dict, impl: str, robot: str, fn: str, dtype: str, B: int) -> bool:
    """``skip``: fnmatch patterns over "impl/robot/function/dtype/batch"."""
    tag = f"{impl}/{robot}/{fn}/{dtype}/{B}"
    return any(fnmatch.fnmatch(tag, pat) for pat in cfg.get("skip", []))


def run(cfg: dict, progress_file: pathlib.Path | None = None) -> dict:
    threads = int(cfg.get("pinocchio_threads") or os.cpu_count())
    depth = int(cfg.get("pipeline_depth", 1))  # calls per wait
    rows = []
    info = machine()
    if jax.default_backend() == "gpu":
        info["card_limits"] = card_limits(float(cfg.get("min_seconds", 0.1)), bool(cfg.get("device_time")))
    for robot in cfg["robots"]:
        model, urdf, floating = load_robot(robot)
        peers = []
        for peer in cfg.get("peers", []):
            try:
                if peer == "pinocchio":
                    peers.append(Pinocchio(model, urdf, threads, floating))
                elif peer == "mujoco":
                    peers.append(MuJoCo(model, urdf, floating))
                elif peer == "mjx":
                    peers.append(MJX(model, urdf, int(cfg.get("mjx_max_batch", 1 << 30)),
                                     floating))
                elif peer == "autodiff" and not floating:
                    peers.append(AutoDiff(model))
            except ImportError as err:
                print(f"[bench] peer {peer} unavailable: {err}", flush=True)
        for dtype_name in cfg["dtypes"]:
            dtype = np.dtype(dtype_name)
            for B in sorted({b for fn in cfg["functions"]
                             for b in cfg.get("batch_sizes_by_function", {}).get(fn, cfg["batch_sizes"])}):
                inputs = sample_inputs(model, B, int(cfg.get("seed", 0)))
                for fn in cfg["functions"]:
                    if B not in cfg.get("batch_sizes_by_function", {}).get(fn, cfg["batch_sizes"]):
                        continue
                    args = arguments(fn, inputs)
                    cast = [x.astype(dtype) for x in args]
                    mcast = model.astype(dtype)
                    impls = {f"ours-{b}": ours(fn, mcast, b, cast) for b in cfg["impls"]
                             if not _skipped(cfg, f"ours-{b}", robot, fn, dtype_name, B)}
                    if cfg.get("vmap_rows"):
                        impls.update({f"ours-{b}-vmap": ours(fn, mcast, b, cast, vmapped=True)
                                      for b in cfg["impls"]
                                      if not _skipped(cfg, f"ours-{b}-vmap", robot, fn, dtype_name, B)})
                    if cfg.get("randomised_rows"):
                        impls.update({f"ours-{b}-randomised": ours_randomised(fn, mcast, b, cast)
                                      for b in cfg["impls"] if not _skipped(
                                          cfg, f"ours-{b}-randomised", robot, fn, dtype_name, B)})
                    if cfg.get("dispatch_floor"):
                        impls[FLOOR] = dispatch_floor(cast)
                    for p in peers:
                        impls.update(p.calls(fn, dtype, args) or {})
                    impls = {k: c for k, c in impls.items()
                             if not _skipped(cfg, k, robot, fn, dtype_name, B)}
                    res = measure(impls, int(cfg.get("rounds", 3)), float(cfg.get("min_seconds", 0.1)),
                                  depth)
                    for name, (first, ts) in res.items():
                        best = min(ts)
                        row = {"robot": robot, "function": fn, "dtype": dtype_name,
                               "batch": B, "impl": name, "us_per_sample": best / B * 1e6,
                               "us_per_sample_median": float(np.median(ts)) / B * 1e6,
                               "samples_per_s": B / best, "first_call_s": first,
                               "compile_s": max(first - float(np.median(ts)), 0.0)}
                        if cfg.get("device_time") and jax.default_backend() == "gpu":
                            busy, kernels = device_profile(impls[name], 4 * depth)
                            row["device_us_per_call"], row["device_ops_per_call"] = busy * 1e6, kernels
                        rows.append(row)
                        dev_t = (f"  device {row['device_us_per_call']:9.2f} µs/call"
                                 f" {row['device_ops_per_call']:6.0f} ops/call"
                                 if "device_us_per_call" in row else "")
                        print(f"[bench] {robot:6s} {fn:28s} {dtype_name} B={B:<8d} {name:22s} "
                              f"{best / B * 1e6:12.4f} µs/sample  {best * 1e6:10.1f} µs/call{dev_t}  "
                              f"first call {first:7.2f} s", flush=True)
                    if progress_file is not None:  # partial results survive a time limit
                        progress_file.write_text(json.dumps({"machine": info, "rows": rows}, default=str))
    costs = {}
    for robot in cfg["robots"]:
        model = load_robot(robot)[0]
        for fn in cfg["functions"]:
            for dtype_name in cfg["dtypes"]:
                costs[f"{robot}/{fn}/{dtype_name}"] = kernel_cost(model, fn, np.dtype(dtype_name))
    comp = [compile_times(r, 64) for r in cfg.get("compile_robots", [])]
    info["loadavg_end"] = os.getloadavg()
    return {"machine": info, "config": cfg, "rows": rows, "costs": costs, "compile": comp}


# -- report -----------------------------------------------------------------------------------
def _best_ours(rows, key):
    cands = [r for r in rows if (r["robot"], r["function"], r["dtype"], r["batch"]) == key
             and r["impl"].startswith("ours")]
    return min(cands, key=lambda r: r["us_per_sample"]) if cands else None


def _peer(rows, key, prefix):
    cands = [r for r in rows if (r["robot"], r["function"], r["dtype"], r["batch"]) == key
             and r["impl"].startswith(prefix)]
    return min(cands, key=lambda r: r["us_per_sample"]) if cands else None


def markdown(res: dict) -> str:
    m = res["machine"]
    rows = res["rows"]
    impls = sorted({r["impl"] for r in rows}, key=lambda s: (not s.startswith("ours"), s))
    keys = sorted({(r["robot"], r["function"], r["dtype"], r["batch"]) for r in rows},
                  key=lambda k: (k[0], FUNCTIONS.index(k[1]), k[2], k[3]))
    peers = sorted({i.split("-")[0] if i.startswith("pinocchio") else i for i in impls
                    if not i.startswith("ours") and i != FLOOR})
    lines = ["# Batched dynamics benchmark\n",
             f"Machine: {m['cpu']}, {m['cores']} cores; JAX {m['jax']} on `{m['device']}`; "
             f"load average {m['loadavg_start'][0]:.1f} at the start, "
             f"{m['loadavg_end'][0]:.1f} at the end.\n"]
    if m.get("xla_flags"):
        lines.append(f"XLA flags: `{m['xla_flags']}`.\n")
    if "card_limits" in m:
        c = m["card_limits"]
        lines.append(f"Card, measured in this run ({c.get('over', 'wall time')}): copy "
                     f"{c['copy_GBps']:.0f} GB/s (read + write), fused float32 FMA chain "
                     f"{c['fp32_GFLOPs_elementwise']:.0f} GFLOP/s.\n")
    header = ["robot", "function", "dtype", "batch", *impls, *(f"ours/{p}" for p in peers)]
    lines += ["µs per sample (minimum over rounds); ratio = our best / peer (< 1: ours faster).\n",
              "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for key in keys:
        by = {r["impl"]: r for r in rows if (r["robot"], r["function"], r["dtype"], r["batch"]) == key}
        cells = [f"{by[i]['us_per_sample']:.4g}" if i in by else "" for i in impls]
        o = _best_ours(rows, key)
        ratios = []
        for p in peers:
            pr = _peer(rows, key, p)
            ratios.append(f"{o['us_per_sample'] / pr['us_per_sample']:.3g}" if o and pr else "")
        lines.append("| " + " | ".join([*map(str, key), *cells, *ratios]) + " |")
    timed = [r for r in rows if "device_us_per_call" in r]
    if timed:
        lines += ["\nPer call: wall time (host dispatch included, calls pipelined) and the time the "
                  "device is busy (profiler: union of kernel and copy intervals), and the kernels "
                  "and copies the device runs per call.\n",
                  "| robot | function | dtype | batch | impl | wall µs/call | device µs/call | device ops/call |",
                  "|---|---|---|---|---|---|---|---|"]
        lines += [f"| {r['robot']} | {r['function']} | {r['dtype']} | {r['batch']} | {r['impl']} | "
                  f"{r['us_per_sample'] * r['batch']:.1f} | {r['device_us_per_call']:.1f} | "
                  f"{r.get('device_ops_per_call', float('nan')):.0f} |" for r in timed]
    if res.get("costs"):
        lines += ["\nOur kernels per sample: operations after constant folding; fewest bytes "
                  "moved (inputs read once, outputs written once).\n",
                  "| robot/function/dtype | ops | bytes |", "|---|---|---|"]
        lines += [f"| {k} | {v['ops']} | {v['bytes']} |" for k, v in res["costs"].items()]
        if "card_limits" in m:
            lines += ["\nDistance to the card's limits at the largest batch (our best backend): "
                      "achieved / measured ceiling, over wall time or, where recorded, device-busy "
                      "time (rows and ceilings alike). The FMA chain is a dependent chain per "
                      "element, below the card's specified peak: a share of it can pass 100%.\n",
                      "| robot | function | dtype | batch | samples/s | GB/s (share of copy) | "
                      "Gop/s (share of FMA chain) |", "|---|---|---|---|---|---|---|"]
            c = m["card_limits"]
            for key in keys:
                if key[3] != max(k[3] for k in keys if k[:3] == key[:3]):
                    continue
                o = _best_ours(rows, key)
                cost = res["costs"].get(f"{key[0]}/{key[1]}/{key[2]}")
                if o and cost:
                    rate = (key[3] / (o["device_us_per_call"] * 1e-6) if "device_us_per_call" in o
                            else o["samples_per_s"])
                    gbs = rate * cost["bytes"] / 1e9
                    gops = rate * cost["ops"] / 1e9
                    lines.append(f"| {key[0]} | {key[1]} | {key[2]} | {key[3]} | "
                                 f"{o['samples_per_s']:.3g} | {gbs:.0f} ({gbs / c['copy_GBps']:.0%}) | "
                                 f"{gops:.0f} ({gops / c['fp32_GFLOPs_elementwise']:.0%}) |")
    if res.get("compile"):
        lines += ["\nFirst-call times (fresh process, empty kernel cache), batch 64:\n",
                  "| robot | jit(rnea, impl='reference') s | jit(rnea) on the kernels (native: incl. C++ build) s |",
                  "|---|---|---|"]
        lines += [f"| {c.get('robot')} | {c.get('reference_jit_vmap_rnea_s', float('nan')):.2f} | "
                  f"{c.get('kernel_rnea_cold_s', float('nan')):.2f} |" for c in res["compile"]]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("config", nargs="?", default="configs/bench_dynamics.yaml")
    parser.add_argument("--out", default=None, help="output directory (default: the config's out_dir)")
    parser.add_argument("--xla-flags", default=None,
                        help="XLA flags for this run, after the config's `xla_flags` (e.g. GPU command buffers)")
    parser.add_argument("--skip", action="append", default=[], metavar="PATTERN",
                        help="also skip impl/robot/function/dtype/batch rows matching PATTERN (repeatable)")
    args = parser.parse_args(argv)
    cfg = yaml.safe_load(pathlib.Path(args.config).read_text())
    cfg["skip"] = [*cfg.get("skip", []), *args.skip]
    extra = [f for f in (cfg.get("xla_flags"), args.xla_flags) if f]
    if extra:
        from jax._src import xla_bridge

        if xla_bridge.backends_are_initialized():
            raise RuntimeError("XLA flags must be set before JAX starts its backends")
        # read when the backends start, at the first device query
        os.environ["XLA_FLAGS"] = " ".join([os.environ.get("XLA_FLAGS", ""), *extra]).strip()
    out = pathlib.Path(args.out or cfg.get("out_dir", "results/bench_dynamics"))
    out.mkdir(parents=True, exist_ok=True)
    res = run(cfg, out / "partial.json")
    (out / "results.json").write_text(json.dumps(res, indent=1, default=str))
    (out / "results.md").write_text(markdown(res))
    print(markdown(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())
