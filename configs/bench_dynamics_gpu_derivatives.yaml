# The derivative rows of issue 4's GPU targets (Panda, float32, batches ≥ 65,536) on the xla
# backend, with the kernels the device runs per call. At 65,536 the host limits them: XLA
# rewrites its CUDA graph's kernel arguments at every call (experiments/profile_call.py;
# H100, 2026-12-13); command buffers off does not help (measured), e.g.
#   python experiments/bench_dynamics.py configs/bench_dynamics_gpu_derivatives.yaml
#   python experiments/bench_dynamics.py configs/bench_dynamics_gpu_derivatives.yaml \
#       --xla-flags=--xla_gpu_enable_command_buffer= --skip "*/262144" --out results/nocb
robots: [panda]
# each batch size is one 1-2.5 minute XLA compile on the card; at 1,048,576 the forward-dynamics
# derivatives ran out of the H100's memory with 16 calls in flight (2026-12-13)
batch_sizes: [65536, 262144]
dtypes: [float32]
functions: [rnea_derivatives, forward_dynamics_derivatives]
backends: [xla]
peers: []                 # the MJX rows are in bench_dynamics_gpu_probe.yaml
rounds: 3
min_seconds: 0.05
pipeline_depth: 16
dispatch_floor: true
device_time: true
seed: 0
out_dir: results/bench_dynamics_gpu_derivatives
