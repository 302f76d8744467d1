"""Many problems at once: :func:`solve_batch`, the batch runner for :func:`~.ddp.solve`.

On a GPU a batch is a ``jax.vmap`` of the solve, whose lanes all iterate until the slowest
has stopped, and an iteration's time grows with the lanes: the Panda reach took 18.4 ms an
iteration for 512 problems and 84.6 ms for 4096 (with a line search vmapped over its step
lengths, as fast at 4096 as this one), where 136 of the 4096 ran to the 200-iteration cap
and under a third past iteration 50 (H200, float64, 2026-12-24). With
``narrow=True`` the batch runs in rounds of ``ROUND_ITERATIONS`` iterations from the DDP's
resumable state (:func:`~.ddp._iterate`), and once at most 1/``SHRINK`` of its lanes still
run (and that is ``MIN_WIDTH`` lanes or more) those continue alone in a batch that much
narrower, padded with a stopped (frozen) problem. Each width is one more compiled program;
they compile concurrently in threads. On that GPU (two calls, 2026-12-24 15:56–16:04 UTC)
the Panda's 4096 ran 4096 lanes to iteration 60, 1024 to 130 and 256 to 200 in 9.65–10.09 s
(406–425 problems/s) against 16.6–17.0 s (240–246) as one ``jax.vmap``, with the same
iterations and costs to 4.4e-16; its first call, which compiles the start and the three
widths (beside the vmapped program, in another thread), took 282 s, and 80 s from JAX's
on-disk cache (``JAX_COMPILATION_CACHE_DIR``), where tracing and lowering still run. Those
were rounds of 10 with SHRINK 4 down to 256 lanes; on an H100 (2026-12-24 16:30–16:37 UTC,
one call, alternating) rounds of 5 halving down to 128 lanes (4096 to iteration 45, 2048 to
55, 1024 to 85, 512 to 125, 256 to 200) took 9.39–9.41 s (435–436 problems/s) against
10.44 s (392) for those and 9.67 s (423) for rounds of 10 halving, the same iterations and
costs; its start and six widths compiled concurrently in 284 s.

On the CPU the DDP iteration is a chain of small, latency-bound steps (native kernels and a
few hundred XLA thunks for the reach problems), so a vmapped batch keeps about one core
busy: the Kinova reach's 32 targets ran at 58–78 problems/s as vmapped chunks of 2 against
145 problems/s as two threads each solving its half one problem at a time (2-core EPYC,
2026-12-24). :func:`solve_batch` does the latter: the batch split into contiguous parts,
one per worker thread, each part solved by ``jax.lax.map`` of the solve (one problem at a
time, each stopping at its own convergence) in one compiled program.
"""

from __future__ import annotations

import functools
import inspect
import os
from concurrent.futures import ThreadPoolExecutor

import jax
import jax.numpy as jnp
import numpy as np

from lietorch_cartan.optim import ddp
from lietorch_cartan.optim.ddp import Solution, solve
from lietorch_cartan.optim.problem import Problem

_OPTIONS = ("max_iter", "tol", "reg_init", "reg_min", "reg_max", "reg_factor", "accept")
_DEFAULTS = {name: inspect.signature(solve).parameters[name].default for name in _OPTIONS}
ROUND_ITERATIONS = 5  # between the host's looks at which problems still run
SHRINK = 2
MIN_WIDTH = 128


@functools.partial(jax.jit, static_argnames=("problem", "options", "mapped"))
def _solve_all(problem: Problem, batch: dict, options: tuple, mapped: bool) -> Solution:
    """The solve of every problem of ``batch`` (leading axis): ``jax.lax.map`` (one at a
    time) when ``mapped``, else ``jax.vmap``."""
    def one(b):
        return solve(problem, b["x0"], b["params"], b.get("u_init"), b.get("x_init"),
                     u_lower=b.get("u_lower"), u_upper=b.get("u_upper"), **dict(options))

    return jax.lax.map(one, batch) if mapped else jax.vmap(one)(batch)


def _started(problem: Problem, b: dict):
    """:func:`~.ddp._start` of one problem of a batch: (x0, us, lo, hi, boxed)."""
    return ddp._start(problem, b["x0"], b.get("u_init"), b.get("u_lower"), b.get("u_upper"))


@functools.partial(jax.jit, static_argnames=("problem", "options"))
def _start_all(problem: Problem, batch: dict, options: tuple) -> dict:
    """The DDP states (:func:`~.ddp._state`) of every problem of ``batch`` before their
    first iteration."""
    o = {**_DEFAULTS, **dict(options)}

    def one(b):
        x0, us, *_ = _started(problem, b)
        xs, gaps = ddp._initial_states(problem, x0, us, b.get("x_init"))
        return ddp._state(ddp.objective(problem, b["params"]), xs, us, gaps, o["max_iter"],
                          o["reg_init"])

    return jax.vmap(one)(batch)


@functools.partial(jax.jit, static_argnames=("problem", "options"), donate_argnames=("states",))
def _iterate_all(problem: Problem, batch: dict, states: dict, until, options: tuple) -> dict:
    """Every problem of ``batch`` iterated from ``states`` until it stops or reaches
    iteration ``until``."""
    o = {**_DEFAULTS, **dict(options)}

    def one(b, s):
        x0, _, lo, hi, boxed = _started(problem, b)
        return ddp._iterate(problem, ddp.objective(problem, b["params"]), x0, lo, hi, boxed, s,
                            until, tol=o["tol"], reg_min=o["reg_min"], reg_max=o["reg_max"],
                            reg_factor=o["reg_factor"], accept=o["accept"])

    return jax.vmap(one)(batch, states)


_take = jax.jit(lambda tree, rows: jax.tree.map(lambda a: a[rows], tree))
_put = jax.jit(lambda tree, rows, part: jax.tree.map(lambda a, b: a.at[rows].set(b), tree, part),
               donate_argnums=0)
_solutions = jax.jit(jax.vmap(lambda s: ddp._solution(s)[0]))


_PROGRAMS: dict = {}  # (problem, options, per-problem avals, width or "start"): compiled


def _programs(problem: Problem, batch: dict, options: tuple, widths: list[int]):
    """(:func:`_start_all` compiled for ``batch``, {width: :func:`_iterate_all` compiled
    for ``width`` lanes}), the missing ones compiled concurrently (XLA:GPU takes minutes
    for each; in threads they overlap)."""
    states = jax.eval_shape(lambda b: _start_all(problem, b, options), batch)
    specs = jax.eval_shape(lambda tree: tree, (batch, states))  # avals, weak types kept
    leaves, treedef = jax.tree.flatten(specs)
    key = (problem, options, treedef, tuple((a.shape[1:], a.dtype, a.weak_type) for a in leaves))

    def build(width):
        if width == "start":
            return _start_all.lower(problem, batch, options).compile()
        at = jax.tree.unflatten(treedef, [jax.ShapeDtypeStruct((width,) + a.shape[1:], a.dtype,
                                                               weak_type=a.weak_type)
                                          for a in leaves])
        return _iterate_all.lower(problem, *at, 0, options).compile()

    missing = [w for w in ["start", *widths] if key + (w,) not in _PROGRAMS]
    with ThreadPoolExecutor(max(1, len(missing))) as pool:
        for w, compiled in zip(missing, pool.map(build, missing)):
            _PROGRAMS[key + (w,)] = compiled
    return _PROGRAMS[key + ("start",)], {w: _PROGRAMS[key + (w,)] for w in widths}


def _solve_in_rounds(problem: Problem, batch: dict, options: tuple, *,
                     round_iterations: int = ROUND_ITERATIONS, shrink: int = SHRINK,
                     min_width: int = MIN_WIDTH) -> Solution:
    """The vmapped solve of ``batch`` in rounds, narrowed as its problems stop (module
    docstring); problem i's result is its own solve's."""
    max_iter = {**_DEFAULTS, **dict(options)}["max_iter"]
    width = len(jax.tree.leaves(batch)[0])
    widths = [width]
    while widths[-1] // shrink >= min_width:
        widths.append(widths[-1] // shrink)
    start, rounds = _programs(problem, batch, options, widths)
    states = start(batch)
    rows = np.arange(width)  # the problem in each lane
    lanes, lane_states, every = batch, states, None
    until = 0
    while until < max_iter:
        until = min(until + round_iterations, max_iter)
        lane_states = rounds[width](lanes, lane_states, until)
        running = ~np.asarray(lane_states["converged"] | lane_states["failed"])
        running_rows = np.unique(rows[running])
        if not len(running_rows):
            break
        narrower = min(w for w in widths if w >= len(running_rows))
        if narrower < width:  # the running problems alone, padded with a stopped one
            every = lane_states if every is None else _put(every, rows, lane_states)
            stopped = rows[~running][0]
            rows = np.concatenate([running_rows,
                                   np.full(narrower - len(running_rows), stopped)])
            lanes, lane_states, width = _take(batch, rows), _take(every, rows), narrower
    every = lane_states if every is None else _put(every, rows, lane_states)
    return _solutions(every)


def available_cpus() -> int:
    """The CPUs this process may run on (its affinity mask where the OS has one)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def solve_batch(problem: Problem, x0, params, u_init=None, x_init=None, *, u_lower=None,
                u_upper=None, workers: int | None = None, narrow: bool = False,
                **options) -> Solution:
    """Solve B problems: ``params`` a pytree whose leaves have the leading batch axis B,
    x0 (nx,), u_init (T, nu), x_init (T+1, nx), u_lower / u_upper (nu,) each shared or
    with the batch axis first (each as in :func:`~.ddp.solve`), ``options`` the solve's
    (max_iter, tol, reg_init, reg_min, reg_max, reg_factor, accept). Returns the
    :class:`~.ddp.Solution` with the batch axis first, problem i's equal to
    ``solve(problem, x0[i], params[i], …)`` to rounding. On the CPU the batch runs in
    ``workers`` threads (default: the CPUs it may run on, at most B), each solving a
    contiguous part one problem at a time; elsewhere as one ``jax.vmap``, or with
    ``narrow`` in rounds that narrow the batch to the problems still running (module
    docstring; its programs for each width compile concurrently on the first call). A host-level
    runner: call it, do not ``jax.jit`` or ``jax.vmap`` it (``jax.vmap(optim.solve)`` is
    the traceable batch)."""
    unknown = sorted(set(options) - set(_OPTIONS))
    if unknown:
        raise TypeError(f"solve_batch: unsupported option(s) {unknown}; it takes {_OPTIONS}")
    leaves = jax.tree.leaves(params)
    if not leaves or any(jnp.ndim(a) == 0 for a in leaves):
        raise ValueError("solve_batch: params must be a pytree of arrays with a leading "
                         "batch axis")
    B = jnp.shape(leaves[0])[0]
    if any(jnp.shape(a)[0] != B for a in leaves):
        raise ValueError("solve_batch: params' leaves disagree on the batch size: "
                         f"{sorted({jnp.shape(a)[0] for a in leaves})}")
    x0 = jnp.asarray(x0)
    if x0.ndim not in (1, 2):
        raise ValueError(f"solve_batch: x0 must be (nx,) or (B, nx), got shape {x0.shape}")
    batch = dict(x0=jnp.broadcast_to(x0, (B,) + x0.shape[-1:]) if x0.ndim == 1 else x0,
                 params=params)
    for name, value, shared_ndim in (("u_init", u_init, 2), ("x_init", x_init, 2),
                                     ("u_lower", u_lower, 1), ("u_upper", u_upper, 1)):
        if value is None:
            continue
        value = jnp.asarray(value)
        batch[name] = (jnp.broadcast_to(value, (B,) + value.shape)
                       if value.ndim == shared_ndim else value)
    for name, value in batch.items():  # params' leaves were checked above
        if name != "params" and value.shape[0] != B:
            raise ValueError(f"solve_batch: {name} has {value.shape[0]} problems, params {B}")
    opts = tuple(sorted(options.items()))
    if jax.default_backend() != "cpu":
        return (_solve_in_rounds(problem, batch, opts) if narrow
                else _solve_all(problem, batch, opts, mapped=False))
    workers = max(1, min(int(workers or available_cpus()), B))
    size = -(-B // workers)  # equal parts (the last padded with its last problem): one program
    padded = jax.tree.map(lambda a: jnp.concatenate([a, jnp.repeat(a[-1:], size * workers - B,
                                                                   axis=0)]), batch)
    parts = [jax.tree.map(lambda a: a[w * size:(w + 1) * size], padded) for w in range(workers)]
    run = lambda part: jax.block_until_ready(_solve_all(problem, part, opts, mapped=True))  # noqa: E731
    if workers == 1:
        outs = [run(parts[0])]
    else:
        with ThreadPoolExecutor(workers) as pool:
            outs = list(pool.map(run, parts))
    return jax.tree.map(lambda *a: jnp.concatenate(a)[:B], *outs)
