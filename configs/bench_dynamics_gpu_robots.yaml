# The UR5 and Talos (32 joints) rows of issue 4's GPU table in what one 10-minute device call
# affords: rnea, mass matrix, forward dynamics on the Pallas backend against mjx.inverse.
#   python experiments/bench_dynamics.py configs/bench_dynamics_gpu_robots.yaml
robots: [ur5, talos]
batch_sizes: [65536, 1048576]
dtypes: [float32, float64]
functions: [rnea, mass_matrix, forward_dynamics]
backends: [pallas]
peers: [mjx]
mjx_max_batch: 65536
rounds: 3
min_seconds: 0.05
pipeline_depth: 16
dispatch_floor: true
device_time: true
seed: 0
skip: ["mjx-chain*/*", "mjx-forward/*", "mjx-*/*/*/float64/*", "jax-dispatch-floor/*/*/float64/*",
       "*/*/mass_matrix/float64/*", "*/talos/*/float64/1048576"]
out_dir: results/bench_dynamics_gpu_robots
