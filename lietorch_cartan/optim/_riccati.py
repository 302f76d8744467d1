"""The DDP's Riccati backward pass, with or without a control box, as one native (C++) kernel
on the CPU.

XLA:CPU runs the backward scan's small products one operation at a time (~10 µs a node for
the Kinova's 12 × 18 stage matrices, most of it per-operation cost, and more with the box
QP's loops in each node); this kernel runs the same recursion (`lietorch_cartan.optim.ddp`
module docstring, the box QP as `~.ddp.box_qp`: the same projected Newton steps, line search
and stops) in plain loops
over compile-time sizes (one kernel per dtype, nx, nz, step form and box, built at -O3 whatever
``LIETORCH_CARTAN_NATIVE_OPT`` says), the problems of a batch split over XLA's thread pool.
Measured (2-core EPYC, 2026-12-24): the Kinova's pass 0.22 ms for T = 100 against ~1–1.6 ms
for the scan; its reach solve 1.6× faster. Per node, from the carry (V′ₓ, V′ₓₓ, λ′):

    Q_z = ℓ_z + Fᵀ V′ₓ,  Q_zz = ℓ_zz + Fᵀ V′ₓₓ F,  Q_uu = L Lᵀ (Cholesky),
    Y = L⁻¹ [Q_u Q_ux],  [k K] = L⁻ᵀ Y = Q_uu⁻¹ [Q_u Q_ux],
    Vₓ = Qₓ − Q_uxᵀ k = Qₓ − Y_xᵀ Y_u,  Vₓₓ = Qₓₓ − Q_uxᵀ K + μI = Qₓₓ − Y_xᵀ Y_x + μI,
    d₁ = Q_u·k = |Y_u|²,  d₂ = −d₁,
    gaps f̄: Vₓ += Vₓₓ f̄, d₁ −= Vₓ·f̄, d₂ += f̄ᵀVₓₓ f̄;  λ = ℓₓ + Fₓᵀλ′, ∂J/∂u = ℓᵤ + Fᵤᵀλ′

(Vₓₓ from Y is symmetric by construction: its upper triangle, mirrored). For a
semi-implicit Euler step (`lietorch_cartan.optim._dynamics`) the kernel takes the
factors instead of F: F = [S 0] + G P with S = [[I, dt I], [0, I]], G = [dt² I; dt I] and
P = [∂q̈/∂q ∂q̈/∂q̇ M⁻¹] (nv × nz), so Fᵀy = [Sᵀy; 0] + Pᵀ(Gᵀy) and
V′ₓₓF = [V′ₓₓS 0] + (V′ₓₓG) P take products with P's nv rows instead of F's nx = 2nv.
The kernel alone on one core of this EPYC (2026-12-24, T = 100, best of alternating
runs), against the kernel before both: nv = 6 (the Kinova) 166 µs against 222 (181 with Y
alone), nv = 9 (the Panda) 351 against 424 (420). With a box (k = −δ from the QP,
K = Q_ff⁻¹Q_ux on the free rows, Vₓ, Vₓₓ by the general expressions) the reach solves with
a ±30 N·m torque box took 15.9 against 48.8 ms (Kinova) and 41.4 against 148.7 ms (Panda)
on the XLA scan, in-process A/B, the same iterations and costs to 1e-16.

A Q_uu that is not positive definite gives NaN (as XLA's Cholesky), which the caller reads
as a failed pass. First order only: the pass is not differentiated (the solvers' loops
are not), and ``jax.vmap`` adds problems to the kernel's batch.
"""

from __future__ import annotations

import functools

import jax
import numpy as np

_SOURCE = r"""// lietorch_cartan.optim._riccati: the DDP backward pass without a box
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <thread>
#include "xla/ffi/api/c_api.h"
@FFI@
#pragma GCC optimize("O3")  // vectorise the loops below whatever the build's -O level
typedef @T@ T;
constexpr int64_t nx = @NX@, nz = @NZ@, nu = nz - nx, w = 1 + nx;  // this kernel's sizes
// euler: the step is semi-implicit Euler (nu = nv = nx / 2), F = [S 0] + G P with
// S = [[I, dt I], [0, I]], G = [dt² I; dt I] and P = [∂q̈/∂q ∂q̈/∂q̇ M⁻¹] (nv, nz)
constexpr bool euler = @EULER@;
constexpr int64_t nv = nx / 2;
// box: the controls' box lo ≤ u + δu ≤ hi, δu from the box QP (ddp.box_qp's projected Newton)
constexpr bool box = @BOX@;

struct Args {
  const T *fx, *fu, *aq, *av, *minv, *dt;  // (Fₓ, Fᵤ), or with euler (∂q̈/∂q, ∂q̈/∂q̇, M⁻¹, dt)
  const T *lx, *lu, *lxx, *lux, *luu, *Vx_T, *Vxx_T, *lam_T, *gap, *reg;
  const T *u, *lo, *hi;  // with box: the controls (T, nu) and the box (nu,)
  T *k, *K, *d1, *d2, *grad, *Vxx_f;
  int64_t T_, p0, p1;
  std::atomic<int64_t>* pending;
};

// L Lᵀ = H (nu × nu, row stride ld) with the rows and columns off ``free`` replaced by the
// identity's (L lower, the pivots' reciprocals in inv); a non-positive pivot gives NaN
static void cholesky_free(const T* H, int64_t ld, const bool* free, T* L, T* inv) {
  for (int64_t r = 0; r < nu; ++r)
    for (int64_t c = 0; c <= r; ++c) {
      T s = free[r] && free[c] ? H[r * ld + c] : T(r == c);
      for (int64_t m = 0; m < c; ++m) s -= L[r * nu + m] * L[c * nu + m];
      if (r == c) inv[r] = T(1) / std::sqrt(s);
      L[r * nu + c] = r == c ? std::sqrt(s) : s * inv[c];
    }
}

// X (nu rows, row stride ld) ← L⁻¹ X on its columns c0 … c1 − 1
static void lower_solve(const T* L, const T* inv, T* X, int64_t ld, int64_t c0, int64_t c1) {
  for (int64_t r = 0; r < nu; ++r) {
    for (int64_t m = 0; m < r; ++m)
      for (int64_t c = c0; c < c1; ++c) X[r * ld + c] -= L[r * nu + m] * X[m * ld + c];
    for (int64_t c = c0; c < c1; ++c) X[r * ld + c] *= inv[r];
  }
}

// X ← L⁻ᵀ X, as lower_solve
static void upper_solve(const T* L, const T* inv, T* X, int64_t ld, int64_t c0, int64_t c1) {
  for (int64_t r = nu - 1; r >= 0; --r) {
    for (int64_t m = r + 1; m < nu; ++m)
      for (int64_t c = c0; c < c1; ++c) X[r * ld + c] -= L[m * nu + r] * X[m * ld + c];
    for (int64_t c = c0; c < c1; ++c) X[r * ld + c] *= inv[r];
  }
}

// The box QP min ½δᵀHδ + gᵀδ, lb ≤ δ ≤ ub by projected Newton exactly as ddp.box_qp (at most
// 50 steps, Armijo 0.1 with halving to 1e-10, stopped when |g_free|² ≤ 1e-20 |g|²): δ and
// the final free set (strictly inside the box, not clamped by the gradient); L, inv the
// Cholesky factor of H on it
static void box_qp(const T* H, const T* g, const T* lb, const T* ub, T* d, bool* free, T* L,
                   T* inv) {
  T grad[nu], step[nu], trial[nu], gg = 0;
  auto clip = [&](int64_t r, T x) { return std::min(std::max(x, lb[r]), ub[r]); };
  auto model = [&](const T* x) {  // ½xᵀHx + gᵀx
    T s = 0;
    for (int64_t r = 0; r < nu; ++r) {
      T hx = 0;
      for (int64_t c = 0; c < nu; ++c) hx += H[r * nu + c] * x[c];
      s += T(0.5) * x[r] * hx + g[r] * x[r];
    }
    return s;
  };
  auto reduced = [&]() {  // the gradient at d, the free set and H's factor on it
    for (int64_t r = 0; r < nu; ++r) {
      T s = g[r];
      for (int64_t c = 0; c < nu; ++c) s += H[r * nu + c] * d[c];
      grad[r] = s;
      free[r] = !((d[r] <= lb[r] && s > 0) || (d[r] >= ub[r] && s < 0));
    }
    cholesky_free(H, nu, free, L, inv);
  };
  for (int64_t r = 0; r < nu; ++r) { gg += g[r] * g[r]; d[r] = clip(r, T(0)); }
  for (int it = 0; it < 50; ++it) {
    reduced();
    T gf2 = 0;
    for (int64_t r = 0; r < nu; ++r) { step[r] = free[r] ? grad[r] : T(0); gf2 += step[r] * step[r]; }
    lower_solve(L, inv, step, 1, 0, 1);
    upper_solve(L, inv, step, 1, 0, 1);
    const T f0 = model(d);
    T a = T(0.5);
    for (int64_t r = 0; r < nu; ++r) trial[r] = clip(r, d[r] - step[r]);
    for (;;) {
      T slope = 0;
      for (int64_t r = 0; r < nu; ++r) slope += grad[r] * (trial[r] - d[r]);
      if (!(a > T(1e-10) && model(trial) > f0 + T(0.1) * slope)) break;
      for (int64_t r = 0; r < nu; ++r) trial[r] = clip(r, d[r] - a * step[r]);
      a *= T(0.5);
    }
    const bool small = gf2 <= T(1e-20) * gg;
    if (!small) for (int64_t r = 0; r < nu; ++r) d[r] = trial[r];
    if (small || a <= T(1e-10)) break;
  }
  reduced();
  for (int64_t r = 0; r < nu; ++r) free[r] = free[r] && d[r] > lb[r] && d[r] < ub[r];
  cholesky_free(H, nu, free, L, inv);
}

static void problems(void* data) {
  const Args& a = *(const Args*)data;
  const int64_t H = a.T_;
  // on the stack: ≤ 0.6 MB in double at the largest nz this kernel takes (MAX_NZ in Python)
  T Vx[nx], Vxx[nx * nx], lam[nx], VF[nx * nz], Qz[nz], g2[nz], Qzz[nz * nz],
      L[nu * nu], X[nu * w], F[nx * nz], P[nv * nz], W[nx * nv], R[nv * nz], gv[nv], gl[nv], inv[nu];
  for (int64_t p = a.p0; p < a.p1; ++p) {
    const T mu = a.reg[p], dt = euler ? a.dt[p] : T(0), dt2 = dt * dt;
    for (int64_t i = 0; i < nx; ++i) { Vx[i] = a.Vx_T[p * nx + i]; lam[i] = a.lam_T[p * nx + i]; }
    for (int64_t i = 0; i < nx * nx; ++i) Vxx[i] = a.Vxx_T[p * nx * nx + i];
    for (int64_t t = H - 1; t >= 0; --t) {
      const int64_t n = p * H + t;
      // the stage model on z = (x, u): F = [Fₓ Fᵤ] (or P), ℓ_z = (ℓₓ, ℓᵤ), ℓ_zz + μ on uu
      const T* lux = a.lux + n * nu * nx;
      if constexpr (euler) {
        const T *aq = a.aq + n * nv * nv, *av = a.av + n * nv * nv, *minv = a.minv + n * nv * nv;
        for (int64_t i = 0; i < nv; ++i)
          for (int64_t j = 0; j < nv; ++j) {
            P[i * nz + j] = aq[i * nv + j];
            P[i * nz + nv + j] = av[i * nv + j];
            P[i * nz + nx + j] = minv[i * nv + j];
          }
      } else {
        const T *fx = a.fx + n * nx * nx, *fu = a.fu + n * nx * nu;
        for (int64_t i = 0; i < nx; ++i) {
          for (int64_t j = 0; j < nx; ++j) F[i * nz + j] = fx[i * nx + j];
          for (int64_t j = 0; j < nu; ++j) F[i * nz + nx + j] = fu[i * nu + j];
        }
      }
      for (int64_t j = 0; j < nx; ++j) Qz[j] = a.lx[n * nx + j];
      for (int64_t j = 0; j < nu; ++j) Qz[nx + j] = a.lu[n * nu + j];
      for (int64_t r = 0; r < nx; ++r) {
        for (int64_t c = 0; c < nx; ++c) Qzz[r * nz + c] = a.lxx[(n * nx + r) * nx + c];
        for (int64_t c = 0; c < nu; ++c) Qzz[r * nz + nx + c] = lux[c * nx + r];
      }
      for (int64_t r = 0; r < nu; ++r)
        for (int64_t c = 0; c < nu; ++c)
          Qzz[(nx + r) * nz + nx + c] = a.luu[(n * nu + r) * nu + c] + (r == c ? mu : T(0));
      const T* f = a.gap + n * nx;
      // Q_z += Fᵀ V′ₓ, g2 = Fᵀ λ′, VF = V′ₓₓ F, then Q_zz += Fᵀ VF on and above the diagonal
      // (ℓ_zz and V′ₓₓ are symmetric), mirrored. With euler Fᵀy = [Sᵀy; 0] + Pᵀ(Gᵀy) and
      // V′ₓₓF = [V′ₓₓS 0] + (V′ₓₓG) P: products with P (nv rows) instead of F (nx rows)
      if constexpr (euler) {
        for (int64_t m = 0; m < nv; ++m) {
          gv[m] = dt2 * Vx[m] + dt * Vx[nv + m];
          gl[m] = dt2 * lam[m] + dt * lam[nv + m];
        }
        for (int64_t j = 0; j < nv; ++j) {
          Qz[j] += Vx[j];
          Qz[nv + j] += dt * Vx[j] + Vx[nv + j];
          g2[j] = lam[j];
          g2[nv + j] = dt * lam[j] + lam[nv + j];
          g2[nx + j] = 0;
        }
        for (int64_t m = 0; m < nv; ++m)
          for (int64_t j = 0; j < nz; ++j) {
            Qz[j] += P[m * nz + j] * gv[m];
            g2[j] += P[m * nz + j] * gl[m];
          }
        for (int64_t i = 0; i < nx; ++i)
          for (int64_t m = 0; m < nv; ++m)
            W[i * nv + m] = dt2 * Vxx[i * nx + m] + dt * Vxx[i * nx + nv + m];
        for (int64_t i = 0; i < nx; ++i) {
          T* row = &VF[i * nz];
          for (int64_t c = 0; c < nv; ++c) {
            row[c] = Vxx[i * nx + c];
            row[nv + c] = dt * Vxx[i * nx + c] + Vxx[i * nx + nv + c];
            row[nx + c] = 0;
          }
          for (int64_t m = 0; m < nv; ++m) {
            const T v = W[i * nv + m];
            for (int64_t j = 0; j < nz; ++j) row[j] += v * P[m * nz + j];
          }
        }
        for (int64_t m = 0; m < nv; ++m)  // R = Gᵀ VF
          for (int64_t c = 0; c < nz; ++c)
            R[m * nz + c] = dt2 * VF[m * nz + c] + dt * VF[(nv + m) * nz + c];
        for (int64_t r = 0; r < nv; ++r) {  // [Sᵀ 0]ᵀ VF
          for (int64_t c = r; c < nz; ++c) Qzz[r * nz + c] += VF[r * nz + c];
          for (int64_t c = nv + r; c < nz; ++c)
            Qzz[(nv + r) * nz + c] += dt * VF[r * nz + c] + VF[(nv + r) * nz + c];
        }
        for (int64_t m = 0; m < nv; ++m)  // Pᵀ R
          for (int64_t r = 0; r < nz; ++r) {
            const T v = P[m * nz + r];
            for (int64_t c = r; c < nz; ++c) Qzz[r * nz + c] += v * R[m * nz + c];
          }
      } else {
        for (int64_t j = 0; j < nz; ++j) g2[j] = 0;
        for (int64_t i = 0; i < nx; ++i)
          for (int64_t j = 0; j < nz; ++j) {
            Qz[j] += F[i * nz + j] * Vx[i];
            g2[j] += F[i * nz + j] * lam[i];
          }
        for (int64_t i = 0; i < nx; ++i) {
          T* row = &VF[i * nz];
          for (int64_t j = 0; j < nz; ++j) row[j] = 0;
          for (int64_t m = 0; m < nx; ++m) {
            const T v = Vxx[i * nx + m];
            for (int64_t j = 0; j < nz; ++j) row[j] += v * F[m * nz + j];
          }
        }
        for (int64_t i = 0; i < nx; ++i)
          for (int64_t r = 0; r < nz; ++r) {
            const T v = F[i * nz + r];
            for (int64_t c = r; c < nz; ++c) Qzz[r * nz + c] += v * VF[i * nz + c];
          }
      }
      for (int64_t r = 1; r < nz; ++r)
        for (int64_t c = 0; c < r; ++c) Qzz[r * nz + c] = Qzz[c * nz + r];
      T d1 = 0, d2 = 0;
      for (int64_t i = 0; i < nx; ++i) lam[i] = a.lx[n * nx + i] + g2[i];
      if constexpr (box) {
        // δu from the box QP (H = Q_uu + μI): k = −δ, K = Q_ff⁻¹Q_ux on the free rows, 0 on
        // the clamped ones; Vₓ = Qₓ − KᵀQ_u − Q_uxᵀk + KᵀQ_uu k,
        // Vₓₓ = sym(Qₓₓ − KᵀQ_ux − Q_uxᵀK + KᵀQ_uuK) + μI, d₁ = Q_u·k, d₂ = −kᵀQ_uu k
        T H[nu * nu], lb[nu], ub[nu], dl[nu], Hk[nu], HK[nu * nx];
        bool free[nu];
        for (int64_t r = 0; r < nu; ++r) {
          lb[r] = a.lo[p * nu + r] - a.u[n * nu + r];
          ub[r] = a.hi[p * nu + r] - a.u[n * nu + r];
          for (int64_t c = 0; c < nu; ++c) H[r * nu + c] = Qzz[(nx + r) * nz + nx + c];
        }
        box_qp(H, &Qz[nx], lb, ub, dl, free, L, inv);
        for (int64_t r = 0; r < nu; ++r) {
          X[r * w] = -dl[r];
          for (int64_t c = 0; c < nx; ++c)
            X[r * w + 1 + c] = free[r] ? Qzz[(nx + r) * nz + c] : T(0);
        }
        lower_solve(L, inv, X, w, 1, w);
        upper_solve(L, inv, X, w, 1, w);
        for (int64_t r = 0; r < nu; ++r) {
          T s = 0;
          for (int64_t c = 0; c < nu; ++c) s += H[r * nu + c] * X[c * w];
          Hk[r] = s;
          d1 += Qz[nx + r] * X[r * w];
          d2 -= X[r * w] * s;
          for (int64_t j = 0; j < nx; ++j) {
            T t = 0;
            for (int64_t c = 0; c < nu; ++c) t += H[r * nu + c] * X[c * w + 1 + j];
            HK[r * nx + j] = t;
          }
        }
        for (int64_t i = 0; i < nx; ++i) {
          Vx[i] = Qz[i];
          for (int64_t j = 0; j < nx; ++j) Vxx[i * nx + j] = Qzz[i * nz + j];
        }
        for (int64_t r = 0; r < nu; ++r) {
          const T *qux = &Qzz[(nx + r) * nz], *K = &X[r * w + 1], k = X[r * w];
          for (int64_t i = 0; i < nx; ++i) {
            Vx[i] -= K[i] * Qz[nx + r] + qux[i] * k - K[i] * Hk[r];
            for (int64_t j = 0; j < nx; ++j)
              Vxx[i * nx + j] -= K[i] * qux[j] + qux[i] * K[j] - K[i] * HK[r * nx + j];
          }
        }
        for (int64_t i = 0; i < nx; ++i) {
          for (int64_t j = 0; j < i; ++j) {
            const T v = T(0.5) * (Vxx[i * nx + j] + Vxx[j * nx + i]);
            Vxx[i * nx + j] = Vxx[j * nx + i] = v;
          }
          Vxx[i * nx + i] += mu;
        }
      } else {
        // Q_uu = L Lᵀ; Y = L⁻¹ [Q_u Q_ux], then X = [k K] = L⁻ᵀ Y = Q_uu⁻¹ [Q_u Q_ux]
        bool all[nu];
        for (int64_t r = 0; r < nu; ++r) all[r] = true;
        cholesky_free(&Qzz[nx * nz + nx], nz, all, L, inv);
        for (int64_t r = 0; r < nu; ++r) {
          X[r * w] = Qz[nx + r];
          for (int64_t c = 0; c < nx; ++c) X[r * w + 1 + c] = Qzz[(nx + r) * nz + c];
        }
        lower_solve(L, inv, X, w, 0, w);
        // from Y: d₁ = Q_u·k = |Y_u|², Vₓ = Qₓ − Q_uxᵀk = Qₓ − Y_xᵀY_u, Vₓₓ = Qₓₓ − Y_xᵀY_x + μI
        // (symmetric: its upper triangle, mirrored); V′ₓ and λ′ are consumed, updated in place
        for (int64_t r = 0; r < nu; ++r) d1 += X[r * w] * X[r * w];
        d2 = -d1;
        for (int64_t i = 0; i < nx; ++i) {
          Vx[i] = Qz[i];
          for (int64_t j = i; j < nx; ++j) Vxx[i * nx + j] = Qzz[i * nz + j];
        }
        for (int64_t r = 0; r < nu; ++r) {
          const T* y = &X[r * w + 1];
          for (int64_t i = 0; i < nx; ++i) {
            Vx[i] -= y[i] * X[r * w];
            for (int64_t j = i; j < nx; ++j) Vxx[i * nx + j] -= y[i] * y[j];
          }
        }
        for (int64_t i = 0; i < nx; ++i) {
          Vxx[i * nx + i] += mu;
          for (int64_t j = 0; j < i; ++j) Vxx[i * nx + j] = Vxx[j * nx + i];
        }
        upper_solve(L, inv, X, w, 0, w);
      }
      T dv = 0, fVf = 0;
      T* Vxx_f = a.Vxx_f + n * nx;
      for (int64_t i = 0; i < nx; ++i) {
        T s = 0;
        for (int64_t j = 0; j < nx; ++j) s += Vxx[i * nx + j] * f[j];
        Vxx_f[i] = s;
        Vx[i] += s;
      }
      for (int64_t i = 0; i < nx; ++i) { dv += Vx[i] * f[i]; fVf += f[i] * Vxx_f[i]; }
      a.d1[n] = d1 - dv;
      a.d2[n] = d2 + fVf;
      for (int64_t r = 0; r < nu; ++r) {
        a.k[n * nu + r] = X[r * w];
        a.grad[n * nu + r] = a.lu[n * nu + r] + g2[nx + r];
        for (int64_t c = 0; c < nx; ++c) a.K[(n * nu + r) * nx + c] = X[r * w + 1 + c];
      }
    }
  }
  if (a.pending) a.pending->fetch_sub(1);
}

static const T* arg(XLA_FFI_CallFrame* cf, int k) { return ffi_arg<T>(cf, k); }
static T* ret(XLA_FFI_CallFrame* cf, int k) { return ffi_ret<T>(cf, k); }

extern "C" XLA_FFI_Error* lietorch_cartan_riccati(XLA_FFI_CallFrame* cf) {
  if (!ffi_execute(cf)) return nullptr;
  const XLA_FFI_Buffer* fx = (const XLA_FFI_Buffer*)cf->args.args[0];  // (..., T, nx or nv, ·)
  const int64_t H = fx->dims[fx->rank - 3], B = ffi_batch(cf, 0, 3);
  constexpr int o = euler ? 4 : 2;  // the dynamics' arguments come first
  ffi_split<Args>(cf, problems, B, ffi_threads(cf, B), [&](int64_t p0, int64_t p1,
                                                          std::atomic<int64_t>* pending) {
    const T* none = nullptr;
    return Args{euler ? none : arg(cf, 0), euler ? none : arg(cf, 1),
                euler ? arg(cf, 0) : none, euler ? arg(cf, 1) : none,
                euler ? arg(cf, 2) : none, euler ? arg(cf, 3) : none,
                arg(cf, o), arg(cf, o + 1), arg(cf, o + 2), arg(cf, o + 3), arg(cf, o + 4),
                arg(cf, o + 5), arg(cf, o + 6), arg(cf, o + 7), arg(cf, o + 8), arg(cf, o + 9),
                box ? arg(cf, o + 10) : none, box ? arg(cf, o + 11) : none,
                box ? arg(cf, o + 12) : none, ret(cf, 0), ret(cf, 1), ret(cf, 2), ret(cf, 3), ret(cf, 4), ret(cf, 5), H, p0,
                p1, pending};
  });
  return nullptr;
}
"""


MAX_NZ = 128  # nx + nu (a 38-joint humanoid: 114): the kernel's scratch lives on its thread's stack


def available(dtype, nz: int) -> bool:
    """Whether the native pass runs here: the CPU backend, a C++ compiler, float32/64 and
    at most MAX_NZ state and control coordinates together."""
    from lietorch_cartan.dynamics._fast import native

    return (jax.default_backend() == "cpu" and native.available() and nz <= MAX_NZ
            and np.dtype(dtype) in (np.float32, np.float64))


@functools.cache
def _target(dtype: np.dtype, nx: int, nz: int, euler: bool, box: bool) -> str:
    from lietorch_cartan.dynamics._fast import native
    from lietorch_cartan.dynamics._fast.codegen import fill_template

    source = fill_template(_SOURCE, dtype, NX=nx, NZ=nz, EULER=str(euler).lower(),
                           BOX=str(box).lower())
    return native.register(source, "lietorch_cartan_riccati", "riccati")


def backward(step, lx, lu, lxx, lux, luu, Vx_T, Vxx_T, lam_T, gaps, reg, box=None):
    """One problem's pass: ``step`` the step Jacobians (Fₓ (T, nx, nx), Fᵤ (T, nx, nu)),
    or for a semi-implicit Euler step of size dt () its factors (∂q̈/∂q, ∂q̈/∂q̇, M⁻¹)
    (each (T, nv, nv), nu = nv, `lietorch_cartan.optim._dynamics`) and dt, the products
    then taken with them (half the multiply-adds); the stage costs' ℓₓ (T, nx),
    ℓᵤ (T, nu), ℓₓₓ (T, nx, nx), ℓᵤₓ (T, nu, nx), ℓᵤᵤ (T, nu, nu) (symmetric; the kernel
    reads ℓ_zz on and above the diagonal), the terminal V′ₓ (nx,) (at the rolled-out
    state), V′ₓₓ + μI (nx, nx) and λ_T = ℓ_T,x (nx,), node k's gap f̄ₖ (T, nx) (zeros when
    feasible), μ () (added to Q_uu here), ``box`` None or (u (T, nu), lo (nu,), hi (nu,)):
    δu from the box QP on lo − uₖ ≤ δu ≤ hi − uₖ (`~.ddp.box_qp`); returns (k (T, nu),
    K (T, nu, nx), d₁ (T,), d₂ (T,), ∂J/∂u (T, nu), Vₓₓf̄ (T, nx)).
    """
    T, nu = lu.shape
    nx = lx.shape[1]
    dtype = lx.dtype
    euler = len(step) == 4
    if euler:
        step = (*step[:3], jax.numpy.asarray(step[3], dtype))
    shapes = [jax.ShapeDtypeStruct(s, dtype) for s in
              ((T, nu), (T, nu, nx), (T,), (T,), (T, nu), (T, nx))]
    call = jax.ffi.ffi_call(_target(np.dtype(dtype), nx, nx + nu, euler, box is not None),
                            shapes, vmap_method="broadcast_all")
    return tuple(call(*step, lx, lu, lxx, lux, luu, Vx_T, Vxx_T, lam_T, gaps,
                      reg.astype(dtype), *(() if box is None else box)))
