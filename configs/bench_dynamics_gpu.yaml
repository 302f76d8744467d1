# experiments/bench_dynamics.py on one NVIDIA GPU (H100/H200): our batched dynamics on the
# XLA and Pallas backends against MJX on the same card, plus the card's measured copy
# bandwidth and float32 FMA rate (for the distance to its limits).
#   python experiments/bench_dynamics.py configs/bench_dynamics_gpu.yaml
robots: [panda, ur5, talos]
batch_sizes: [64, 4096, 65536, 1048576]
batch_sizes_by_function:
  rnea_derivatives: [4096, 65536, 1048576]
  forward_dynamics_derivatives: [4096, 65536, 1048576]
dtypes: [float32, float64]
functions: [rnea, mass_matrix, forward_dynamics, rnea_derivatives, forward_dynamics_derivatives]
backends: [pallas, xla]
peers: [mjx]
mjx_max_batch: 65536      # MJX data for 1M samples does not fit
rounds: 3
min_seconds: 0.05
pipeline_depth: 16        # calls in flight per wait (see the script)
seed: 0
skip:
  - "*/talos/*derivatives*/*"      # 70k–100k-operation programs: minutes of GPU compile
  - "*/*/*/float64/64"
  - "*/ur5/*/float64/*"
  - "*/talos/*/float64/*"
  - "*/*/*derivatives*/float64/*"
  - "ours-pallas/*/*derivatives*/*"  # Pallas/Triton compiles the derivative kernels for minutes
out_dir: results/bench_dynamics_gpu
