"""Benchmark: a batch of SE(3) curves of stationary acceleration, RKMK4 fixed steps.

    python experiments/bench_curves.py [--config configs/bench_curves.yaml] [--batch N]
        [--steps N] [--repeats N] [--out DIR]

Device-agnostic (runs on whatever ``jax.devices()[0]`` is). Compile time is measured apart
from run time (median of ``repeats`` single calls, `lietorch_cartan.benchmark.measure`). Writes ``bench_curves.json``
and ``bench_curves.md`` to the output directory. Float32 results are checked against float64.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import platform
import statistics
import time

import jax

jax.config.update("jax_enable_x64", True)  # float64 variants need it; float32 stays float32

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
import yaml  # noqa: E402

from lietorch_cartan.benchmark import measure  # noqa: E402
from lietorch_cartan.curves.solvers import RKMK4, LieODETerm, fixed_step_solve  # noqa: E402
from lietorch_cartan.curves.stationary import (  # noqa: E402
    first_integral_vf,
    integrate_stationary_acceleration,
)
from lietorch_cartan.groups import SE3  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]


def initial_conditions(key, batch: int, dtype):
    """The same random data for every dtype (drawn in float64, then cast)."""
    k1, k2 = jax.random.split(key)
    G0 = SE3.sample_uniform(k1, (batch,), jnp.float64)
    V = 0.5 * jax.random.normal(k2, (3, batch, 6), jnp.float64)
    return jax.tree_util.tree_map(lambda x: x.astype(dtype), (G0, V[0], V[1], V[2]))


def make_variant(name: str, steps: int, t_end: float):
    """A jitted, vmapped function (G0, V0, dV0, ddV0) -> G(t_end)."""
    if name in ("integrate", "third_order"):
        form = "first_integral" if name == "integrate" else "third_order"

        def one(G0, V0, dV0, ddV0):
            ts = jnp.array([0.0, t_end], V0.dtype)
            res = integrate_stationary_acceleration(G0, V0, dV0, ddV0, ts, RKMK4(), t_end / steps,
                                                    form=form, max_steps=steps + 1)
            return res.G[-1]
    elif name == "scan":
        term = LieODETerm(first_integral_vf)

        def one(G0, V0, dV0, ddV0):
            X = G0.inverse().adjoint() @ ddV0
            G, _, _ = fixed_step_solve(RKMK4(), term, (G0, V0, dV0), 0.0, t_end, steps, X)
            return G
    else:
        raise ValueError(f"unknown variant {name!r}; choose integrate, third_order or scan")
    return jax.jit(jax.vmap(one))


def run(cfg: dict) -> dict:
    device = jax.devices()[0]
    results = []
    finals = {}
    for variant in cfg["variants"]:
        for dtype_name in cfg["dtypes"]:
            dtype = jnp.dtype(dtype_name)
            args = initial_conditions(jax.random.PRNGKey(cfg["seed"]), cfg["batch"], dtype)
            args = jax.device_put(args, device)
            fn = make_variant(variant, cfg["steps"], cfg["t_end"])
            t0 = time.perf_counter()
            compiled = fn.lower(*args).compile()
            compile_s = time.perf_counter() - t0
            _, times = measure({variant: lambda c=compiled: c(*args)}, cfg["repeats"], 0.0)[variant]
            out = jax.block_until_ready(compiled(*args))
            finals[(variant, dtype_name)] = out
            q = np.asarray(out.rotation.wxyz, np.float64)
            run_s = statistics.median(times)
            results.append(dict(
                variant=variant, dtype=dtype_name, batch=cfg["batch"], steps=cfg["steps"],
                compile_s=compile_s, run_median_s=run_s, run_min_s=min(times),
                ns_per_curve_step=1e9 * run_s / (cfg["batch"] * cfg["steps"]),
                max_quaternion_norm_error=float(np.abs(np.linalg.norm(q, axis=-1) - 1).max()),
            ))
            print(f"{variant:12s} {dtype_name:8s} compile {compile_s:7.2f} s  "
                  f"run {1e3 * run_s:9.2f} ms", flush=True)
    for r in results:  # float32 against float64 of the same variant
        ref = finals.get((r["variant"], "float64"))
        if r["dtype"] != "float64" and ref is not None:
            out = finals[(r["variant"], r["dtype"])]
            r["max_translation_diff_vs_float64"] = float(np.abs(
                np.asarray(out.translation, np.float64) - np.asarray(ref.translation)).max())
    return dict(
        benchmark="bench_curves", device=str(device), platform=device.platform,
        device_kind=getattr(device, "device_kind", ""), jax=jax.__version__,
        python=platform.python_version(), config=cfg, results=results)


def markdown(report: dict) -> str:
    cfg = report["config"]
    lines = [
        f"# bench_curves: {cfg['batch']} SE(3) curves × {cfg['steps']} RKMK4 steps",
        "",
        f"Device: {report['device']} ({report['device_kind']}), jax {report['jax']}.",
        "",
        "| variant | dtype | compile (s) | run median (ms) | run min (ms) | ns / curve·step "
        "| f32 vs f64 max Δt | max ‖q‖−1 |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in report["results"]:
        diff = r.get("max_translation_diff_vs_float64")
        lines.append(
            f"| {r['variant']} | {r['dtype']} | {r['compile_s']:.2f} "
            f"| {1e3 * r['run_median_s']:.2f} "
            f"| {1e3 * r['run_min_s']:.2f} | {r['ns_per_curve_step']:.1f} | "
            f"{'' if diff is None else f'{diff:.1e}'} | {r['max_quaternion_norm_error']:.1e} |")
    lines += ["", "GPU target of issue 6: the float32 batch of 10,000 × 100 steps in < 20 ms."]
    return "\n".join(lines) + "\n"


def main(argv=None) -> pathlib.Path:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--config", default=str(ROOT / "configs" / "bench_curves.yaml"))
    for name in ("batch", "steps", "repeats"):
        p.add_argument(f"--{name}", type=int, default=None)
    p.add_argument("--dtypes", nargs="+", default=None)
    p.add_argument("--variants", nargs="+", default=None)
    p.add_argument("--out", default=None)
    a = p.parse_args(argv)
    cfg = yaml.safe_load(pathlib.Path(a.config).read_text())
    for key in ("batch", "steps", "repeats", "dtypes", "variants", "out"):
        if getattr(a, key) is not None:
            cfg[key] = getattr(a, key)
    out = pathlib.Path(cfg["out"])
    out = out if out.is_absolute() else ROOT / out
    out.mkdir(parents=True, exist_ok=True)
    report = run(cfg)
    (out / "bench_curves.json").write_text(json.dumps(report, indent=2))
    (out / "bench_curves.md").write_text(markdown(report))
    print(f"wrote {out / 'bench_curves.json'} and {out / 'bench_curves.md'}")
    return out


if __name__ == "__main__":
    main()
