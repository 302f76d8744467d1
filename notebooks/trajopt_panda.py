# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # A Panda reach by box-constrained DDP
#
# The Franka Panda of `example-robot-data` (7 arm joints, 2 finger slides) starts at rest in
# its SRDF `default` configuration and moves its `panda_hand_tcp` frame to a pose 20 cm
# away (same orientation) in 0.5 s: Crocoddyl's reach (`optim.reach_problem`: the log of the
# SE(3) pose error, `optim.frame_placement`; state and control regularisation), semi-implicit Euler
# at dt = 10 ms, and Franka's torque limits (87 N·m on joints 1–4, 12 N·m on 5–7; 20 N on
# the fingers) as the box, which the solution meets exactly. The torques are then played open loop in MuJoCo C from the same state.
# `progress=True` shows the solver's iterations (a tqdm bar; silent under `jax.vmap`), and
# `sol.log` keeps them as arrays for the convergence plot at the end.

# %%
import jax

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402
import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from lietorch_cartan import groundtruth as G  # noqa: E402
from lietorch_cartan import optim  # noqa: E402
from lietorch_cartan.groups import SE3  # noqa: E402
from lietorch_cartan.kinematics import frame_pose  # noqa: E402

T, DT, FRAME = 50, 0.01, "panda_hand_tcp"
gt = G.ground_truth("panda", dt=DT, integrator="semi_implicit_euler", contacts="disable")
panda = gt.model
q0 = jnp.array([0.0, -0.785398, 0.0, -2.35619, 0.0, 1.5707, 0.785398, 0.001, 0.001])
x0 = jnp.concatenate([q0, jnp.zeros(panda.nv)])
start = frame_pose(panda, q0, FRAME)
target = SE3(start.rotation, start.translation + jnp.array([0.1, 0.15, -0.08]))
limit = np.array([87.0] * 4 + [12.0] * 3 + [20.0] * 2)

problem = optim.reach_problem(
    panda, FRAME, horizon=T, dt=DT,
    weights=dict(placement=1.0, state=0.1, control=1e-3, terminal=1e3),
    u_lower=-limit, u_upper=limit)
sol = optim.solve(problem, x0, dict(target=target, x_ref=x0), progress=True)
print(f"converged {bool(sol.converged)} after {int(sol.iterations)} iterations, "
      f"cost {float(sol.cost):.6f}")
assert bool(sol.converged)
assert np.all(np.abs(np.asarray(sol.u)) <= limit)
print("steps with a torque at its limit:", int(np.sum(np.any(np.abs(np.asarray(sol.u)) == limit, 1))))

# %% [markdown]
# Open loop in MuJoCo C (`mj_step`, Euler, the same dt): the planned and simulated joint
# trajectories agree to rounding.

# %%
nv = panda.nv
q_mj, qd_mj = G.mujoco_rollouts(gt, np.asarray(q0)[None], np.zeros((1, nv)),
                                np.asarray(sol.u)[None])
err = np.max(np.abs(q_mj[0] - np.asarray(sol.x[:, :nv])))
print(f"max joint error, MuJoCo C vs plan: {err:.2e} rad")
assert err < 1e-6

# %%
tip = np.asarray(jax.vmap(lambda q: frame_pose(panda, q, FRAME).translation)(sol.x[:, :nv]))
t = DT * np.arange(T + 1)
fig, ax = plt.subplots(1, 3, figsize=(14, 3.6))
ax[0].plot(t, sol.x[:, :7])
ax[0].set(title="arm joints", xlabel="t (s)", ylabel="q (rad)")
ax[1].step(t[:-1], sol.u[:, :7], where="post")
ax[1].axhline(limit[4], color="k", ls=":")
ax[1].axhline(-limit[4], color="k", ls=":")
ax[1].set(title="torques (dotted: the wrist limits)", xlabel="t (s)", ylabel="τ (N·m)")
ax[2].plot(t, tip - np.asarray(target.translation))
ax[2].set(title="hand position − target", xlabel="t (s)", ylabel="m")
ax[2].legend(["x", "y", "z"])
fig.tight_layout()
fig.savefig("trajopt_panda.png", dpi=90)

# %% [markdown]
# Convergence from the per-iteration log (NaN past the last iteration): the cost above its
# final value, the expected decrease d₁ (the stop criterion, tolerance 1e-9) and the
# projected-gradient norm ‖∂J/∂u‖∞.

# %%
n = int(sol.iterations)
its = np.arange(n + 1)
fig, ax = plt.subplots(figsize=(6, 3.6))
ax.semilogy(its[:-1], np.asarray(sol.log.cost[:n]) - float(sol.cost), label="cost − final")
ax.semilogy(its, np.asarray(sol.log.stop[:n + 1]), label="d₁ (stop)")
ax.semilogy(its, np.asarray(sol.log.grad_norm[:n + 1]), label="‖∂J/∂u‖∞ (projected)")
ax.set(xlabel="iteration", title="box-DDP convergence")
ax.legend()
fig.tight_layout()
fig.savefig("trajopt_panda_convergence.png", dpi=90)
assert np.all(np.isnan(np.asarray(sol.log.cost[n + 1:])))
