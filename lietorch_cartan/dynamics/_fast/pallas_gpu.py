"""The ``"pallas"`` backend: one GPU kernel per program, one block of samples per program id.

The program is traced inside a Pallas kernel on (BLOCK,) vectors: every input row is read
once from device memory, every output row written once, all intermediates stay in
registers. Inputs and outputs are the row-major (rows, N) arrays seen flat, row r of block
i at r·N + i·BLOCK; the batch is padded to a multiple of BLOCK. Off GPU, Pallas'
interpreter runs the kernel (slowly: for tests).
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
from jax.experimental import pallas as pl

BLOCK = 128  # with 4 warps: one sample per thread (register pressure)


class _RowRef:
    def __init__(self, ref, n: int, rows: int, start):
        self.ref, self.n, self.start, self.shape = ref, n, start, (rows,)

    def __getitem__(self, r: int):
        return self.ref[pl.ds(r * self.n + self.start, BLOCK)]


def run(program, tree, xs):
    batch, dtype = xs[0].shape[1:], xs[0].dtype
    N = math.prod(batch)
    Np = -(-N // BLOCK) * BLOCK
    flat = [jnp.pad(x.reshape(x.shape[0], N), ((0, 0), (0, Np - N)), mode="edge").reshape(-1)
            for x in xs]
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
        interpret=jax.default_backend() != "gpu",  # elsewhere: Pallas' interpreter (tests)
    )(*flat)
    return [o.reshape(k, Np)[:, :N].reshape(k, *batch) for o, k in zip(res, out_rows)]
