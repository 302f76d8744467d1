"""A residual's Gauss–Newton products (Jᵀr, JᵀJ) for the stage models, as one native (C++)
kernel on the CPU.

XLA:CPU evaluates JᵀJ of the stage models' small Jacobians (6 × 6 for the Kinova reach's
pose residual, at 100 nodes) in an elemental loop fused into its consumer, ~60 µs of a
~600 µs DDP iteration (or ~45 µs as a batched ``dot_general``; 2026-12-24, 2-core AVX2
EPYC); the kernel computes both products in plain loops over compile-time sizes. Elsewhere
(other backends, no compiler, other dtypes) the same products in XLA (`products`); the
kernel's derivatives are those of the XLA products (``jax.custom_jvp``).
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np

from lietorch_cartan._internal import small

_SOURCE = r"""// lietorch_cartan.optim._gauss_newton: g = Jᵀr, H = JᵀJ per sample
#include <atomic>
#include <cstdint>
#include <thread>
#include "xla/ffi/api/c_api.h"
@FFI@
#pragma GCC optimize("O3")  // vectorise the loops below whatever the build's -O level
typedef @T@ T;
constexpr int64_t m = @M@, n = @N@;

struct Args {
  const T *J, *r;
  T *g, *H;
  int64_t s0, s1;
  std::atomic<int64_t>* pending;
};

static void samples(void* data) {
  const Args& a = *(const Args*)data;
  for (int64_t s = a.s0; s < a.s1; ++s) {
    const T *J = a.J + s * m * n, *r = a.r + s * m;
    T g[n] = {}, H[n * n] = {};
    for (int64_t k = 0; k < m; ++k) {
      const T* row = J + k * n;
      for (int64_t i = 0; i < n; ++i) {
        g[i] += row[i] * r[k];
        for (int64_t j = 0; j < n; ++j) H[i * n + j] += row[i] * row[j];
      }
    }
    for (int64_t i = 0; i < n; ++i) a.g[s * n + i] = g[i];
    for (int64_t i = 0; i < n * n; ++i) a.H[s * n * n + i] = H[i];
  }
  if (a.pending) a.pending->fetch_sub(1);
}

extern "C" XLA_FFI_Error* lietorch_cartan_gauss_newton(XLA_FFI_CallFrame* cf) {
  if (!ffi_execute(cf)) return nullptr;
  const int64_t S = ffi_batch(cf, 0, 2);
  ffi_split<Args>(cf, samples, S, ffi_threads(cf, S / 4096),  // threads for large batches
                  [&](int64_t s0, int64_t s1, std::atomic<int64_t>* pending) {
    return Args{ffi_arg<T>(cf, 0), ffi_arg<T>(cf, 1), ffi_ret<T>(cf, 0), ffi_ret<T>(cf, 1),
                s0, s1, pending};
  });
  return nullptr;
}
"""

MAX_ROWS = 12  # residuals with more rows take XLA's full-precision products


def _xla_products(J, r):
    if J.shape[-2] <= MAX_ROWS:
        return (small.unrolled_matmul(r[..., None, :], J)[..., 0, :],
                small.unrolled_matmul(small.transpose(J), J))
    return small.matvec(small.transpose(J), r), small.full_matmul(small.transpose(J), J)


@functools.cache
def _target(dtype: np.dtype, m: int, n: int) -> str:
    from lietorch_cartan.dynamics._fast import native
    from lietorch_cartan.dynamics._fast.codegen import fill_template

    source = fill_template(_SOURCE, dtype, M=m, N=n)
    return native.register(source, "lietorch_cartan_gauss_newton", "gauss_newton")


@jax.custom_jvp
def _native_products(J, r):
    m, n = J.shape[-2:]
    shapes = [jax.ShapeDtypeStruct(J.shape[:-2] + s, J.dtype) for s in ((n,), (n, n))]
    call = jax.ffi.ffi_call(_target(np.dtype(J.dtype), m, n), shapes,
                            vmap_method="broadcast_all")
    return tuple(call(J, r))


_native_products.defjvp(lambda primals, tangents: jax.jvp(_xla_products, primals, tangents))


def products(J, r):
    """(Jᵀr (..., n), JᵀJ (..., n, n)) of J (..., m, n), r (..., m): the native kernel on
    the CPU with a C++ compiler for float32/64 and at most MAX_ROWS rows, else XLA."""
    from lietorch_cartan.dynamics._fast import native

    if (jax.default_backend() == "cpu" and native.available() and J.shape[-2] <= MAX_ROWS
            and J.dtype in (jnp.float32, jnp.float64) and J.dtype == r.dtype):
        return _native_products(J, r)
    return _xla_products(J, r)
