# The GPU targets only (Panda, float32, batches ≥ 65,536): what one short device call affords.
#   python experiments/bench_dynamics.py configs/bench_dynamics_gpu_probe.yaml
robots: [panda]
batch_sizes: [65536, 1048576]
batch_sizes_by_function:
  rnea_derivatives: [65536]
  forward_dynamics_derivatives: [65536]
dtypes: [float32]
functions: [rnea, forward_dynamics, rnea_derivatives, forward_dynamics_derivatives]
backends: [pallas, xla]
peers: [mjx]
mjx_max_batch: 65536
rounds: 3
min_seconds: 0.05
seed: 0
skip: ["mjx-chain*/*", "mjx-forward/*", "ours-xla/*/*derivatives*/*", "ours-xla/*/forward*/*"]
out_dir: results/bench_dynamics_gpu
