"""Programs (a scalar function of row inputs) and the backends that run them on batches.

A `Program` maps input rows (q, qd, … each ``rows`` values of a sample) to output rows
through one of the unrolled algorithms. Runners take and return *batch-major* arrays, the
layout of `lietorch_cartan.dynamics` (inputs (N, rows), outputs (N, *out_shape)); inside,
each backend uses the layout it is fastest in:

* ``"native"`` (CPU): `codegen` → C++ → XLA FFI kernel (`native`); blocks of 8 float64 /
  16 float32 samples packed into registers' row-major layout in cache, split over XLA's
  intra-op threads.
* ``"xla"`` (any device): the program traced to jax.numpy ops on (N,) rows. On CPU with
  `scalar.fence` at every body (XLA:CPU would otherwise recompute shared producers).
* ``"pallas"`` (GPU): the same trace inside one Pallas kernel over blocks of the batch.

Every backend is wrapped so that ``jax.vmap`` moves the mapped axis into the batch.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence

import jax
import jax.numpy as jnp

from lietorch_cartan.dynamics._fast import scalar as s
from lietorch_cartan.dynamics._fast.tree import INERTIA_ROWS, PLACEMENT_ROWS, Tree

BACKENDS = ("native", "xla", "pallas")


@dataclasses.dataclass(frozen=True)
class Program:
    """``build(tree, *inputs) -> [output rows, ...]``; ``inputs`` (rows per input in units
    of n = tree.n, then `tree.INERTIA_ROWS` · n rows of inertial parameters when
    ``inertia_input``, then `tree.PLACEMENT_ROWS` per body of ``tree.placed`` when the tree
    has placed bodies, then 3 rows of gravity when ``gravity_input``) and ``outputs`` (shape
    per output in units of n: ``(1,)`` is (n,), ``(1, 1)`` (n, n))."""

    name: str
    inputs: tuple[int, ...]
    outputs: tuple[tuple[int, ...], ...]
    build: Callable[..., list[list]]
    gravity_input: bool = False
    inertia_input: bool = False
    fixed_outputs: bool = False  # ``outputs`` are plain shapes, not in units of n

    def in_rows(self, tree: Tree) -> list[int]:
        return ([k * tree.n for k in self.inputs]
                + ([INERTIA_ROWS * tree.n] if self.inertia_input else [])
                + ([PLACEMENT_ROWS * len(tree.placed)] if tree.placed else [])
                + ([3] if self.gravity_input else []))

    def out_shapes(self, tree: Tree) -> list[tuple[int, ...]]:
        if self.fixed_outputs:
            return [tuple(shape) for shape in self.outputs]
        return [tuple(k * tree.n for k in shape) for shape in self.outputs]


def _as_arrays(rows: Sequence, batch: tuple[int, ...], dtype) -> jax.Array:
    return jnp.stack([jnp.broadcast_to(jnp.asarray(x, dtype), batch) for x in rows], axis=-1)


def _run_xla(program: Program, tree: Tree, xs: list[jax.Array]) -> list[jax.Array]:
    batch, dtype = xs[0].shape[:1], xs[0].dtype
    with s.fencing(jax.default_backend() == "cpu"):
        outs = program.build(tree, *(x.T for x in xs))
    return [_as_arrays(rows, batch, dtype) for rows in outs]


def _run_native(program: Program, tree: Tree, xs: list[jax.Array]) -> list[jax.Array]:
    from lietorch_cartan.dynamics._fast import native

    N, dtype = xs[0].shape[0], xs[0].dtype
    target = native.target(program, tree, dtype)
    shapes = [jax.ShapeDtypeStruct((N, math.prod(shape)), dtype) for shape in program.out_shapes(tree)]
    return list(jax.ffi.ffi_call(target, shapes)(*xs))


def _run_pallas(program: Program, tree: Tree, xs: list[jax.Array]) -> list[jax.Array]:
    from lietorch_cartan.dynamics._fast import pallas_gpu

    return pallas_gpu.run(program, tree, xs)


_RUNNERS = {"native": _run_native, "xla": _run_xla, "pallas": _run_pallas}


def runner(program: Program, tree: Tree, backend: str):
    """``f(*xs) -> outputs``: xs each (N, rows) of one float dtype, outputs each
    (N, *out_shape); vmappable (the mapped axis joins the batch)."""
    run = _RUNNERS[backend]
    shapes = program.out_shapes(tree)

    def raw(*xs):
        outs = run(program, tree, list(xs))
        return tuple(o.reshape(o.shape[:1] + shape) for o, shape in zip(outs, shapes))

    if backend == "xla":
        return raw  # plain jax.numpy: vmaps by itself
    f = jax.custom_batching.custom_vmap(raw)

    @f.def_vmap
    def _rule(axis_size, in_batched, *xs):
        xs = [x if b else jnp.broadcast_to(x, (axis_size,) + x.shape) for x, b in zip(xs, in_batched)]
        outs = f(*(x.reshape((-1,) + x.shape[2:]) for x in xs))
        return tuple(o.reshape((axis_size, -1) + o.shape[1:]) for o in outs), tuple(True for _ in outs)

    return f
