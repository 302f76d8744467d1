"""Where the time of one batched-dynamics call goes on a GPU: the kernels and copies the device
runs, and the host's runtime and driver events, from a profiler trace of pipelined calls.

Usage (on the GPU machine):
    python experiments/profile_call.py --robot panda --function forward_dynamics_derivatives \\
        --impl xla --batch 65536 --dtype float32 [--lmem-resize-to-max] [--out DIR]

Prints, per call: wall time (``--depth`` calls in flight per wait, as the benchmark), device-busy
time, XLA's buffer sizes, the kernels by device time (with the launch statistics the profiler
records) and the host events by time; writes them to ``DIR/profile.json``.

``--lmem-resize-to-max`` retains the card's primary CUDA context with
``CU_CTX_LMEM_RESIZE_TO_MAX`` before JAX starts (XLA then reuses it and logs that its flags
differ): the driver keeps the local memory it grew for one kernel instead of shrinking it
after the launch. A kernel that spills registers needs per-thread local memory for every
resident thread; without the flag each launch after a smaller one may re-grow it, on the host.
"""

from __future__ import annotations

import argparse
import collections
import ctypes
import json
import pathlib
import re
import sys

CU_CTX_LMEM_RESIZE_TO_MAX = 0x10


def retain_primary_context(flags: int, ordinal: int = 0) -> None:
    """Retain device ``ordinal``'s primary CUDA context with ``flags`` (before JAX starts)."""
    cuda = ctypes.CDLL("libcuda.so.1")

    def check(name, *args):
        code = getattr(cuda, name)(*args)
        if code != 0:
            raise RuntimeError(f"{name} failed with CUDA error {code}")

    device, context = ctypes.c_int(), ctypes.c_void_p()
    check("cuInit", 0)
    check("cuDeviceGet", ctypes.byref(device), ordinal)
    check("cuDevicePrimaryCtxSetFlags_v2", device, flags)
    check("cuDevicePrimaryCtxRetain", ctypes.byref(context), device)


def by_name(events, calls: int, top: int):
    """``trace_events`` grouped by (line, name): count and µs per call, largest first; one
    event's stats."""
    groups = collections.defaultdict(lambda: [0, 0.0, None])
    for _, line, name, _, ns, stats in events:
        g = groups[(re.sub(r"/-?\d+$", "", line), name)]  # one group over a pool's threads
        g[0] += 1
        g[1] += ns
        g[2] = g[2] or {k: v for k, v in stats.items() if isinstance(v, (int, float, str))}
    rows = sorted(groups.items(), key=lambda kv: -kv[1][1])[:top]
    return [{"line": line, "name": name[:120], "per_call": n / calls, "us_per_call": ns / calls / 1e3,
             "stats": stats} for (line, name), (n, ns, stats) in rows]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--robot", default="panda")
    parser.add_argument("--function", default="forward_dynamics_derivatives")
    parser.add_argument("--impl", default="xla")
    parser.add_argument("--batch", type=int, default=65536)
    parser.add_argument("--dtype", default="float32")
    parser.add_argument("--depth", type=int, default=16, help="calls in flight per wait")
    parser.add_argument("--calls", type=int, default=64, help="calls in the trace")
    parser.add_argument("--top", type=int, default=25)
    parser.add_argument("--lmem-resize-to-max", action="store_true")
    parser.add_argument("--out", default=None)
    args = parser.parse_args(argv)
    if args.lmem_resize_to_max:
        retain_primary_context(CU_CTX_LMEM_RESIZE_TO_MAX)

    import jax
    import numpy as np

    sys.path.insert(0, str(pathlib.Path(__file__).parent))
    import bench_dynamics as bench
    from lietorch_cartan import benchmark as timing
    from lietorch_cartan.models import load_example_robot

    model = load_example_robot(args.robot)
    cast = [x.astype(np.dtype(args.dtype)) for x in
            bench.arguments(args.function, bench.sample_inputs(model, args.batch))]
    dev = [jax.device_put(np.ascontiguousarray(x.T)) for x in cast]  # (batch, n)
    compiled = jax.jit(bench.ours_function(args.function, model.astype(args.dtype), args.impl)).lower(*dev).compile()
    floor = jax.jit(bench.floor_map).lower(*dev).compile()
    mem = compiled.memory_analysis()
    report = {"device": jax.devices()[0].device_kind, "jax": jax.__version__, "args": vars(args),
              "buffers_MB": {k: getattr(mem, f"{k}_size_in_bytes") / 1e6
                             for k in ("argument", "output", "temp", "generated_code")} if mem else None}
    traces = {}
    for name, c in (("ours", compiled), ("floor", floor)):
        call = lambda c=c: c(*dev)  # noqa: E731
        timed = timing.measure({name: call}, 3, 0.05, args.depth)[name][1]
        traces[name] = timing.trace_events(call, args.calls)
        busy, ops = timing.device_busy(traces[name], args.calls)
        report[name] = {"wall_us_per_call": min(timed) * 1e6, "device_us_per_call": busy * 1e6,
                        "device_ops_per_call": ops}
        print(f"[profile] {name:5s} wall {min(timed) * 1e6:9.1f} µs/call  device {busy * 1e6:9.1f} µs/call"
              f"  {ops:5.0f} device ops/call", flush=True)
    gpu = timing.on_device_streams(traces["ours"])
    host = [e for e in traces["ours"] if e[0].startswith("/host") and e[1] != "python"]  # not the Python tracer
    report["kernels"] = by_name(gpu, args.calls, args.top)
    report["host"] = by_name(host, args.calls, args.top)
    print(f"[profile] buffers (MB): {report['buffers_MB']}")
    for title, rows in (("device", report["kernels"]), ("host", report["host"])):
        print(f"[profile] {title} events by time per call:")
        for r in rows:
            print(f"[profile]   {r['us_per_call']:9.1f} µs  x{r['per_call']:6.1f}  {r['line'][:28]:28s} "
                  f"{r['name'][:70]}")
    kernel_stats = next((r["stats"] for r in report["kernels"] if r["stats"]), {})
    print(f"[profile] largest kernel's stats: {json.dumps(kernel_stats, default=str)[:1500]}")
    if args.out:
        pathlib.Path(args.out).mkdir(parents=True, exist_ok=True)
        (pathlib.Path(args.out) / "profile.json").write_text(json.dumps(report, indent=1, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
