# experiments/bench_dynamics.py on one NVIDIA GPU (H100/H200): the public dynamics functions on
# the Pallas and XLA kernels (batched calls and jax.vmap of per-sample calls) against MJX on the
# same card, the trivial jitted map of the same arguments (the host's per-call floor), device
# time per call from a profiler trace, and the card's copy bandwidth and float32 FMA rate.
#   python experiments/bench_dynamics.py configs/bench_dynamics_gpu.yaml
robots: [panda, talos, solo12+floating, talos+floating]
batch_sizes: [65536, 1048576]
batch_sizes_by_function:
  rnea_derivatives: [65536]
  forward_dynamics_derivatives: [65536]
dtypes: [float32]
functions: [rnea, forward_dynamics, rnea_derivatives, forward_dynamics_derivatives]
impls: [pallas, xla]
vmap_rows: true
peers: [mjx]
mjx_max_batch: 1048576    # a batch that does not fit the card is reported and left out
rounds: 3
min_seconds: 0.05
pipeline_depth: 16        # calls in flight per wait: device throughput, ours and MJX alike
dispatch_floor: true
device_time: true
seed: 0
skip:                     # fnmatch over impl/robot/function/dtype/batch
  - "ours-pallas*/*/*derivatives*/*"   # Triton compiles the derivative kernels for minutes
  - "ours-xla*/*/rnea/*"               # the xla kernels: derivative rows only
  - "ours-xla*/*/forward_dynamics/*"
  - "*/talos*/*derivatives*/*"          # 70k–100k-operation programs: minutes of compile
  - "mjx-chain*/*"
  - "mjx-forward/talos*/*"
out_dir: results/bench_dynamics_gpu
