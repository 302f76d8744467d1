# experiments/mjx_groundtruth.py on a GPU (H100/H200): the batched, timed comparison with
# large batches (the per-robot study, the long horizon, the energy drift and the gradients
# are device-agnostic and run in the CPU config). The toolkit and MJX run on the GPU (jax's
# default device); MuJoCo C on all host cores.
out_dir: results/mjx_groundtruth_gpu
seed: 0
dt: 0.001
steps: 1000
dynamics_every: 0
nthread: null
integrators: [semi_implicit_euler]

batched:
  batch: [1024]
  robots: [panda]
  simulators: [toolkit_fast_float64, toolkit_fast_float32, mujoco_c, mujoco_c_ulp,
               mjx_float64, mjx_float32]
