"""Batched exp / log / compose / act throughput of SO3 and SE3 against jaxlie (same run).

Usage: python experiments/bench_groups.py [configs/bench_groups.yaml] [--batches 1 100 ...]

For every (operation, batch, library): `lietorch_cartan.benchmark.measure` — the first call
timed apart (compile + run), then `repeats` rounds in which each library loops its call for
`min_seconds`, in alternation so that load on the machine hits both alike; the minimum over
rounds is the per-call time. Writes JSON and a Markdown table
(ns/sample, and the throughput ratio ours/jaxlie) to `out_dir`.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import platform

import jax
import jax.numpy as jnp
import jaxlie
import yaml

from lietorch_cartan import SE3, SO3
from lietorch_cartan.benchmark import bind, measure


def _inputs(key, n, dtype):
    k1, k2, k3, k4 = jax.random.split(key, 4)
    return {
        "w": jax.random.normal(k1, (n, 3), dtype),
        "xi": jax.random.normal(k2, (n, 6), dtype),
        "q": SO3.sample_uniform(k3, (n,), dtype).wxyz,
        "q2": SO3.sample_uniform(k4, (n,), dtype).wxyz,
        "t": jax.random.normal(k4, (n, 3), dtype),
        "p": jax.random.normal(k1, (n, 3), dtype),
    }


def _ops():
    """op → (ours, jaxlie): functions of the same inputs doing the same work, returning
    every output array (so no part of the work is dead-code eliminated)."""
    leaves = jax.tree_util.tree_leaves
    ours_se3 = lambda d, q="q": SE3(SO3(d[q]), d["t"])  # noqa: E731
    lie_se3 = lambda d, q="q": jaxlie.SE3(jnp.concatenate([d[q], d["t"]], -1))  # noqa: E731
    return {
        "SO3.exp": (lambda d: SO3.exp(d["w"]).wxyz, lambda d: jaxlie.SO3.exp(d["w"]).wxyz),
        "SO3.log": (lambda d: SO3(d["q"]).log(), lambda d: jaxlie.SO3(d["q"]).log()),
        "SO3.compose": (lambda d: (SO3(d["q"]) @ SO3(d["q2"])).wxyz,
                        lambda d: (jaxlie.SO3(d["q"]) @ jaxlie.SO3(d["q2"])).wxyz),
        "SO3.act": (lambda d: SO3(d["q"]) @ d["p"], lambda d: jaxlie.SO3(d["q"]) @ d["p"]),
        "SE3.exp": (lambda d: leaves(SE3.exp(d["xi"])),
                    lambda d: jaxlie.SE3.exp(d["xi"]).wxyz_xyz),
        "SE3.log": (lambda d: ours_se3(d).log(), lambda d: lie_se3(d).log()),
        "SE3.compose": (lambda d: leaves(ours_se3(d) @ ours_se3(d, "q2")),
                        lambda d: (lie_se3(d) @ lie_se3(d, "q2")).wxyz_xyz),
        "SE3.act": (lambda d: ours_se3(d) @ d["p"], lambda d: lie_se3(d) @ d["p"]),
    }


def run(cfg: dict) -> dict:
    dtype = jnp.dtype(cfg.get("dtype", "float32"))
    rows = []
    for op in cfg["ops"]:
        for n in cfg["batches"]:
            data = _inputs(jax.random.PRNGKey(cfg.get("seed", 0)), int(n), dtype)
            calls = {lib: bind(_ops()[op][k], [data]) for k, lib in enumerate(("ours", "jaxlie"))}
            res = measure(calls, int(cfg["repeats"]), float(cfg["min_seconds"]))
            best = [min(res[lib][1]) for lib in ("ours", "jaxlie")]
            compile_s = [res[lib][0] for lib in ("ours", "jaxlie")]
            rows.append({
                "op": op, "batch": int(n),
                "ours_ns_per_sample": 1e9 * best[0] / n, "jaxlie_ns_per_sample": 1e9 * best[1] / n,
                "ratio": best[1] / best[0],
                "ours_compile_s": compile_s[0], "jaxlie_compile_s": compile_s[1],
            })
            print(f"{op:12s} batch {n:>8d}: ours {rows[-1]['ours_ns_per_sample']:9.2f} ns, "
                  f"jaxlie {rows[-1]['jaxlie_ns_per_sample']:9.2f} ns, ratio {rows[-1]['ratio']:.2f}",
                  flush=True)
    return {
        "device": f"{jax.devices()[0].device_kind} ({platform.processor() or platform.machine()}, "
                  f"{len(jax.devices())} device(s))",
        "jax": jax.__version__, "dtype": str(dtype), "config": cfg, "rows": rows,
    }


def markdown(result: dict) -> str:
    lines = [f"Device: {result['device']}, jax {result['jax']}, {result['dtype']}. "
             "Per-sample times (min over repeats); ratio = jaxlie time / our time "
             "(> 1: we are faster). Compile times apart.", "",
             "| op | batch | ours (ns/sample) | jaxlie (ns/sample) | ratio | compile ours / jaxlie (s) |",
             "|---|---|---|---|---|---|"]
    for r in result["rows"]:
        lines.append(f"| {r['op']} | {r['batch']} | {r['ours_ns_per_sample']:.2f} | "
                     f"{r['jaxlie_ns_per_sample']:.2f} | {r['ratio']:.2f} | "
                     f"{r['ours_compile_s']:.2f} / {r['jaxlie_compile_s']:.2f} |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config", nargs="?", default="configs/bench_groups.yaml")
    ap.add_argument("--batches", type=int, nargs="*", help="override the config's batches")
    ap.add_argument("--ops", nargs="*", help="override the config's operations")
    ap.add_argument("--repeats", type=int, help="override the config's repeats")
    args = ap.parse_args(argv)
    cfg = yaml.safe_load(pathlib.Path(args.config).read_text())
    for k in ("batches", "ops", "repeats"):
        if getattr(args, k):
            cfg[k] = getattr(args, k)
    result = run(cfg)
    out = pathlib.Path(cfg.get("out_dir", "results/bench_groups"))
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_groups.json").write_text(json.dumps(result, indent=2))
    (out / "bench_groups.md").write_text(markdown(result))
    print(markdown(result))
    print(f"wrote {out}/bench_groups.json and bench_groups.md")


if __name__ == "__main__":
    main()
