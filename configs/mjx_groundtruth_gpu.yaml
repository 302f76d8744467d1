# experiments/mjx_groundtruth.py on a GPU (H100/H200): the same study with large batches.
# The toolkit and MJX run on the GPU (jax's default device); MuJoCo C on all host cores.
out_dir: results/mjx_groundtruth_gpu
seed: 0
dt: 0.001
steps: 1000
dynamics_every: 100
nthread: null
integrators: [semi_implicit_euler, rk4]

compare:
  batch: 256
  simulators: [toolkit_float64, toolkit_float32, mujoco_c, mujoco_c_ulp, mjx_float64, mjx_float32]
  robots:
    - {name: double_pendulum}
    - {name: panda}
    - {name: ur5}
    - {name: planar_2link, gravity: [0.0, -9.81, 0.0]}

batched:
  batch: [1024, 16384]
  robots: [panda, ur5]
  simulators: [toolkit_float64, toolkit_float32, mujoco_c, mjx_float64, mjx_float32]
  dynamics_every: 0

long_horizon: {robot: panda, batch: 64, steps: 4000, integrator: rk4}

energy: {robot: double_pendulum, dts: [0.004, 0.002, 0.001, 0.0005], horizon: 1.0,
         q0: [0.6, -0.4], qd0: [0.5, 0.0]}

gradients: {robot: double_pendulum, steps: 100, fd_eps: 1.0e-6}
