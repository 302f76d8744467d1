"""The DDP's forward pass (the feedback rollout of one line-search step) as one native
(C++) kernel on the CPU.

XLA:CPU runs the pass's scan a step at a time, each step a handful of small operations
around the forward-dynamics kernel (~3 µs a step for the Kinova); this kernel runs the whole
recursion of `lietorch_cartan.optim.ddp._forward` in one call: per step k, from the carry
x (x₀ first),

    x̂ₖ = x − (1 − α) f̄ₖ,   ûₖ = clip(ūₖ − α kₖ − Kₖ (x̂ₖ ⊖ x̄ₖ), lb, ub),
    q̈ = FD(q̂ₖ, q̂̇ₖ, ûₖ),   q̇⁺ = q̂̇ₖ + q̈·dt,   q⁺ = q̂ₖ + dt·q̇⁺,   x ← (q⁺, q̇⁺),

with FD the native forward-dynamics kernel's own code (`dynamics._fast.codegen`): the
problems of a vmapped batch in the lanes of 32-byte vectors (4 float64 / 8 float32 at a
time, the groups split over XLA's thread pool), the rest one at a time on scalars (the
latency of one problem: the Kinova's pass 0.08 ms for T = 100 against 0.27 ms in the 8-lane
vectors of the batch kernels, 2026-12-24, 2-core AVX2 EPYC), ⊖ wrapping continuous joints' angles as
`._dynamics.difference`. The integration and the feedback are compiled without contracted
multiply-adds, as XLA evaluates them. Fixed-base models with semi-implicit Euler only
(`available`); first order only: the solvers' loops are not differentiated.
"""

from __future__ import annotations

import functools
import math

import jax
import jax.numpy as jnp
import numpy as np

_SOURCE = r"""// lietorch_cartan.optim._forward: the DDP's feedback rollout
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <thread>
#include "xla/ffi/api/c_api.h"
@FFI@
namespace wide {
@WIDE@
}
namespace narrow {
@NARROW@
}
typedef @T@ T;
constexpr int64_t nv = @NV@, nx = 2 * nv;
constexpr bool circle[nv] = {@CIRCLE@};  // continuous joints: angle differences wrapped
const T dt = @DT@;
const T two_pi = @TWOPI@;

struct Args {
  const T *x0, *xs, *us, *k, *K, *f, *alpha, *lo, *hi;
  T *xh, *uh, *nxt;
  int64_t H, P, g0, g1;
  std::atomic<int64_t>* pending;
};

// Problems in groups of `wide::W`, one per vector lane; the rest (fewer than wide::W) one at a
// time on the one-lane block (3.3× less latency than an 8-lane block for the Kinova's one
// problem, 2026-12-24, AVX2).
template <int W, void (*block)(const T*, const T*, const T*, T*, int64_t, int64_t)>
__attribute__((optimize("fp-contract=off"))) static void group(const Args& a, int64_t p0) {
  const int64_t H = a.H;
  alignas(64) T q[nv * W], qd[nv * W], tau[nv * W], qdd[nv * W];
  T x[W][nx], xh[nx], dx[nx];
  for (int l = 0; l < W; ++l)
    for (int64_t i = 0; i < nx; ++i) x[l][i] = a.x0[(p0 + l) * nx + i];
  for (int64_t t = 0; t < H; ++t) {
    for (int l = 0; l < W; ++l) {
      const int64_t p = p0 + l, n = p * H + t;
      const T al = a.alpha[p];
      const T* xbar = a.xs + (p * (H + 1) + t) * nx;
      for (int64_t i = 0; i < nx; ++i) {
        xh[i] = x[l][i] - (T(1) - al) * a.f[n * nx + i];
        T d = xh[i] - xbar[i];
        if (i < nv && circle[i]) d = d - two_pi * std::nearbyint(d / two_pi);
        dx[i] = d;
      }
      for (int64_t r = 0; r < nv; ++r) {
        const T* Kr = a.K + (n * nv + r) * nx;
        T s = 0;
        for (int64_t c = 0; c < nx; ++c) s += Kr[c] * dx[c];
        const T u = (a.us[n * nv + r] - al * a.k[n * nv + r]) - s;
        tau[r * W + l] = a.uh[n * nv + r] =
            std::min(std::max(u, a.lo[p * nv + r]), a.hi[p * nv + r]);
      }
      for (int64_t i = 0; i < nv; ++i) { q[i * W + l] = xh[i]; qd[i * W + l] = xh[nv + i]; }
      for (int64_t i = 0; i < nx; ++i) a.xh[n * nx + i] = xh[i];
    }
    block(q, qd, tau, qdd, W, 0);
    for (int l = 0; l < W; ++l) {
      T* nxt = a.nxt + ((p0 + l) * H + t) * nx;
      for (int64_t i = 0; i < nv; ++i) {
        const T v = qd[i * W + l] + qdd[i * W + l] * dt;
        x[l][nv + i] = nxt[nv + i] = v;
        x[l][i] = nxt[i] = q[i * W + l] + dt * v;
      }
    }
  }
}

static void groups(void* data) {
  const Args& a = *(const Args*)data;
  for (int64_t g = a.g0; g < a.g1; ++g) group<wide::W, wide::block>(a, g * wide::W);
  if (a.g1 * wide::W == a.P - a.P % wide::W)  // the last part takes the rest
    for (int64_t p = a.P - a.P % wide::W; p < a.P; ++p) group<1, narrow::block>(a, p);
  if (a.pending) a.pending->fetch_sub(1);
}

static const T* arg(XLA_FFI_CallFrame* cf, int k) { return ffi_arg<T>(cf, k); }
static T* ret(XLA_FFI_CallFrame* cf, int k) { return ffi_ret<T>(cf, k); }

extern "C" XLA_FFI_Error* lietorch_cartan_forward_pass(XLA_FFI_CallFrame* cf) {
  if (!ffi_execute(cf)) return nullptr;
  const XLA_FFI_Buffer* xs = (const XLA_FFI_Buffer*)cf->args.args[1];  // (..., T + 1, nx)
  const int64_t H = xs->dims[xs->rank - 2] - 1, P = ffi_batch(cf, 1, 2);
  const int64_t G = P / wide::W;  // full groups; the rest goes with the last part
  ffi_split<Args>(cf, groups, G, ffi_threads(cf, G), [&](int64_t g0, int64_t g1,
                                                        std::atomic<int64_t>* pending) {
    return Args{arg(cf, 0), arg(cf, 1), arg(cf, 2), arg(cf, 3), arg(cf, 4), arg(cf, 5),
                arg(cf, 6), arg(cf, 7), arg(cf, 8), ret(cf, 0), ret(cf, 1), ret(cf, 2),
                H, P, g0, g1, pending};
  });
  return nullptr;
}
"""


def available(problem, dtype) -> bool:
    """Whether the native pass runs ``problem`` here: the CPU backend, a C++ compiler,
    float32/64, semi-implicit Euler, and a fixed-base model with concrete parameters (the
    kernels' own conditions, `dynamics.forward_dynamics` with impl="native")."""
    from lietorch_cartan.dynamics import api
    from lietorch_cartan.dynamics._fast import native

    model = problem.model
    return (jax.default_backend() == "cpu" and native.available()
            and np.dtype(dtype) in (np.float32, np.float64)
            and problem.integrator == "semi_implicit_euler"
            and not api._floating(model) and not api._traced(model)
            and model.nq == model.nv)


@functools.cache
def _target(problem, dtype: np.dtype) -> str:
    from lietorch_cartan.dynamics._fast import native
    from lietorch_cartan.dynamics._fast.codegen import Emitter, block_source, fill_template
    from lietorch_cartan.dynamics._fast.engine import engine_for
    from lietorch_cartan.dynamics._fast.functions import forward_dynamics_program

    model = problem.model
    tree = engine_for(model, problem.gravity, "native").tree
    if tree.n != model.nv:
        raise AssertionError(f"the kernel tree has {tree.n} bodies for nv = {model.nv}")
    program = forward_dynamics_program(problem.gravity)
    wide, _, in_rows, out_rows = block_source(program, tree, dtype, lanes=32 // dtype.itemsize)
    narrow = block_source(program, tree, dtype, lanes=1)[0]
    assert in_rows == [model.nv] * 3 and out_rows == [model.nv], (in_rows, out_rows)
    types = np.asarray(model.topology.joint_types)
    lit = Emitter(dtype).lit
    circle = ", ".join("true" if t == "continuous" else "false" for t in types)
    source = fill_template(_SOURCE, dtype, WIDE=wide, NARROW=narrow, NV=model.nv,
                           DT=lit(problem.dt), TWOPI=lit(2 * math.pi), CIRCLE=circle)
    return native.register(source, "lietorch_cartan_forward_pass", "forward_pass")


def forward(problem, x0, xs, us, k, K, gaps, alpha, lo, hi):
    """One problem's pass (`ddp._forward`'s rollout): x0 (nx,), the current trajectory
    xs (T+1, nx), us (T, nu), the gains k (T, nu), K (T, nu, nx), node k's gap f̄ₖ
    (T, nx) (zeros when feasible), the step α (), the box lo, hi (nu,); returns
    (x̂ (T, nx), û (T, nu), F(x̂ₖ, ûₖ) (T, nx)). Vmappable (the problems join the lanes)."""
    T, nx = us.shape[0], xs.shape[1]
    dtype = xs.dtype
    shapes = [jax.ShapeDtypeStruct(s, dtype) for s in ((T, nx), (T, us.shape[1]), (T, nx))]
    call = jax.ffi.ffi_call(_target(problem, np.dtype(dtype)), shapes,
                            vmap_method="broadcast_all")
    return tuple(call(x0, xs, us, k, K, gaps, jnp.asarray(alpha, dtype), lo, hi))


def rollout(problem, x0, us):
    """States (T+1, nx) from x0 (nx,) under us (T, nu) (`._dynamics.rollout`): the pass
    with zero gains and gaps at α = 1, where x̂ₖ and ûₖ are xₖ and uₖ exactly."""
    (T, nu), nx = us.shape, x0.shape[0]
    zeros = jnp.zeros((T + 1, nx), x0.dtype)
    inf = jnp.full(nu, jnp.inf, x0.dtype)
    gains = jnp.zeros((T, nu, nx), x0.dtype)
    nxt = forward(problem, x0, zeros, us, jnp.zeros_like(us), gains, zeros[:-1], 1.0, -inf,
                  inf)[2]
    return jnp.concatenate([x0[None], nxt])
