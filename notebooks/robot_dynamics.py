# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # Robot dynamics with Cartan connections
#
# Load the Franka Panda from `example-robot-data`, compute its inverse dynamics (Colón's
# Cartan-connection recursion), mass matrix (CRBA) and forward dynamics (ABA) along a smooth
# joint trajectory, check them against Pinocchio, and plot the joint torques.

# %%
import jax

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from lietorch_cartan.dynamics import (forward_dynamics, gravity_torques,  # noqa: E402
                                      mass_matrix, rnea)
from lietorch_cartan.models import load_example_robot  # noqa: E402

robot = load_example_robot("panda")
print(robot.nq, "joints:", robot.joint_names)

# %% [markdown]
# A trajectory q(t) = q₀ + a sin(ωt): velocities and accelerations by automatic
# differentiation, torques τ(t) = rnea(q, q̇, q̈) and their gravity part g(q(t)).

# %%
rng = np.random.default_rng(0)
q0 = jnp.asarray(rng.uniform(-1.0, 1.0, robot.nq))
amp = jnp.asarray(rng.uniform(0.2, 0.6, robot.nq))
omega = jnp.asarray(rng.uniform(0.5, 2.0, robot.nq))


def trajectory(t):
    return q0 + amp * jnp.sin(omega * t)


t = jnp.linspace(0.0, 4.0, 60)
q = jax.vmap(trajectory)(t)
qd = jax.vmap(jax.jacfwd(trajectory))(t)
qdd = jax.vmap(jax.jacfwd(jax.jacfwd(trajectory)))(t)
tau = jax.vmap(lambda *s: rnea(robot, *s))(q, qd, qdd)
tau_su2 = jax.vmap(lambda *s: rnea(robot, *s, representation="su2"))(q, qd, qdd)
g = jax.vmap(lambda x: gravity_torques(robot, x))(q)
print("so(3) vs su(2) recursion, max |Δτ| =", float(jnp.abs(tau - tau_su2).max()))

# %% [markdown]
# Forward dynamics recovers the accelerations, and M(q) is symmetric positive definite.

# %%
qdd_back = jax.vmap(lambda *s: forward_dynamics(robot, *s))(q, qd, tau)
M = jax.vmap(lambda x: mass_matrix(robot, x))(q)
print("max |ABA(RNEA(q̈)) − q̈| =", float(jnp.abs(qdd_back - qdd).max()))
print("min eigenvalue of M along the path =", float(jnp.linalg.eigvalsh(M).min()))
energy = 0.5 * jnp.einsum("ti,tij,tj->t", qd, M, qd)  # kinetic energy ½ q̇ᵀ M q̇

# %% [markdown]
# The same torques from Pinocchio (if installed).

# %%
try:
    import pinocchio as pin

    from lietorch_cartan.groundtruth import pinocchio_dynamics
    from lietorch_cartan.models import example_robot_urdf

    pin_model = pin.buildModelFromUrdf(str(example_robot_urdf("panda")))
    ref = pinocchio_dynamics(robot, pin_model, q=q[::10], qd=qd[::10], qdd=qdd[::10],
                             tau=tau[::10])["rnea"]
    print("max |τ − τ_pinocchio| =", float(np.abs(np.asarray(tau[::10]) - ref).max()))
except ImportError:
    print("pinocchio not installed: skipping the comparison")

# %%
fig, axes = plt.subplots(1, 3, figsize=(15, 4))
for k, name in enumerate(robot.joint_names[:7]):
    axes[0].plot(t, tau[:, k], label=name)
    axes[1].plot(t, g[:, k])
axes[0].set(title="joint torques τ(t)", xlabel="t [s]", ylabel="N·m")
axes[1].set(title="gravity torques g(q(t))", xlabel="t [s]")
axes[2].plot(t, energy)
axes[2].set(title="kinetic energy ½ q̇ᵀ M q̇", xlabel="t [s]", ylabel="J")
axes[0].legend(fontsize=7)
fig.tight_layout()
plt.show()
