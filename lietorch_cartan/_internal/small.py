"""Batched products of small matrices and vectors, written as broadcast multiply-and-sum
(private). XLA:CPU compiles these much faster than the many tiny ``dot_general``s that
``einsum``/``@`` produce in the unrolled recursions (and runs them as fast)."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from lietorch_cartan.groups._quaternion import cross  # noqa: F401  (re-exported)

# for the dot_generals that remain (matrix products around the kernels): float32 products in
# full float32 on GPUs, whose default precision for float32 dots is TF32 (~1e-4 relative,
# measured on an H200: the xla mass matrix of a ball-jointed tree 1.9e-4 off)
HIGHEST = jax.lax.Precision.HIGHEST


def full_matmul(A, B):
    """A B by ``jnp.matmul`` in full precision (`HIGHEST`), for the larger products."""
    return jnp.matmul(A, B, precision=HIGHEST)


def matvec(A, x):
    """A x for (..., m, n) A and (..., n) x."""
    return jnp.sum(A * x[..., None, :], axis=-1)


def rmatvec(A, x):
    """Aᵀ x for (..., m, n) A and (..., m) x."""
    return jnp.sum(A * x[..., :, None], axis=-2)


def matmul(A, B):
    """A B for (..., m, k) A and (..., k, n) B."""
    return jnp.sum(A[..., :, :, None] * B[..., None, :, :], axis=-2)


def transpose(A):
    return jnp.swapaxes(A, -1, -2)


def unrolled_matmul(A, B):
    """A B for (..., m, k) A and (..., k, n) B as k elementwise multiply-adds, no reduction:
    XLA:CPU fuses these into one loop, where it hands the reductions of `matmul` at these
    sizes to YNNPACK fusions (~70–150 µs for the Kinova reach's 100 stage models, 2026-12-24)
    and runs the ``dot_general``s of ``@`` as ~45 µs batched dots. For small k."""
    out = A[..., :, 0, None] * B[..., None, 0, :]
    for i in range(1, A.shape[-1]):
        out = out + A[..., :, i, None] * B[..., None, i, :]
    return out
