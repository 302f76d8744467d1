"""Timing harness for experiments: alternating rounds, pipelined calls, profiler device time.

What every benchmark of this project uses, so that numbers are taken the same way:

* `bind` puts the arguments on the device once and returns a call of the jitted function;
* `measure` times several implementations *side by side*: each first call apart (compile +
  run), then ``rounds`` rounds in which every implementation loops its call for
  ``min_seconds`` (``depth`` calls dispatched per wait: on an accelerator the host's dispatch
  then overlaps device work), so that load on a shared machine hits all alike — report the
  minimum (and median) over rounds, and ratios from the same run;
* `trace_events` / `device_busy` read a profiler trace: the time the device is busy per call
  and the kernels and copies it runs, beside the wall time;
* `machine` records the CPU, cores, load average, JAX version and device.
"""

from __future__ import annotations

import os
import pathlib
import platform
import tempfile
import time

import jax

def _loop(call, min_seconds: float, depth: int = 1) -> float:
    n, start = 0, time.perf_counter()
    while True:
        jax.block_until_ready([call() for _ in range(depth)])
        n += depth
        elapsed = time.perf_counter() - start
        if elapsed >= min_seconds:
            return elapsed / n


def measure(impls: dict, rounds: int, min_seconds: float, depth: int = 1) -> dict:
    """impls: name → call (returns its outputs, possibly still computing on the device).
    Returns name → (first_call_s, [per-call s per round]); ``depth``: calls per wait. An
    implementation whose first call fails (e.g. out of device memory) is reported and left out."""
    first = {}
    for name, call in list(impls.items()):
        t = time.perf_counter()
        try:
            jax.block_until_ready(call())
        except Exception as err:  # noqa: BLE001 -- a peer's failure must not end the run
            print(f"[timing] {name} failed: {type(err).__name__}: {str(err)[:300]}", flush=True)
            impls.pop(name)
            continue
        first[name] = time.perf_counter() - t
    times = {name: [] for name in impls}
    for _ in range(rounds):
        for name, call in impls.items():
            times[name].append(_loop(call, min_seconds, depth))
    return {name: (first[name], times[name]) for name in impls}


def trace_events(call, calls: int) -> list[tuple]:
    """[(plane, line, name, start_ns, duration_ns, stats)] of every event of a profiler trace
    of ``calls`` calls dispatched back to back (after one untraced call); [] without a trace."""
    from jax.profiler import ProfileData

    jax.block_until_ready(call())
    with tempfile.TemporaryDirectory() as tmp:
        with jax.profiler.trace(tmp):
            jax.block_until_ready([call() for _ in range(calls)])
        return [(plane.name, line.name, ev.name, ev.start_ns, ev.duration_ns, dict(ev.stats))
                for f in pathlib.Path(tmp).rglob("*.xplane.pb")
                for plane in ProfileData.from_file(str(f)).planes
                for line in plane.lines for ev in line.events]


def device_busy(events, calls: int) -> tuple[float, float]:
    """(seconds the device is busy per call, kernels and copies per call) of ``trace_events``
    over ``calls`` calls: the union of the intervals on the GPU's stream lines — what the card
    spends, without the host's dispatch time (NaN without a trace)."""
    if not events:
        return float("nan"), float("nan")
    spans = [(start, start + ns) for _, _, _, start, ns, _ in on_device_streams(events)]
    return union_length(spans) * 1e-9 / calls, len(spans) / calls


def on_device_streams(events) -> list[tuple]:
    """The kernels and copies among ``trace_events``: events on the GPU planes' stream lines."""
    return [e for e in events if e[0].startswith("/device:GPU") and e[1].startswith("Stream")]


def device_profile(call, calls: int) -> tuple[float, float]:
    """``device_busy`` of a trace of ``calls`` calls of ``call``."""
    return device_busy(trace_events(call, calls), calls)


def union_length(spans) -> float:
    """Total length covered by intervals (start, end) (streams may overlap)."""
    busy, end = 0.0, float("-inf")
    for a, b in sorted(spans):
        if b > end:
            busy += b - max(a, end)
            end = b
    return busy


def bind(f, args):
    """A call of ``jit(f)`` on ``args``, put on the device once."""
    jf = jax.jit(f)
    dev = [jax.device_put(x) for x in args]
    return lambda: jf(*dev)


def machine() -> dict:
    """The CPU model, cores, JAX version, default device, XLA flags and load average."""
    cpu = platform.processor()
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    dev = jax.devices()[0]
    return {"cpu": cpu, "cores": os.cpu_count(), "jax": jax.__version__,
            "device": f"{dev.platform}:{dev.device_kind}", "python": platform.python_version(),
            "xla_flags": os.environ.get("XLA_FLAGS", ""), "loadavg_start": os.getloadavg()}
