# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # Interpolating keyframes with curves of stationary acceleration
#
# Selig's curves of stationary acceleration in SE(3) satisfy V⃛ + [V̈, V] = 0 with
# V = Ġ G⁻¹ the spatial velocity. `lietorch_cartan.curves.spline` joins keyframes by pieces
# of such curves with V and V̇ continuous (so G is C²); `solve_bvp` solves the two-point
# problem with given end velocities. Here: three keyframes, a natural spline, its frames, and
# the cubic Hermite in SO(3) × ℝ³ through the same poses for comparison.

# %%
import os

import jax

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402
import matplotlib  # noqa: E402

if os.environ.get("MPLBACKEND") is None:
    matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from lietorch_cartan.curves.interpolation import hermite_so3xr3, spline  # noqa: E402
from lietorch_cartan.groups import SE3  # noqa: E402

N_SAMPLES = int(os.environ.get("CURVES_NOTEBOOK_SAMPLES", "41"))

# %% [markdown]
# Three keyframes (rotation vector, translation) at t = 0, 1, 2.

# %%
keyframes = SE3.exp(jnp.array([[0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                               [0.6, -0.3, 0.8, 1.2, 0.8, 0.3],
                               [1.2, 0.4, 1.5, 2.0, -0.2, 0.9]]))
times = jnp.array([0.0, 1.0, 2.0])
s = jax.jit(spline)(keyframes, times)
print("converged:", bool(s.converged), " max residual:", float(jnp.abs(s.residual).max()))

# %% [markdown]
# Sample the spline (vmap over t) and check it passes through the keyframes.

# %%
ts = jnp.linspace(0.0, 2.0, N_SAMPLES)
G, V, dV, ddV = jax.jit(jax.vmap(s))(ts)
at_knots = jax.jit(jax.vmap(s))(times)[0]
keyframe_error = float(jnp.abs((at_knots @ keyframes.inverse()).log()).max())
print("keyframe error:", keyframe_error)
assert bool(s.converged) and keyframe_error < 1e-10

# %% [markdown]
# The cubic Hermite in SO(3) × ℝ³ on each segment, with the spline's knot velocities.

# %%
_, Vk, _, _ = jax.vmap(s)(times)
herm = []
for k in range(2):
    tk = ts[(ts >= times[k]) & (ts <= times[k + 1])] - times[k]
    herm.append(hermite_so3xr3(tk, keyframes[k], keyframes[k + 1], Vk[k], Vk[k + 1], 1.0)[0])
herm_p = np.concatenate([np.asarray(h.translation) for h in herm])

# %%
fig = plt.figure(figsize=(7, 6))
ax = fig.add_subplot(projection="3d")
p = np.asarray(G.translation)
R = np.asarray(G.rotation.as_matrix())
ax.plot(*p.T, color="k", lw=1.5, label="stationary-acceleration spline")
ax.plot(*herm_p.T, "--", color="tab:purple", lw=1.0, label="cubic Hermite in SO(3)×ℝ³")
for k in range(0, len(p), max(1, len(p) // 12)):
    for axis, colour in ((0, "tab:red"), (1, "tab:green"), (2, "tab:blue")):
        q = p[k] + 0.25 * R[k, :, axis]
        ax.plot(*zip(p[k], q), color=colour, lw=1.0)
kp = np.asarray(keyframes.translation)
ax.scatter(*kp.T, s=40, color="tab:orange", label="keyframes")
ax.legend(fontsize=8)
ax.set_title("Frames along a C² stationary-acceleration spline")
fig.tight_layout()
out = os.environ.get("CURVES_NOTEBOOK_OUT")
if out:
    fig.savefig(out, dpi=100)
