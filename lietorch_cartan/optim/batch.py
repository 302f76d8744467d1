"""Many problems at once: :func:`solve_batch`, the batch runner for :func:`~.ddp.solve`.

On a GPU a batch is one ``jax.vmap`` of the solve (every lane runs until the slowest has
stopped). On the CPU the DDP iteration is a chain of small, latency-bound steps (native
kernels and a few hundred XLA thunks for the reach problems), so a vmapped batch keeps
about one core busy: the Kinova reach's 32 targets ran at 58–78 problems/s as vmapped
chunks of 2 against 145 problems/s as two threads each solving its half one problem at a
time (2-core EPYC, 2026-12-24). :func:`solve_batch` does the latter: the batch split into
contiguous parts, one per worker thread, each part solved by ``jax.lax.map`` of the solve
(one problem at a time, each stopping at its own convergence) in one compiled program.
"""

from __future__ import annotations

import functools
import os
from concurrent.futures import ThreadPoolExecutor

import jax
import jax.numpy as jnp

from lietorch_cartan.optim.ddp import Solution, solve
from lietorch_cartan.optim.problem import Problem

_OPTIONS = ("max_iter", "tol", "reg_init", "reg_min", "reg_max", "reg_factor", "accept")


@functools.partial(jax.jit, static_argnames=("problem", "options", "mapped"))
def _solve_all(problem: Problem, batch: dict, options: tuple, mapped: bool) -> Solution:
    """The solve of every problem of ``batch`` (leading axis): ``jax.lax.map`` (one at a
    time) when ``mapped``, else ``jax.vmap``."""
    def one(b):
        return solve(problem, b["x0"], b["params"], b.get("u_init"), b.get("x_init"),
                     u_lower=b.get("u_lower"), u_upper=b.get("u_upper"), **dict(options))

    return jax.lax.map(one, batch) if mapped else jax.vmap(one)(batch)


def available_cpus() -> int:
    """The CPUs this process may run on (its affinity mask where the OS has one)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def solve_batch(problem: Problem, x0, params, u_init=None, x_init=None, *, u_lower=None,
                u_upper=None, workers: int | None = None, **options) -> Solution:
    """Solve B problems: ``params`` a pytree whose leaves have the leading batch axis B,
    x0 (nx,), u_init (T, nu), x_init (T+1, nx), u_lower / u_upper (nu,) each shared or
    with the batch axis first (each as in :func:`~.ddp.solve`), ``options`` the solve's
    (max_iter, tol, reg_init, reg_min, reg_max, reg_factor, accept). Returns the
    :class:`~.ddp.Solution` with the batch axis first, problem i's equal to
    ``solve(problem, x0[i], params[i], …)`` to rounding. On the CPU the batch runs in
    ``workers`` threads (default: the CPUs it may run on, at most B), each solving a contiguous part
    one problem at a time (module docstring); elsewhere as one ``jax.vmap``. A host-level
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
        return _solve_all(problem, batch, opts, mapped=False)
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
