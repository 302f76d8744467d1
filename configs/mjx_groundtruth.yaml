# experiments/mjx_groundtruth.py: the toolkit's rollouts against MuJoCo C and MJX (CPU defaults).
# The GPU variant with large batches: configs/mjx_groundtruth_gpu.yaml.
out_dir: results/mjx_groundtruth
seed: 0
dt: 0.001              # s; 1000 steps = 1 s
steps: 1000
dynamics_every: 100    # q̈, M, inverse dynamics compared at the reference states of every 100th step
nthread: null          # MuJoCo C threads (mujoco.rollout); null: all cores
integrators: [semi_implicit_euler, rk4]

# Per-robot comparison: every simulator on a small batch (errors vs time, summary table).
# (MJX on CPU is slow: ~10-30 ms per Panda step, one rollout at a time.)
compare:
  batch: 4
  simulators: [toolkit_float64, toolkit_float32, toolkit_fast_float64, toolkit_fast_float32,
               mujoco_c, mujoco_c_ulp, mjx_float64, mjx_float32]
  robots:
    - {name: double_pendulum}
    - {name: panda}
    - {name: ur5}
    - {name: planar_2link, gravity: [0.0, -9.81, 0.0]}   # Craig's arm, planar in xy

# The full-size batched run: 1024 rollouts × 1000 steps in one call per side, timed: the
# per-sample rollout (vmap), the fast path (dynamics.batched.rollout) and MuJoCo C, with
# the one-ulp floor (random starts include chaotic ones). MJX is left out on CPU (1024 ×
# 1000 Panda steps would take hours there; the GPU config has it).
batched:
  batch: 1024
  robots: [panda]
  simulators: [toolkit_float64, toolkit_fast_float64, toolkit_fast_float32, mujoco_c, mujoco_c_ulp]
  dynamics_every: 0

# Long horizon: where the unlimited Panda turns chaotic, the toolkit–MuJoCo gap follows the
# one-ulp floor (MuJoCo against itself from a start moved by one ulp).
long_horizon: {robot: panda, batch: 8, steps: 4000, integrator: rk4}

# Energy drift of the unforced double pendulum under RK4 against dt (fitted order).
energy: {robot: double_pendulum, dts: [0.004, 0.002, 0.001, 0.0005], horizon: 1.0,
         q0: [0.6, -0.4], qd0: [0.5, 0.0]}

# Gradients of the final state through rollout (reverse mode) vs central differences and
# vs MJX (float64 and float32).
gradients: {robot: double_pendulum, steps: 100, fd_eps: 1.0e-6}
