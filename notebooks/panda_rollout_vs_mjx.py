# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # A Panda rollout next to MJX's and MuJoCo's
#
# The Franka Panda of `example-robot-data` (9 joints: 7 arm joints, 2 finger slides) is loaded
# by the toolkit from its URDF and by MuJoCo from the same file; `groundtruth.ground_truth`
# switches off on MuJoCo's side everything that is not rigid-body dynamics (limits, damping,
# contacts, ...) and sets the same time step, integrator and gravity. The same torque
# sequence is then rolled out by the toolkit (`dynamics.rollout`), by MJX (`mjx.step` with
# `qfrc_applied`) and by MuJoCo C (`mj_step`).

# %%
import os

import jax

jax.config.update("jax_enable_x64", True)

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from lietorch_cartan import groundtruth as G  # noqa: E402
from lietorch_cartan.dynamics.rollout import rollout  # noqa: E402

STEPS = int(os.environ.get("NOTEBOOK_STEPS", 500))
gt = G.ground_truth("panda", dt=1e-3, integrator="semi_implicit_euler")
print(gt.model.joint_names)
print("switched off on MuJoCo's side:", *gt.switched_off, sep="\n  ")

# %% [markdown]
# Random start and torques: gravity compensation at the start plus white noise.

# %%
q0, qd0, tau = G.random_inputs(gt, 1, STEPS, seed=0)
q_tk, qd_tk = rollout(gt.model, q0[0], qd0[0], tau[0], gt.dt, gt.integrator, gt.gravity)
q_mjx, qd_mjx = G.mjx_rollouts(gt, q0, qd0, tau, dtype="float64")
q_c, qd_c = G.mujoco_rollouts(gt, q0, qd0, tau)
t = gt.dt * np.arange(STEPS + 1)
err_mjx = np.abs(np.asarray(q_tk) - q_mjx[0]).max(axis=1)
err_c = np.abs(np.asarray(q_tk) - q_c[0]).max(axis=1)
print(f"max |q_toolkit - q_MJX| = {err_mjx.max():.2e},  max |q_toolkit - q_MuJoCo| = "
      f"{err_c.max():.2e}")

# %%
fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(10, 3.6))
for j in range(7):
    ax0.plot(t, np.asarray(q_tk)[:, j], label=gt.model.joint_names[j].replace("panda_", ""))
    ax0.plot(t[::25], q_mjx[0, ::25, j], "k.", ms=3)
ax0.set_xlabel("t [s]")
ax0.set_ylabel("q [rad]")
ax0.set_title("toolkit (lines) and MJX (dots)")
ax0.legend(fontsize=6, ncol=2)
ax1.semilogy(t[1:], np.maximum(err_mjx[1:], 1e-17), label="vs MJX (float64)")
ax1.semilogy(t[1:], np.maximum(err_c[1:], 1e-17), label="vs MuJoCo C")
ax1.set_xlabel("t [s]")
ax1.set_ylabel("max |Δq|")
ax1.legend()
fig.tight_layout()
fig.savefig(os.environ.get("NOTEBOOK_FIG", "panda_rollout_vs_mjx.png"), dpi=100)
assert err_mjx.max() < 1e-9 and err_c.max() < 1e-9
