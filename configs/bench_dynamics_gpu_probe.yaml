# The GPU targets of issue 4 (Panda, batches ≥ 65,536) in what one 10-minute device call
# affords: float32 for the targets, float64 rnea / forward_dynamics for the exactness users.
#   python experiments/bench_dynamics.py configs/bench_dynamics_gpu_probe.yaml
robots: [panda]
batch_sizes: [65536, 1048576]
batch_sizes_by_function:  # each derivative batch size is one 40-70 s XLA compile
  rnea_derivatives: [65536]
  forward_dynamics_derivatives: [65536]
dtypes: [float32, float64]
functions: [rnea, forward_dynamics, rnea_derivatives, forward_dynamics_derivatives]
backends: [pallas, xla]
peers: [mjx]
mjx_max_batch: 1048576    # a batch that does not fit the card is reported and left out
rounds: 3
min_seconds: 0.05
pipeline_depth: 16        # calls in flight per wait: device throughput, ours and MJX alike
dispatch_floor: true      # a trivial jitted call of the same arguments: the host's floor
device_time: true         # device-busy time per call from a profiler trace, beside wall time
seed: 0
# derivatives on the xla backend: Pallas (Triton) takes minutes to compile the 17k-operation
# derivative kernels, XLA 40-70 s (H100, 2026-12-13)
skip: ["mjx-chain*/*", "mjx-forward/*", "ours-pallas/*/*derivatives*/*", "ours-xla/*/forward_dynamics/*",
       "*/*/*derivatives*/float64/*", "mjx-*/*/*/float64/*", "jax-dispatch-floor/*/*/float64/*",
       "*/*/*/float64/1048576"]
out_dir: results/bench_dynamics_gpu
