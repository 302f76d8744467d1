"""The ``"pallas"`` backend: one GPU kernel per program, one block of samples per program id.

The program is traced inside a Pallas kernel on (BLOCK,) vectors: every input row is read
once from device memory, every output row written once, all intermediates stay in
registers. Inputs and outputs are the row-major (rows, N) arrays seen flat, row r of block
i at r·N + i·BLOCK; the batch is padded to a multiple of BLOCK. Off GPU, Pallas'
interpreter runs the kernel (slowly; only when asked for: ``LIETORCH_CARTAN_PALLAS_INTERPRET=1``,
for tests). The runner's batch-major arrays (N, rows) are transposed around the kernel.
"""

from __future__ import annotations

import math
import os

import jax
import jax.numpy as jnp
from jax.experimental import pallas as pl

BLOCK = 128  # with 4 warps: one sample per thread (register pressure)


class _RowRef:
    def __init__(self, ref, n: int, rows: int, start):
        self.ref, self.n, self.start, self.shape = ref, n, start, (rows,)

    def __len__(self) -> int:  # the programs' builders take len() of their input rows
        return self.shape[0]

    def __getitem__(self, r: int):
        return self.ref[pl.ds(r * self.n + self.start, BLOCK)]


def interpreting() -> bool:
    """Whether Pallas runs in its interpreter (no GPU): an explicit opt-in, else an error."""
    if jax.default_backend() == "gpu":
        return False
    if os.environ.get("LIETORCH_CARTAN_PALLAS_INTERPRET") == "1":
        return True
    raise ValueError(f"impl='pallas' needs a GPU (JAX's default backend is "
                     f"{jax.default_backend()!r}); use impl='native' or 'xla', or set "
                     "LIETORCH_CARTAN_PALLAS_INTERPRET=1 to run Pallas' (slow) interpreter")


def run(program, tree, xs):
    """Outputs (N, rows) of ``program`` on inputs (N, rows)."""
    interpret = interpreting()
    N, dtype = xs[0].shape[0], xs[0].dtype
    Np = -(-N // BLOCK) * BLOCK
    flat = [jnp.pad(x.T, ((0, 0), (0, Np - N)), mode="edge").reshape(-1) for x in xs]
    in_rows = program.in_rows(tree)
    out_rows = [math.prod(s) for s in program.out_shapes(tree)]

    def kernel(*refs):
        start = pl.program_id(0) * BLOCK
        ins = [_RowRef(r, Np, k, start) for r, k in zip(refs[:len(xs)], in_rows)]
        outs = program.build(tree, *ins)
        for ref, rows in zip(refs[len(xs):], outs):
            for r, x in enumerate(rows):
                ref[pl.ds(r * Np + start, BLOCK)] = jnp.broadcast_to(jnp.asarray(x, dtype), (BLOCK,))

    res = pl.pallas_call(
        kernel,
        out_shape=[jax.ShapeDtypeStruct((k * Np,), dtype) for k in out_rows],
        grid=(Np // BLOCK,),
        interpret=interpret,
    )(*flat)
    return [o.reshape(k, Np)[:, :N].T for o, k in zip(res, out_rows)]
