# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # Rotors for legs: geometric inverse kinematics and inverse dynamics from markers
#
# A walk through two methods of Lasenby, Gamage, Ringer & Doran (SIGGRAPH 2001 notes) with
# `lietorch_cartan`: the closed-form IK of a three-link insect leg (§1.4) and the
# estimation of joint forces and torques from marker positions with rotational bivectors
# (§3). Set `LIETORCH_NOTEBOOK_SMALL=1` for a quick run (the tests do).

# %%
import os

import jax
import jax.numpy as jnp
import matplotlib

if os.environ.get("MPLBACKEND") is None:
    matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

jax.config.update("jax_enable_x64", True)

from lietorch_cartan.ga import Rotor, Vector, insect_leg_points, rotor_from_frames  # noqa: E402
from lietorch_cartan.ik import insect_leg_arctan, insect_leg_ik  # noqa: E402
from lietorch_cartan.mocap import (add_marker_noise, leg_recovery, recovery_errors,  # noqa: E402
                                   simulate_leg)

SMALL = os.environ.get("LIETORCH_NOTEBOOK_SMALL") == "1"
lengths = np.array([0.3, 0.5, 0.6])

# %% [markdown]
# ## 1. Forward kinematics with rotors (eq. 14)
# The coxa turns by the Euler rotor R_A = e^{−Iφe₃/2} e^{−Iθe₁/2} e^{−Iψe₃/2}, femur and
# tibia by e^{−Iαe₁/2}, e^{−Iβe₁/2} about the *un-rotated* e₁ (eq. 4), so the foot is
# x_P = R_A{l₁e₂ + R_B′{l₂e₂ + R_C′ l₃e₂ R̃_C′}R̃_B′}R̃_A.

# %%
phi, theta, psi, alpha, beta = 0.4, 1.1, 2.6, 2.0, 2.0  # femur and tibia fold back
x_b, x_c, x_p = (np.asarray(p) for p in insect_leg_points(phi, theta, psi, alpha, beta, lengths))
print("knee", x_b, "ankle", x_c, "foot", x_p)

# %% [markdown]
# ## 2. Geometric IK (§1.4)
# Knee from the plane of the leg (eq. 28, *both* signs), ankle from the conformal meet
# sphere(x_B, l₂) ∧ sphere(x_P, l₃) ∧ plane, rotors from frames by eq. 20. Here the leg
# folds back over the coxa: the knee of eq. 28 (candidates 0–1) cannot reach the foot, the
# opposite knee (candidates 2–3) can, and candidate 3 is the truth.

# %%
sol = insect_leg_ik(x_p, phi, theta, lengths)
_, _, foot = insect_leg_points(phi, theta, sol.psi, sol.alpha, sol.beta, lengths)
for k in range(4):
    print(f"candidate {k}: valid={bool(sol.valid[k])}  (ψ, α, β) = "
          f"({float(sol.psi[k]):+.4f}, {float(sol.alpha[k]):+.4f}, {float(sol.beta[k]):+.4f})"
          f"  foot error {np.linalg.norm(np.asarray(foot[k]) - x_p):.1e}")
print("truth:", (psi, alpha, beta))

# %% [markdown]
# The conventional arctan formulas (eq. 16) miss this configuration: their ψ̃ is confined to
# (−π/2, π/2) and the elbow sign to the principal branch.

# %%
psi16, alpha16, beta16 = insect_leg_arctan(x_p, phi, theta, lengths)
_, _, foot16 = insect_leg_points(phi, theta, psi16, alpha16, beta16, lengths)
print("eq. 16 foot errors:", np.linalg.norm(np.asarray(foot16) - x_p, axis=-1))

# %%
fig = plt.figure(figsize=(5, 5))
ax = fig.add_subplot(projection="3d")
for k in np.flatnonzero(np.asarray(sol.valid)):
    pts = np.stack([np.zeros(3), np.asarray(sol.x_b[k]), np.asarray(sol.x_c[k]), x_p])
    ax.plot(*pts.T, "o-", label=f"solution {k}")
ax.legend()
ax.set_title("insect leg: all IK solutions")
fig.savefig("leg_ik_solutions.png", dpi=100)

# %% [markdown]
# ## 3. Rotors from frames (eq. 20)
# R ∝ 1 + fₖeᵏ with the reciprocal frame {eᵏ}; robust at rotations by π through the largest
# of four candidate sums.

# %%
R_true = Rotor.from_axis_angle(np.array([1.0, 2.0, 2.0]) / 3, np.pi)
e = np.random.default_rng(0).normal(size=(3, 3))
f = np.stack([R_true.apply(Vector(e[k])).coeffs for k in range(3)])
print("π rotation recovered:", np.asarray(rotor_from_frames(e, f).coeffs), "truth ±",
      np.asarray(R_true.coeffs))

# %% [markdown]
# ## 4. Inverse dynamics from markers (§3)
# A leg (solid cylinders) hanging from a swaying platform is simulated in MuJoCo with
# prescribed motion; its joint torques and interaction forces are the ground truth. From the
# markers alone: link rotors in least squares → rotational bivectors B = log R →
# Savitzky–Golay derivatives → Ω_S, Ω̇_S (eqs. 43–46) → forces and torques (eqs. 55–56) →
# equilibrium along the chain (eqs. 50–54).

# %%
data = simulate_leg(1.5 if SMALL else 4.0, 100.0)
noisy = add_marker_noise(data.markers, 0.001, seed=0)
recover = leg_recovery(data, "savgol", 21, 3)
result = recover([jnp.asarray(m) for m in noisy])
print({k: round(v, 4) for k, v in recovery_errors(data, result, trim=10).items()})

# %%
moments = np.swapaxes(np.asarray(result.moments), 0, 1)
knee_axis = data.joint_axis[:, 4]
fig, ax = plt.subplots(figsize=(6, 3))
ax.plot(data.t, data.joint_torque[:, 4], "k", label="knee torque (MuJoCo)")
ax.plot(data.t, np.sum(knee_axis * moments[:, 1], -1), "--", label="from markers (1 mm noise)")
ax.set_xlabel("t (s)")
ax.set_ylabel("N m")
ax.legend()
fig.savefig("leg_knee_torque.png", dpi=100)
